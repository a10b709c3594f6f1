//! `gracht export mcap`: a run as an MCAP file for Foxglove and rosbag2.
//!
//! Channels (`NAME` is `vessel{id}`, as `gracht ros2 sim` names the vessels):
//!
//! | topic | encoding | schema | what |
//! |---|---|---|---|
//! | `/NAME/odometry/filtered` | `cdr` | `nav_msgs/msg/Odometry` (`ros2msg`) | every row of `trajectory.csv` |
//! | `/NAME/plan` | `cdr` | `nav_msgs/msg/Path` (`ros2msg`) | the vessel's plan at every frame of `plans.json` |
//! | `/scene` | `json` | `foxglove.SceneUpdate` | hulls, labels, plans and local goals |
//! | `/tf` | `json` | `foxglove.FrameTransforms` | `map` → `NAME/base_link` |
//! | `/map` | `json` | `foxglove.Grid` | the occupancy grid (100: land, 0: water), once |
//! | `/log` | `json` | `foxglove.Log` | the outcome, at the end |
//!
//! The CDR channels are what `ros2 bag play` feeds a ROS graph with (rosbag2's MCAP storage
//! reads `ros2msg` schemas and `cdr` messages); Foxglove draws the JSON channels by their schema
//! names (the JSON schemas list the fields gracht writes). Message times are the run's
//! simulated time from 0.

use crate::RosError;
use crate::frames::FrameConfig;
use crate::msgs::{Header, Odometry, Path, PoseStamped, Quaternion, RosMessage, to_cdr};
use base64::Engine;
use gracht_viz::Replay;
use gracht_viz::replay::ReplayVessel;
use gracht_world::run_folder::PLAN_POINT_EVERY;
use gracht_world::{Map, Vec2};
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::io::{Seek, Write};

/// How many messages each topic got.
pub type TopicCounts = BTreeMap<String, u64>;

fn ns(t: f64) -> u64 {
    (t.max(0.0) * 1e9).round() as u64
}

fn stamp(t: f64) -> Value {
    let n = ns(t);
    json!({"sec": n / 1_000_000_000, "nsec": n % 1_000_000_000})
}

fn pose_json(p: Vec2, heading: f64) -> Value {
    let q = Quaternion::from_yaw(heading);
    json!({
        "position": {"x": p.x, "y": p.y, "z": 0.0},
        "orientation": {"x": q.x, "y": q.y, "z": q.z, "w": q.w}
    })
}

/// The `i`-th vessel's colour, as gracht's pictures draw it.
fn colour(i: usize) -> Value {
    let [r, g, b] = gracht_viz::style::vessel_colour(i).map(|c| f64::from(c) / 255.0);
    json!({"r": r, "g": g, "b": b, "a": 1.0})
}

/// A JSON schema object with these typed properties.
fn object(props: &[(&str, Value)]) -> Value {
    let map: serde_json::Map<String, Value> = props
        .iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect();
    json!({"type": "object", "properties": map})
}

fn num() -> Value {
    json!({"type": "number"})
}

fn int() -> Value {
    json!({"type": "integer"})
}

fn string() -> Value {
    json!({"type": "string"})
}

fn array(items: Value) -> Value {
    json!({"type": "array", "items": items})
}

fn time_schema() -> Value {
    object(&[("sec", int()), ("nsec", int())])
}

fn vec3() -> Value {
    object(&[("x", num()), ("y", num()), ("z", num())])
}

fn pose_schema() -> Value {
    object(&[
        ("position", vec3()),
        (
            "orientation",
            object(&[("x", num()), ("y", num()), ("z", num()), ("w", num())]),
        ),
    ])
}

fn color_schema() -> Value {
    object(&[("r", num()), ("g", num()), ("b", num()), ("a", num())])
}

