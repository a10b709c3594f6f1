# The four thruster forces of one plan of gracht's planner, N, applied together.
# header.stamp: the control tick the plan is for; header.frame_id: the vessel's body frame.
std_msgs/Header header
# Port surge, starboard surge, bow sway, stern sway (gracht's vessel model; positive surge
# pushes the boat forward, positive sway to port).
float64[4] force
