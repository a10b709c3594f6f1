//! Between ROS messages and gracht's states.
//!
//! gracht's map frame is ROS's REP 103 world frame: x east, y north, z up, headings
//! counter-clockwise from east — a map frame of a ROS stack needs no conversion. A stack whose
//! odometry frame differs (the public reference's Roboat stack turns its frame by 90°) says how
//! in [`FrameConfig`]: `p_map = R(rotation) · p_odom + offset`, and headings turn by the same
//! rotation. `nav_msgs/Odometry` carries its twist in the body frame (`child_frame_id`: x
//! forward, y to port), as REP 105 and `robot_localization` have it; a stack that sends
//! world-frame velocities sets `twist = "world"`.

use crate::msgs::{Header, Odometry, Point, Pose, PoseStamped, Quaternion};
use gracht_world::{Vec2, VesselState};
use serde::{Deserialize, Serialize};

/// Which frame an odometry's twist is in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TwistFrame {
    /// The body (`child_frame_id`): x forward, y to port (REP 105; the default).
    #[default]
    Body,
    /// The odometry's own frame (`header.frame_id`).
    World,
}

/// How the odometry frame sits in the map frame.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FrameConfig {
    /// The odometry frame turned by this much (counter-clockwise) is the map frame, degrees.
    pub rotation_deg: f64,
    /// The odometry frame's origin in the map frame, m.
    pub offset: [f64; 2],
    pub twist: TwistFrame,
}

fn rotate(v: Vec2, angle: f64) -> Vec2 {
    let (s, c) = angle.sin_cos();
    Vec2::new(c * v.x - s * v.y, s * v.x + c * v.y)
}

fn wrap(a: f64) -> f64 {
    let mut a = a % std::f64::consts::TAU;
    if a > std::f64::consts::PI {
        a -= std::f64::consts::TAU;
    } else if a <= -std::f64::consts::PI {
        a += std::f64::consts::TAU;
    }
    a
}

impl FrameConfig {
    pub fn validate(&self) -> Result<(), String> {
        if !self.rotation_deg.is_finite() || self.offset.iter().any(|v| !v.is_finite()) {
            return Err(format!(
                "frame: rotation_deg = {} and offset = {:?} must be finite",
                self.rotation_deg, self.offset
            ));
        }
        Ok(())
    }

    fn angle(&self) -> f64 {
        self.rotation_deg.to_radians()
    }

    /// A point of the odometry frame in the map frame.
    pub fn to_map(&self, p: Vec2) -> Vec2 {
        rotate(p, self.angle()) + Vec2::new(self.offset[0], self.offset[1])
    }

    /// A point of the map frame in the odometry frame.
    pub fn from_map(&self, p: Vec2) -> Vec2 {
        rotate(p - Vec2::new(self.offset[0], self.offset[1]), -self.angle())
    }

    /// A vessel's state in the map frame from its odometry; an error names what is not finite.
    pub fn state_of(&self, o: &Odometry) -> Result<VesselState, String> {
        let p = &o.pose.pose;
        let t = &o.twist.twist;
        let numbers = [
            p.position.x,
            p.position.y,
            t.linear.x,
            t.linear.y,
            t.angular.z,
        ];
        if numbers.iter().any(|v| !v.is_finite()) || !p.orientation.is_finite() {
            return Err("odometry with a number that is not finite".into());
        }
        let yaw_odom = p.orientation.yaw();
        let heading = wrap(yaw_odom + self.angle());
        let position = self.to_map(Vec2::new(p.position.x, p.position.y));
        let v = Vec2::new(t.linear.x, t.linear.y);
        let velocity = match self.twist {
            TwistFrame::Body => rotate(v, heading),
            TwistFrame::World => rotate(v, self.angle()),
        };
        Ok(VesselState {
            x: position.x,
            y: position.y,
            heading,
            vx: velocity.x,
            vy: velocity.y,
            yaw_rate: t.angular.z,
        })
    }