/// The JSON schemas of the Foxglove messages written.
fn foxglove_schema(name: &str) -> Value {
    let mut s = match name {
        "foxglove.SceneUpdate" => {
            let shape = |extra: &[(&str, Value)]| {
                let mut props = vec![("pose", pose_schema()), ("color", color_schema())];
                props.extend(extra.iter().cloned());
                object(&props)
            };
            let entity = object(&[
                ("timestamp", time_schema()),
                ("frame_id", string()),
                ("id", string()),
                ("lifetime", time_schema()),
                ("frame_locked", json!({"type": "boolean"})),
                ("cubes", array(shape(&[("size", vec3())]))),
                ("spheres", array(shape(&[("size", vec3())]))),
                (
                    "lines",
                    array(shape(&[
                        ("type", int()),
                        ("thickness", num()),
                        ("scale_invariant", json!({"type": "boolean"})),
                        ("points", array(vec3())),
                    ])),
                ),
                (
                    "texts",
                    array(shape(&[
                        ("billboard", json!({"type": "boolean"})),
                        ("font_size", num()),
                        ("scale_invariant", json!({"type": "boolean"})),
                        ("text", string()),
                    ])),
                ),
            ]);
            object(&[
                (
                    "deletions",
                    array(object(&[
                        ("timestamp", time_schema()),
                        ("type", int()),
                        ("id", string()),
                    ])),
                ),
                ("entities", array(entity)),
            ])
        }
        "foxglove.FrameTransforms" => object(&[(
            "transforms",
            array(object(&[
                ("timestamp", time_schema()),
                ("parent_frame_id", string()),
                ("child_frame_id", string()),
                ("translation", vec3()),
                (
                    "rotation",
                    object(&[("x", num()), ("y", num()), ("z", num()), ("w", num())]),
                ),
            ])),
        )]),
        "foxglove.Grid" => object(&[
            ("timestamp", time_schema()),
            ("frame_id", string()),
            ("pose", pose_schema()),
            ("column_count", int()),
            ("cell_size", object(&[("x", num()), ("y", num())])),
            ("row_stride", int()),
            ("cell_stride", int()),
            (
                "fields",
                array(object(&[
                    ("name", string()),
                    ("offset", int()),
                    ("type", int()),
                ])),
            ),
            (
                "data",
                json!({"type": "string", "contentEncoding": "base64"}),
            ),
        ]),
        _ => object(&[
            ("timestamp", time_schema()),
            ("level", int()),
            ("message", string()),
            ("name", string()),
            ("file", string()),
            ("line", int()),
        ]),
    };
    s["title"] = json!(name);
    s
}

/// The MCAP writer with its channels made as they are first used.
struct Out<W: Write + Seek> {
    w: mcap::Writer<W>,
    channels: BTreeMap<String, u16>,
    schemas: BTreeMap<String, u16>,
    counts: TopicCounts,
}

fn mcap_err(e: mcap::McapError) -> std::io::Error {
    std::io::Error::other(e.to_string())
}

impl<W: Write + Seek> Out<W> {
    fn channel(&mut self, topic: &str, schema: &str, encoding: &str) -> std::io::Result<u16> {
        if let Some(&c) = self.channels.get(topic) {
            return Ok(c);
        }
        let sid = match self.schemas.get(schema) {
            Some(&s) => s,
            None => {
                let (enc, data) = if encoding == "cdr" {
                    let def = match schema {
                        "nav_msgs/msg/Odometry" => Odometry::definition(),
                        _ => Path::definition(),
                    };
                    ("ros2msg", def.into_bytes())
                } else {
                    let text = serde_json::to_vec(&foxglove_schema(schema))
                        .map_err(std::io::Error::other)?;
                    ("jsonschema", text)
                };
                let s = self.w.add_schema(schema, enc, &data).map_err(mcap_err)?;
                self.schemas.insert(schema.to_string(), s);
                s
            }
        };
        let c = self
            .w
            .add_channel(sid, topic, encoding, &BTreeMap::new())
            .map_err(mcap_err)?;
        self.channels.insert(topic.to_string(), c);
        Ok(c)
    }

