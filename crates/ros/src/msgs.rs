//! The ROS 2 messages gracht speaks, as plain structs whose fields are in the order of their
//! `.msg` definitions (the order is the wire format: CDR writes fields one after another,
//! aligned to their size). Field names are ROS's, so that a message reads the same in JSON, in
//! Python and in `ros2 topic echo`.
//!
//! The standard types follow ROS 2 Jazzy (`builtin_interfaces`, `std_msgs`, `geometry_msgs`,
//! `nav_msgs`, `visualization_msgs`, `diagnostic_msgs`, `rosgraph_msgs`); gracht's own message,
//! [`Thrusts`], is shipped as `ros/gracht_msgs/msg/Thrusts.msg` for a workspace that wants it.
//! The test `tests/cdr.rs` checks every type's bytes against an independent serializer
//! (Python `rosbags`).

use serde::de::{SeqAccess, Visitor};
use serde::ser::SerializeTuple;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;

/// A ROS message type: its package and name, as `MessageTypeName` and schema names need them.
pub trait RosMessage: Serialize + for<'de> Deserialize<'de> + 'static {
    /// e.g. `nav_msgs`.
    const PACKAGE: &'static str;
    /// e.g. `Odometry`.
    const NAME: &'static str;
    /// The `.msg` text of the type and of every type it uses, in the `ros2msg` schema format of
    /// MCAP (the type's own definition, then each dependency after a line of `=`).
    fn definition() -> String;

    /// `nav_msgs/msg/Odometry`.
    fn full_name() -> String {
        format!("{}/msg/{}", Self::PACKAGE, Self::NAME)
    }
}

/// `builtin_interfaces/Time`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Time {
    pub sec: i32,
    pub nanosec: u32,
}

impl Time {
    /// Seconds as a time stamp (negative times clamp to 0; fractions round to the nanosecond).
    pub fn from_secs(s: f64) -> Self {
        let s = if s.is_finite() { s.max(0.0) } else { 0.0 };
        let mut sec = s.floor();
        let mut nanosec = ((s - sec) * 1e9).round();
        if nanosec >= 1e9 {
            sec += 1.0;
            nanosec -= 1e9;
        }
        Self {
            sec: sec.min(f64::from(i32::MAX)) as i32,
            nanosec: nanosec as u32,
        }
    }

    pub fn as_secs(&self) -> f64 {
        f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
    }
}

/// `builtin_interfaces/Duration` (the same fields as [`Time`]).
pub type Duration = Time;

/// `std_msgs/Header`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Header {
    pub stamp: Time,
    pub frame_id: String,
}

impl Header {
    pub fn new(time_s: f64, frame_id: &str) -> Self {
        Self {
            stamp: Time::from_secs(time_s),
            frame_id: frame_id.to_string(),
        }
    }
}

/// `geometry_msgs/Point`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Point {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// `geometry_msgs/Vector3`.
pub type Vector3 = Point;

/// `geometry_msgs/Quaternion`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Self::from_yaw(0.0)
    }
}

impl Quaternion {
    /// A rotation by `yaw` rad about z.
    pub fn from_yaw(yaw: f64) -> Self {
        let (s, c) = (0.5 * yaw).sin_cos();
        Self {
            x: 0.0,
            y: 0.0,
            z: s,
            w: c,
        }
    }

    /// The rotation's yaw about z, rad in (−π, π] (roll and pitch ignored).
    pub fn yaw(&self) -> f64 {
        let siny = 2.0 * (self.w * self.z + self.x * self.y);
        let cosy = 1.0 - 2.0 * (self.y * self.y + self.z * self.z);
        siny.atan2(cosy)
    }

    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.z.is_finite() && self.w.is_finite()
    }
}

/// `geometry_msgs/Pose`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    pub position: Point,
    pub orientation: Quaternion,
}

/// A row-major 6 × 6 covariance (`float64[36]`): a fixed array, so no length on the wire.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Covariance(pub [f64; 36]);

