"""A ROS 2 round trip with an independent DDS (Cyclone DDS, Python): gracht's node gets
`nav_msgs/Odometry` of the ego and a neighbour and a goal, as a ROS 2 node would send them
(`rt/...` topics, ROS 2's DDS type names), and must send back thrusts, its planned path and a
status; when the ego's odometry stops, the node must stop the boat and say why.

Usage: roundtrip.py GRACHT NODE_CONFIG.toml LOG [late] — starts `GRACHT ros2 node --config
...`, runs the exchange, stops the node. With `late` the config's deadline is too short for any
plan: every tick must be reported late and the boat sail on the previous plans' continuations. Run inside a network namespace of its own (see common/mod.rs).
Prints a JSON summary; exits 1 if a check fails."""

import json
import math
import os
import subprocess
import sys
import time

os.environ.setdefault(
    "CYCLONEDDS_URI",
    "<CycloneDDS><Domain><General><Interfaces><NetworkInterface name=\"lo\" multicast=\"true\"/>"
    "</Interfaces><AllowMulticast>true</AllowMulticast></General></Domain></CycloneDDS>",
)

from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.qos import Policy, Qos  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402

import ros_types as r  # noqa: E402

QOS = Qos(Policy.DataRepresentation(use_cdrv0_representation=True))


def stamp(t):
    sec = math.floor(t)
    return r.Time(sec=int(sec), nanosec=int(round((t - sec) * 1e9)) % 1_000_000_000)


def odometry(t, x, y, heading, speed, frame="map", child="base_link"):
    o = r.Odometry()
    o.header = r.Header(stamp=stamp(t), frame_id=frame)
    o.child_frame_id = child
    o.pose.pose.position = r.Point(x=x, y=y, z=0.0)
    o.pose.pose.orientation = r.Quaternion(
        x=0.0, y=0.0, z=math.sin(heading / 2), w=math.cos(heading / 2)
    )
    o.twist.twist.linear = r.Vector3(x=speed, y=0.0, z=0.0)
    return o


def main():
    gracht, config, log = sys.argv[1], sys.argv[2], sys.argv[3]
    late_mode = len(sys.argv) > 4 and sys.argv[4] == "late"
    node = subprocess.Popen(
        [gracht, "ros2", "node", "--config", config],
        stdout=open(log, "w"),
        stderr=subprocess.STDOUT,
    )
    summary = {"thrusts": 0, "moving_thrusts": 0, "paths": 0, "longest_path": 0, "statuses": 0}
    failures = []
    try:
        dp = DomainParticipant(0)

        def writer(topic, t):
            return DataWriter(dp, Topic(dp, topic, t, qos=QOS), qos=QOS)

        def reader(topic, t):
            return DataReader(dp, Topic(dp, topic, t, qos=QOS), qos=QOS)

        own_w = writer("rt/vessel0/odometry/filtered", r.Odometry)
        other_w = writer("rt/vessel1/odometry/filtered", r.Odometry)
        goal_w = writer("rt/vessel0/goal", r.PoseStamped)
        thrusts_r = reader("rt/vessel0/thrusts", r.Thrusts)
        path_r = reader("rt/vessel0/plan/vessel0", r.Path)
        status_r = reader("rt/vessel0/status", r.DiagnosticArray)

        start = time.time()
        own = [10.0, 38.0]
        first_path_start = None
        statuses = []
        stop_at = None  # when the ego's odometry was stopped
        stale_seen = stopped_thrusts = 0
        while time.time() - start < 45:
            t = time.time()
            if stop_at is None:
                own[0] += 0.05  # sailing east at 0.5 m/s
                own_w.write(odometry(t, own[0], own[1], 0.0, 0.5))
            other_w.write(odometry(t, 37.0, 60.0 - 0.03 * (t - start), -1.57, 0.3))
            goal = r.PoseStamped(header=r.Header(stamp=stamp(t), frame_id="map"))
            goal.pose.position = r.Point(x=66.0, y=34.0, z=0.0)
            goal_w.write(goal)
            for m in thrusts_r.take(N=20):
                if not all(math.isfinite(f) for f in m.force):
                    failures.append(f"a thrust that is not finite: {list(m.force)}")
                summary["thrusts"] += 1
                moving = any(abs(f) > 1e-9 for f in m.force)
                summary["moving_thrusts"] += moving
                if stop_at is not None and time.time() - stop_at > 1.5:
                    stopped_thrusts += not moving
            for p in path_r.take(N=20):
                summary["paths"] += 1
                summary["longest_path"] = max(summary["longest_path"], len(p.poses))
                if p.poses and first_path_start is None:
                    q = p.poses[0].pose.position
                    first_path_start = [q.x, q.y]
            for s in status_r.take(N=20):
                for st in s.status:
                    summary["statuses"] += 1
                    statuses.append((st.level, st.message))
                    if "stale odometry" in st.message and st.level == 2:
                        stale_seen += 1
                    if st.message.startswith("late:") and st.level == 1:
                        summary["late_statuses"] = summary.get("late_statuses", 0) + 1
            if stop_at is None and summary["moving_thrusts"] >= 15 and summary["paths"] >= 5:
                stop_at = time.time()
            if stop_at is not None and stale_seen >= 3 and stopped_thrusts >= 3:
                break
            time.sleep(0.1)
        summary["first_path_start"] = first_path_start
        summary["stale_statuses"] = stale_seen
        summary["zero_thrusts_after_stale"] = stopped_thrusts
        summary["planning_statuses"] = sum(1 for lv, msg in statuses if lv == 0 and msg == "planning")
        if summary["moving_thrusts"] < 15:
            failures.append("fewer than 15 thrusts that move the boat")
        if summary["longest_path"] < 10:
            failures.append("no planned path of 10 poses or more")
        if first_path_start is None or abs(first_path_start[0] - own[0]) > 3.0:
            failures.append(f"the plan does not start at the ego: {first_path_start}")
        if late_mode:
            if summary.get("late_statuses", 0) < 10:
                failures.append("fewer than 10 statuses `late`")
        elif summary["planning_statuses"] < 5:
            failures.append("fewer than 5 statuses `planning`")
        if stale_seen < 3 or stopped_thrusts < 3:
            failures.append("the node did not stop the boat when its odometry stopped")
    finally:
        node.terminate()
        try:
            node.wait(timeout=10)
        except subprocess.TimeoutExpired:
            node.kill()
    summary["failures"] = failures
    print(json.dumps(summary))
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