    fn write(
        &mut self,
        topic: &str,
        schema: &str,
        encoding: &str,
        t: f64,
        data: &[u8],
    ) -> std::io::Result<()> {
        let channel_id = self.channel(topic, schema, encoding)?;
        let count = self.counts.entry(topic.to_string()).or_default();
        let header = mcap::records::MessageHeader {
            channel_id,
            sequence: *count as u32,
            log_time: ns(t),
            publish_time: ns(t),
        };
        *count += 1;
        self.w
            .write_to_known_channel(&header, data)
            .map_err(mcap_err)
    }

    fn json(&mut self, topic: &str, schema: &str, t: f64, v: &Value) -> std::io::Result<()> {
        let bytes = serde_json::to_vec(v).map_err(std::io::Error::other)?;
        self.write(topic, schema, "json", t, &bytes)
    }

    fn cdr<M: RosMessage>(&mut self, topic: &str, t: f64, m: &M) -> std::io::Result<()> {
        let bytes = to_cdr(m).map_err(std::io::Error::other)?;
        self.write(topic, &M::full_name(), "cdr", t, &bytes)
    }
}

fn name_of(v: &ReplayVessel) -> String {
    format!("vessel{}", v.id)
}

/// The occupancy grid as a `foxglove.Grid`.
fn grid_json(map: &Map) -> Value {
    let g = &map.grid;
    let data: Vec<u8> = g
        .occupied
        .iter()
        .map(|&o| if o { 100 } else { 0 })
        .collect();
    json!({
        "timestamp": stamp(0.0),
        "frame_id": "map",
        "pose": pose_json(g.origin, 0.0),
        "column_count": g.width,
        "cell_size": {"x": g.resolution_m, "y": g.resolution_m},
        "row_stride": g.width,
        "cell_stride": 1,
        "fields": [{"name": "occupancy", "offset": 0, "type": 1}],
        "data": base64::engine::general_purpose::STANDARD.encode(data),
    })
}

/// The entities of one frame: each sailing vessel's hull and label, and its plan and local
/// goal when the run recorded them.
fn scene_json(replay: &Replay, t: f64, lifetime_s: f64) -> Value {
    let plans = replay.plans_at(t);
    let mut entities = Vec::new();
    for (i, v) in replay.vessels.iter().enumerate() {
        let Some(&(_, q)) = v.states.iter().find(|(ts, _)| (ts - t).abs() < 1e-6) else {
            continue;
        };
        let mut e = json!({
            "timestamp": stamp(t),
            "frame_id": "map",
            "id": name_of(v),
            "lifetime": stamp(lifetime_s),
            "frame_locked": false,
            "cubes": [{
                "pose": pose_json(q.position(), q.heading),
                "size": {"x": v.length_m, "y": v.beam_m, "z": 0.5},
                "color": colour(i),
            }],
            "texts": [{
                "pose": pose_json(q.position() + Vec2::new(0.0, v.beam_m + 0.5), 0.0),
                "billboard": true,
                "font_size": 14.0,
                "scale_invariant": true,
                "color": colour(i),
                "text": v.label,
            }],
            "spheres": [],
            "lines": [],
        });
        if let Some(p) = plans.and_then(|f| f.vessels.iter().find(|p| p.id == v.id)) {
            let points: Vec<Value> = p
                .planned
                .iter()
                .map(|pt| json!({"x": pt[0], "y": pt[1], "z": 0.0}))
                .collect();
            e["lines"] = json!([{
                "type": 0,
                "pose": pose_json(Vec2::new(0.0, 0.0), 0.0),
                "thickness": 0.15,
                "scale_invariant": false,
                "points": points,
                "color": colour(i),
            }]);
            e["spheres"] = json!([{
                "pose": pose_json(Vec2::new(p.goal[0], p.goal[1]), 0.0),
                "size": {"x": 0.8, "y": 0.8, "z": 0.8},
                "color": colour(i),
            }]);
        }
        entities.push(e);
    }
    json!({"deletions": [], "entities": entities})
}