impl Default for Covariance {
    fn default() -> Self {
        Self([0.0; 36])
    }
}

impl Serialize for Covariance {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut t = s.serialize_tuple(36)?;
        for v in &self.0 {
            t.serialize_element(v)?;
        }
        t.end()
    }
}

impl<'de> Deserialize<'de> for Covariance {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Covariance;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("36 numbers")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Covariance, A::Error> {
                let mut out = [0.0; 36];
                for (i, slot) in out.iter_mut().enumerate() {
                    *slot = seq
                        .next_element()?
                        .ok_or_else(|| serde::de::Error::invalid_length(i, &self))?;
                }
                Ok(Covariance(out))
            }
        }
        d.deserialize_tuple(36, V)
    }
}

/// `geometry_msgs/PoseWithCovariance`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseWithCovariance {
    pub pose: Pose,
    pub covariance: Covariance,
}

/// `geometry_msgs/Twist`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Twist {
    pub linear: Vector3,
    pub angular: Vector3,
}

/// `geometry_msgs/TwistWithCovariance`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TwistWithCovariance {
    pub twist: Twist,
    pub covariance: Covariance,
}

/// `nav_msgs/Odometry`: the pose in `header.frame_id`, the twist in `child_frame_id` (the body).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Odometry {
    pub header: Header,
    pub child_frame_id: String,
    pub pose: PoseWithCovariance,
    pub twist: TwistWithCovariance,
}

/// `geometry_msgs/PoseStamped`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseStamped {
    pub header: Header,
    pub pose: Pose,
}

/// `geometry_msgs/PointStamped`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PointStamped {
    pub header: Header,
    pub point: Point,
}

/// `nav_msgs/Path`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Path {
    pub header: Header,
    pub poses: Vec<PoseStamped>,
}

/// `std_msgs/ColorRGBA`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ColorRGBA {
    pub r: f32,
    pub g: f32,
    pub b: f32,
    pub a: f32,
}

/// `sensor_msgs/CompressedImage` (a marker's texture; gracht sends none).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CompressedImage {
    pub header: Header,
    pub format: String,
    pub data: Vec<u8>,
}

/// `visualization_msgs/UVCoordinate`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct UVCoordinate {
    pub u: f32,
    pub v: f32,
}

/// `visualization_msgs/MeshFile`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MeshFile {
    pub filename: String,
    pub data: Vec<u8>,
}

/// `visualization_msgs/Marker` (Humble and later).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Marker {
    pub header: Header,
    pub ns: String,
    pub id: i32,
    /// [`Marker::LINE_STRIP`], [`Marker::CUBE`], [`Marker::SPHERE`], …
    #[serde(rename = "type")]
    pub kind: i32,
    pub action: i32,
    pub pose: Pose,
    pub scale: Vector3,
    pub color: ColorRGBA,
    pub lifetime: Duration,
    pub frame_locked: bool,
    pub points: Vec<Point>,
    pub colors: Vec<ColorRGBA>,
    pub texture_resource: String,
    pub texture: CompressedImage,
    pub uv_coordinates: Vec<UVCoordinate>,
    pub text: String,
    pub mesh_resource: String,
    pub mesh_file: MeshFile,
    pub mesh_use_embedded_materials: bool,
}

impl Marker {
    pub const CUBE: i32 = 1;
    pub const SPHERE: i32 = 2;
    pub const LINE_STRIP: i32 = 4;
    pub const ADD: i32 = 0;
    pub const DELETEALL: i32 = 3;
}

/// `visualization_msgs/MarkerArray`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MarkerArray {
    pub markers: Vec<Marker>,
}

/// `diagnostic_msgs/KeyValue`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct KeyValue {
    pub key: String,
    pub value: String,
}

/// `diagnostic_msgs/DiagnosticStatus`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DiagnosticStatus {
    /// [`DiagnosticStatus::OK`], `WARN`, `ERROR` or `STALE`.
    pub level: u8,
    pub name: String,
    pub message: String,
    pub hardware_id: String,
    pub values: Vec<KeyValue>,
}