    /// A vessel's state (map frame) as odometry in the odometry frame `frame_id`, its twist in
    /// `child_frame_id` (or the odometry frame, as configured).
    pub fn odometry_of(
        &self,
        q: &VesselState,
        time_s: f64,
        frame_id: &str,
        child_frame_id: &str,
    ) -> Odometry {
        let mut o = Odometry {
            header: Header::new(time_s, frame_id),
            child_frame_id: child_frame_id.to_string(),
            ..Default::default()
        };
        o.pose.pose = self.pose_of(q.position(), q.heading);
        let v = match self.twist {
            TwistFrame::Body => rotate(q.velocity(), -q.heading),
            TwistFrame::World => rotate(q.velocity(), -self.angle()),
        };
        o.twist.twist.linear = Point {
            x: v.x,
            y: v.y,
            z: 0.0,
        };
        o.twist.twist.angular.z = q.yaw_rate;
        o
    }

    /// A map-frame position and heading as a pose in the odometry frame.
    pub fn pose_of(&self, p: Vec2, heading: f64) -> Pose {
        let q = self.from_map(p);
        Pose {
            position: Point {
                x: q.x,
                y: q.y,
                z: 0.0,
            },
            orientation: Quaternion::from_yaw(wrap(heading - self.angle())),
        }
    }

    /// A planned trajectory (map frame) as stamped poses, `dt_s` apart from `time_s`.
    pub fn poses_of(
        &self,
        states: &[VesselState],
        time_s: f64,
        dt_s: f64,
        frame_id: &str,
    ) -> Vec<PoseStamped> {
        states
            .iter()
            .enumerate()
            .map(|(i, q)| PoseStamped {
                header: Header::new(time_s + i as f64 * dt_s, frame_id),
                pose: self.pose_of(q.position(), q.heading),
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state() -> VesselState {
        VesselState {
            x: 12.0,
            y: -3.0,
            heading: 2.5,
            vx: -0.8,
            vy: 0.4,
            yaw_rate: 0.05,
        }
    }

    fn close(a: &VesselState, b: &VesselState) -> bool {
        [
            a.x - b.x,
            a.y - b.y,
            wrap(a.heading - b.heading),
            a.vx - b.vx,
            a.vy - b.vy,
            a.yaw_rate - b.yaw_rate,
        ]
        .iter()
        .all(|d| d.abs() < 1e-9)
    }

    #[test]
    fn a_state_survives_odometry_in_every_frame() {
        for (rotation_deg, twist) in [
            (0.0, TwistFrame::Body),
            (90.0, TwistFrame::Body),
            (-33.0, TwistFrame::World),
        ] {
            let f = FrameConfig {
                rotation_deg,
                offset: [5.0, -7.0],
                twist,
            };
            let o = f.odometry_of(&state(), 4.0, "odom", "base_link");
            assert!(close(&f.state_of(&o).unwrap(), &state()), "{f:?}");
        }
    }

    #[test]
    fn body_twist_is_surge_and_sway() {
        // Heading north (π/2), sailing north at 1 m/s: surge 1, sway 0.
        let q = VesselState {
            heading: std::f64::consts::FRAC_PI_2,
            vy: 1.0,
            ..Default::default()
        };
        let o = FrameConfig::default().odometry_of(&q, 0.0, "map", "base_link");
        assert!((o.twist.twist.linear.x - 1.0).abs() < 1e-12);
        assert!(o.twist.twist.linear.y.abs() < 1e-12);
    }

    #[test]
    fn the_reference_stacks_frame_is_a_quarter_turn() {
        // The Roboat example: map x = −odom y, map y = odom x, heading = yaw + π/2.
        let f = FrameConfig {
            rotation_deg: 90.0,
            ..Default::default()
        };
        let p = f.to_map(Vec2::new(3.0, 2.0));
        assert!((p.x + 2.0).abs() < 1e-12 && (p.y - 3.0).abs() < 1e-12);
        let mut o = Odometry::default();
        o.pose.pose.orientation = Quaternion::from_yaw(0.3);
        let q = f.state_of(&o).unwrap();
        assert!((q.heading - (0.3 + std::f64::consts::FRAC_PI_2)).abs() < 1e-12);
        o.pose.pose.position.x = f64::NAN;
        assert!(f.state_of(&o).is_err());
    }
}
