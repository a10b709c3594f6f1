//! Every ROS 2 message gracht sends or reads, serialized by gracht, checked against `rosbags`
//! (Python; an independent serializer of ROS 2's CDR): rosbags must decode gracht's bytes to
//! the same values and serialize them to the same bytes.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use gracht_ros::msgs::*;
use serde::Serialize;
use serde_json::{Value, json};

fn header(t: f64, frame: &str) -> Header {
    Header::new(t, frame)
}

fn sample<M: RosMessage + Serialize>(m: &M) -> Value {
    json!({
        "type": M::full_name(),
        "value": serde_json::to_value(m).unwrap(),
        "cdr": to_cdr(m).unwrap().iter().map(|b| format!("{b:02x}")).collect::<String>(),
        "thrusts_msg": THRUSTS_MSG,
    })
}

fn samples() -> Vec<Value> {
    let mut odom = Odometry {
        header: header(12.3456789, "map"),
        child_frame_id: "vessel0/base_link".into(),
        ..Default::default()
    };
    odom.pose.pose.position = Point {
        x: 10.5,
        y: -3.25,
        z: 0.0,
    };
    odom.pose.pose.orientation = Quaternion::from_yaw(1.2);
    for (i, c) in odom.pose.covariance.0.iter_mut().enumerate() {
        *c = i as f64 * 0.01;
    }
    odom.twist.twist.linear = Point {
        x: 0.8,
        y: -0.05,
        z: 0.0,
    };
    odom.twist.twist.angular.z = 0.03;
    odom.twist.covariance.0[35] = 0.5;
    let pose = |x: f64, t: f64| PoseStamped {
        header: header(t, "map"),
        pose: Pose {
            position: Point {
                x,
                y: 2.0 * x,
                z: 0.0,
            },
            orientation: Quaternion::from_yaw(x),
        },
    };
    let path = Path {
        header: header(5.0, "map"),
        poses: vec![pose(1.0, 5.0), pose(1.5, 5.1), pose(2.0, 5.2)],
    };
    let marker = Marker {
        header: header(1.0, "map"),
        ns: "vessel0".into(),
        id: 7,
        kind: Marker::LINE_STRIP,
        action: Marker::ADD,
        pose: Pose::default(),
        scale: Vector3 {
            x: 0.15,
            y: 0.0,
            z: 0.0,
        },
        color: ColorRGBA {
            r: 0.1,
            g: 0.4,
            b: 0.9,
            a: 1.0,
        },
        lifetime: Duration::from_secs(0.3),
        frame_locked: true,
        points: vec![
            Point {
                x: 1.0,
                y: 2.0,
                z: 0.0,
            },
            Point {
                x: 3.0,
                y: 4.0,
                z: 0.0,
            },
        ],
        colors: vec![ColorRGBA {
            r: 1.0,
            g: 0.0,
            b: 0.0,
            a: 0.5,
        }],
        text: "vessel 0".into(),
        ..Default::default()
    };
    let markers = MarkerArray {
        markers: vec![
            marker.clone(),
            Marker {
                id: 8,
                kind: Marker::CUBE,
                ..marker
            },
        ],
    };
    let status = DiagnosticArray {
        header: header(2.0, "map"),
        status: vec![DiagnosticStatus {
            level: DiagnosticStatus::WARN,
            name: "gracht/vessel0".into(),
            message: "late: the plan missed its deadline".into(),
            hardware_id: "vessel0".into(),
            values: vec![
                KeyValue {
                    key: "step_ms".into(),
                    value: "12.50".into(),
                },
                KeyValue {
                    key: "cooperation/vessel1".into(),
                    value: "0.730 joint".into(),
                },
            ],
        }],
    };
    vec![
        sample(&odom),
        sample(&path),
        sample(&pose(3.0, 1.0)),
        sample(&PointStamped {
            header: header(0.5, "map"),
            point: Point {
                x: 1.0,
                y: -1.0,
                z: 0.0,
            },
        }),
        sample(&markers),
        sample(&status),
        sample(&Clock {
            clock: Time::from_secs(42.1),
        }),
        sample(&Thrusts {
            header: header(0.1, "vessel0/base_link"),
            force: [1.5, -2.0, 0.25, 0.0],
        }),
    ]
}

#[test]
fn every_message_type_is_byte_identical_to_rosbags() {
    let Some(python) = common::python_with(&["rosbags", "numpy"]) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("samples.json");
    std::fs::write(&path, serde_json::to_string(&samples()).unwrap()).unwrap();
    let out = std::process::Command::new(python)
        .arg(common::script("check_cdr.py"))
        .arg(&path)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    eprintln!("{text}{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "rosbags disagrees:\n{text}");
    assert_eq!(text.matches("bytes identical").count(), 8, "{text}");
}

#[test]
fn a_wrong_byte_is_caught() {
    // The check must be able to fail: one float of the odometry changed in its bytes.
    let Some(python) = common::python_with(&["rosbags", "numpy"]) else {
        return;
    };
    let mut s = samples();
    let hex = s[0]["cdr"].as_str().unwrap().to_string();
    let mut bytes: Vec<u8> = (0..hex.len() / 2)
        .map(|i| u8::from_str_radix(&hex[2 * i..2 * i + 2], 16).unwrap())
        .collect();
    let n = bytes.len();
    bytes[n - 3] ^= 0x40;
    s[0]["cdr"] = json!(bytes.iter().map(|b| format!("{b:02x}")).collect::<String>());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("samples.json");
    std::fs::write(&path, serde_json::to_string(&s).unwrap()).unwrap();
    let out = std::process::Command::new(python)
        .arg(common::script("check_cdr.py"))
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        !out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
}