impl DiagnosticStatus {
    pub const OK: u8 = 0;
    pub const WARN: u8 = 1;
    pub const ERROR: u8 = 2;
    pub const STALE: u8 = 3;

    /// The value of `key`, if present.
    pub fn value(&self, key: &str) -> Option<&str> {
        self.values
            .iter()
            .find(|kv| kv.key == key)
            .map(|kv| kv.value.as_str())
    }
}

/// `diagnostic_msgs/DiagnosticArray`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DiagnosticArray {
    pub header: Header,
    pub status: Vec<DiagnosticStatus>,
}

/// `rosgraph_msgs/Clock`: simulated time, for nodes with `use_sim_time`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Clock {
    pub clock: Time,
}

/// `gracht_msgs/Thrusts`: the four thruster forces of one plan, N, in one message.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Thrusts {
    pub header: Header,
    /// Port surge, starboard surge, bow sway, stern sway (a fixed `float64[4]`).
    pub force: [f64; 4],
}

// The `.msg` definitions, as the ROS 2 packages ship them (comments left out).
const TIME: &str = "int32 sec\nuint32 nanosec\n";
const HEADER: &str = "builtin_interfaces/Time stamp\nstring frame_id\n";
const POINT: &str = "float64 x\nfloat64 y\nfloat64 z\n";
const QUATERNION: &str = "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n";
const POSE: &str = "Point position\nQuaternion orientation\n";
const POSE_COV: &str = "Pose pose\nfloat64[36] covariance\n";
const TWIST: &str = "Vector3  linear\nVector3  angular\n";
const TWIST_COV: &str = "Twist twist\nfloat64[36] covariance\n";
const ODOMETRY: &str = "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist\n";
const POSE_STAMPED: &str = "std_msgs/Header header\nPose pose\n";
const POINT_STAMPED: &str = "std_msgs/Header header\nPoint point\n";
const PATH: &str = "std_msgs/Header header\ngeometry_msgs/PoseStamped[] poses\n";
const COLOR: &str = "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n";
const COMPRESSED_IMAGE: &str = "std_msgs/Header header\nstring format\nuint8[] data\n";
const UV: &str = "float32 u\nfloat32 v\n";
const MESH_FILE: &str = "string filename\nuint8[] data\n";
const MARKER: &str = "int32 ARROW=0\nint32 CUBE=1\nint32 SPHERE=2\nint32 CYLINDER=3\nint32 LINE_STRIP=4\nint32 LINE_LIST=5\nint32 CUBE_LIST=6\nint32 SPHERE_LIST=7\nint32 POINTS=8\nint32 TEXT_VIEW_FACING=9\nint32 MESH_RESOURCE=10\nint32 TRIANGLE_LIST=11\nint32 ARROW_STRIP=12\nint32 ADD=0\nint32 MODIFY=0\nint32 DELETE=2\nint32 DELETEALL=3\nstd_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\ngeometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\nbuiltin_interfaces/Duration lifetime\nbool frame_locked\ngeometry_msgs/Point[] points\nstd_msgs/ColorRGBA[] colors\nstring texture_resource\nsensor_msgs/CompressedImage texture\nUVCoordinate[] uv_coordinates\nstring text\nstring mesh_resource\nMeshFile mesh_file\nbool mesh_use_embedded_materials\n";
const MARKER_ARRAY: &str = "Marker[] markers\n";
const KEY_VALUE: &str = "string key\nstring value\n";
const DIAG_STATUS: &str = "byte OK=0\nbyte WARN=1\nbyte ERROR=2\nbyte STALE=3\nbyte level\nstring name\nstring message\nstring hardware_id\nKeyValue[] values\n";
const DIAG_ARRAY: &str = "std_msgs/Header header\nDiagnosticStatus[] status\n";
const CLOCK: &str = "builtin_interfaces/Time clock\n";
/// `ros/gracht_msgs/msg/Thrusts.msg` without its comments.
pub const THRUSTS_MSG: &str = "std_msgs/Header header\nfloat64[4] force\n";