/// A plan's positions as a path (headings along it).
fn plan_path(points: &[[f64; 2]], t: f64, dt_s: f64) -> Path {
    let frame = FrameConfig::default();
    let poses = points
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let next = points
                .get(k + 1)
                .or(k.checked_sub(1).and_then(|j| points.get(j)));
            let heading = match next {
                Some(n) if k + 1 < points.len() => (n[1] - p[1]).atan2(n[0] - p[0]),
                Some(n) => (p[1] - n[1]).atan2(p[0] - n[0]),
                None => 0.0,
            };
            PoseStamped {
                header: Header::new(t + k as f64 * dt_s, "map"),
                pose: frame.pose_of(Vec2::new(p[0], p[1]), heading),
            }
        })
        .collect();
    Path {
        header: Header::new(t, "map"),
        poses,
    }
}

/// Writes `replay` (a run folder, read) on `map` as MCAP to `w`.
pub fn write_mcap<W: Write + Seek>(
    w: W,
    replay: &Replay,
    map: &Map,
) -> std::io::Result<TopicCounts> {
    let opts = mcap::WriteOptions::new()
        .compression(None)
        .profile("ros2")
        .library(format!("gracht {}", env!("CARGO_PKG_VERSION")));
    let mut out = Out {
        w: opts.create(w).map_err(mcap_err)?,
        channels: BTreeMap::new(),
        schemas: BTreeMap::new(),
        counts: TopicCounts::new(),
    };
    out.json("/map", "foxglove.Grid", 0.0, &grid_json(map))?;
    let frame = FrameConfig::default();
    let mut times: Vec<f64> = replay
        .vessels
        .iter()
        .flat_map(|v| v.states.iter().map(|s| s.0))
        .collect();
    times.sort_by(f64::total_cmp);
    times.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    let mut next_plan = 0;
    for &t in &times {
        let mut transforms = Vec::new();
        for v in &replay.vessels {
            let Some(&(ts, q)) = v.states.iter().find(|(ts, _)| (ts - t).abs() < 1e-9) else {
                continue;
            };
            let name = name_of(v);
            let child = format!("{name}/base_link");
            let odom = frame.odometry_of(&q, ts, "map", &child);
            out.cdr(&format!("/{name}/odometry/filtered"), ts, &odom)?;
            let rot = Quaternion::from_yaw(q.heading);
            transforms.push(json!({
                "timestamp": stamp(ts),
                "parent_frame_id": "map",
                "child_frame_id": child,
                "translation": {"x": q.x, "y": q.y, "z": 0.0},
                "rotation": {"x": rot.x, "y": rot.y, "z": rot.z, "w": rot.w},
            }));
        }
        out.json(
            "/tf",
            "foxglove.FrameTransforms",
            t,
            &json!({"transforms": transforms}),
        )?;
        out.json(
            "/scene",
            "foxglove.SceneUpdate",
            t,
            &scene_json(replay, t, 2.0 * replay.dt_s),
        )?;
        // The plans made at this frame.
        while let Some(f) = replay.plans.get(next_plan).filter(|f| f.t <= t + 1e-9) {
            for p in &f.vessels {
                let dt = replay.dt_s * PLAN_POINT_EVERY as f64;
                out.cdr(
                    &format!("/vessel{}/plan", p.id),
                    f.t,
                    &plan_path(&p.planned, f.t, dt),
                )?;
            }
            next_plan += 1;
        }
    }
    let end = times.last().copied().unwrap_or(0.0);
    let level = if replay.outcome == "success" { 2 } else { 3 };
    out.json(
        "/log",
        "foxglove.Log",
        end,
        &json!({
            "timestamp": stamp(end),
            "level": level,
            "message": format!("{}: {}", replay.outcome, replay.caption),
            "name": "gracht",
            "file": "summary.json",
            "line": 0,
        }),
    )?;
    out.w.finish().map_err(mcap_err)?;
    Ok(out.counts)
}

/// Writes the run folder `dir` (read with its map `map`) to `out` as MCAP, through a
/// temporary file and a rename.
pub fn export_run(
    replay: &Replay,
    map: &Map,
    out: &std::path::Path,
) -> Result<TopicCounts, RosError> {
    let mut counts = TopicCounts::new();
    gracht_world::files::write_atomic_with(out, |w| {
        counts = write_mcap(w, replay, map)?;
        Ok(())
    })?;
    Ok(counts)
}