/// A definition in MCAP's `ros2msg` form: the type's text, then each dependency.
fn with_deps(own: &str, deps: &[(&str, &str)]) -> String {
    let mut s = own.to_string();
    for (name, text) in deps {
        s.push_str(
            "================================================================================\n",
        );
        s.push_str(&format!("MSG: {name}\n{text}"));
    }
    s
}

const D_TIME: (&str, &str) = ("builtin_interfaces/Time", TIME);
const D_DURATION: (&str, &str) = ("builtin_interfaces/Duration", TIME);
const D_HEADER: (&str, &str) = ("std_msgs/Header", HEADER);
const D_POINT: (&str, &str) = ("geometry_msgs/Point", POINT);
const D_QUAT: (&str, &str) = ("geometry_msgs/Quaternion", QUATERNION);
const D_POSE: (&str, &str) = ("geometry_msgs/Pose", POSE);
const D_VECTOR3: (&str, &str) = ("geometry_msgs/Vector3", POINT);
const D_TWIST: (&str, &str) = ("geometry_msgs/Twist", TWIST);

macro_rules! ros_message {
    ($t:ty, $pkg:literal, $name:literal, $own:expr, [$($dep:expr),*]) => {
        impl RosMessage for $t {
            const PACKAGE: &'static str = $pkg;
            const NAME: &'static str = $name;
            fn definition() -> String {
                with_deps($own, &[$($dep),*])
            }
        }
    };
}

ros_message!(
    Odometry,
    "nav_msgs",
    "Odometry",
    ODOMETRY,
    [
        D_HEADER,
        D_TIME,
        ("geometry_msgs/PoseWithCovariance", POSE_COV),
        D_POSE,
        D_POINT,
        D_QUAT,
        ("geometry_msgs/TwistWithCovariance", TWIST_COV),
        D_TWIST,
        D_VECTOR3
    ]
);
ros_message!(
    PoseStamped,
    "geometry_msgs",
    "PoseStamped",
    POSE_STAMPED,
    [D_HEADER, D_TIME, D_POSE, D_POINT, D_QUAT]
);
ros_message!(
    PointStamped,
    "geometry_msgs",
    "PointStamped",
    POINT_STAMPED,
    [D_HEADER, D_TIME, D_POINT]
);
ros_message!(
    Path,
    "nav_msgs",
    "Path",
    PATH,
    [
        D_HEADER,
        D_TIME,
        ("geometry_msgs/PoseStamped", POSE_STAMPED),
        D_POSE,
        D_POINT,
        D_QUAT
    ]
);
ros_message!(
    MarkerArray,
    "visualization_msgs",
    "MarkerArray",
    MARKER_ARRAY,
    [
        ("visualization_msgs/Marker", MARKER),
        D_HEADER,
        D_TIME,
        D_POSE,
        D_POINT,
        D_QUAT,
        D_VECTOR3,
        ("std_msgs/ColorRGBA", COLOR),
        D_DURATION,
        ("sensor_msgs/CompressedImage", COMPRESSED_IMAGE),
        ("visualization_msgs/UVCoordinate", UV),
        ("visualization_msgs/MeshFile", MESH_FILE)
    ]
);
ros_message!(
    DiagnosticArray,
    "diagnostic_msgs",
    "DiagnosticArray",
    DIAG_ARRAY,
    [
        D_HEADER,
        D_TIME,
        ("diagnostic_msgs/DiagnosticStatus", DIAG_STATUS),
        ("diagnostic_msgs/KeyValue", KEY_VALUE)
    ]
);
ros_message!(Clock, "rosgraph_msgs", "Clock", CLOCK, [D_TIME]);
ros_message!(
    Thrusts,
    "gracht_msgs",
    "Thrusts",
    THRUSTS_MSG,
    [D_HEADER, D_TIME]
);

/// CDR as ROS 2 puts it on the wire and in bags: the 4-byte encapsulation header
/// (little-endian plain CDR), then the message.
pub fn to_cdr<M: Serialize>(msg: &M) -> Result<Vec<u8>, String> {
    let body = rustdds::cdr_encoding::to_vec::<M, byteorder::LittleEndian>(msg)
        .map_err(|e| e.to_string())?;
    let mut out = Vec::with_capacity(body.len() + 4);
    out.extend_from_slice(&[0x00, 0x01, 0x00, 0x00]);
    out.extend_from_slice(&body);
    Ok(out)
}

/// A message from CDR with its encapsulation header (either byte order).
pub fn from_cdr<M: for<'de> Deserialize<'de>>(bytes: &[u8]) -> Result<M, String> {
    if bytes.len() < 4 {
        return Err(format!(
            "{} bytes: shorter than the CDR header",
            bytes.len()
        ));
    }
    let body = &bytes[4..];
    let r = match bytes[1] {
        0x01 => rustdds::cdr_encoding::from_bytes::<M, byteorder::LittleEndian>(body),
        0x00 => rustdds::cdr_encoding::from_bytes::<M, byteorder::BigEndian>(body),
        other => {
            return Err(format!(
                "unknown CDR representation 0x{:02x}{other:02x}",
                bytes[0]
            ));
        }
    };
    r.map(|(m, _)| m).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_stamps_round_trip_to_the_nanosecond() {
        let t = Time::from_secs(12.345_678_9);
        assert_eq!(t.sec, 12);
        assert_eq!(t.nanosec, 345_678_900);
        assert!((t.as_secs() - 12.345_678_9).abs() < 1e-9);
        assert_eq!(Time::from_secs(-3.0), Time::default());
        assert_eq!(Time::from_secs(1.999_999_999_9).sec, 2);
    }

    #[test]
    fn yaw_survives_a_quaternion() {
        for yaw in [-3.0, -1.0, 0.0, 0.5, 3.1] {
            assert!((Quaternion::from_yaw(yaw).yaw() - yaw).abs() < 1e-12);
        }
    }

    #[test]
    fn a_header_is_laid_out_as_cdr() {
        let h = Header::new(1.5, "map");
        let b = to_cdr(&h).unwrap();
        // header, sec, nanosec, string length (with its NUL), "map\0".
        assert_eq!(
            b,
            [
                0, 1, 0, 0, 1, 0, 0, 0, 0x00, 0x65, 0xcd, 0x1d, 4, 0, 0, 0, b'm', b'a', b'p', 0
            ]
        );
        assert_eq!(from_cdr::<Header>(&b).unwrap(), h);
        assert!(from_cdr::<Header>(&b[..2]).is_err());
    }

    #[test]
    fn the_shipped_msg_file_is_the_definition() {
        let file = include_str!("../../../ros/gracht_msgs/msg/Thrusts.msg");
        let fields: String = file
            .lines()
            .filter(|l| !l.trim_start().starts_with('#') && !l.trim().is_empty())
            .map(|l| format!("{l}\n"))
            .collect();
        assert_eq!(fields, THRUSTS_MSG);
    }

    #[test]
    fn an_odometry_round_trips() {
        let mut o = Odometry {
            header: Header::new(3.25, "map"),
            child_frame_id: "base_link".into(),
            ..Default::default()
        };
        o.pose.pose.position = Point {
            x: 1.0,
            y: -2.0,
            z: 0.0,
        };
        o.pose.pose.orientation = Quaternion::from_yaw(0.7);
        o.pose.covariance.0[7] = 0.25;
        o.twist.twist.linear.x = 0.5;
        o.twist.twist.angular.z = -0.1;
        let b = to_cdr(&o).unwrap();
        assert_eq!(from_cdr::<Odometry>(&b).unwrap(), o);
        assert!(Odometry::definition().contains("MSG: geometry_msgs/Twist\n"));
    }
}
