//! The self-contained HTML replay viewer: one file with the run's data as JSON and a small canvas
//! player (no network, no external scripts or fonts). Controls: play/pause, speed, a timeline
//! slider, step back/forward, toggles for trails, planned trajectories, estimated goals and
//! regions; hovering or clicking a vessel shows its state.
//!
//! Opened with `#selftest` in the address, the page drives its own controls (play, pause, slider,
//! step) and writes what it saw, with any JavaScript errors, into `#selftest` — how the browser
//! test checks it.

use crate::error::VizError;
use crate::replay::Replay;
use crate::style;
use gracht_world::Map;
use serde_json::{Value, json};
use std::path::Path;

const TEMPLATE: &str = include_str!("viewer.html");

fn round2(v: f64) -> f64 {
    (v * 100.0).round() / 100.0
}

fn hex(c: [u8; 3]) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

fn map_json(map: &Map) -> Value {
    let poly = |p: &gracht_world::Polygon| -> Vec<[f64; 2]> {
        p.points
            .iter()
            .map(|q| [round2(q.x), round2(q.y)])
            .collect()
    };
    let b = map.bounds();
    // A map without polygons (map_server) is sent as its occupancy grid, one string per row of
    // '1' (obstacle) and '0' (water), run-length-free but small at the map's resolution / 4.
    let raster = if map.water.is_empty() {
        let g = &map.grid;
        let step = ((0.4 / g.resolution_m).round() as usize).max(1);
        let rows: Vec<String> = (0..g.height)
            .step_by(step)
            .map(|j| {
                (0..g.width)
                    .step_by(step)
                    .map(|i| if g.occupied[g.index(i, j)] { '1' } else { '0' })
                    .collect()
            })
            .collect();
        json!({ "cell_m": g.resolution_m * step as f64, "rows": rows })
    } else {
        Value::Null
    };
    json!({
        "name": map.name,
        "title": map.title,
        "code": map.code,
        "min": [b.min.x, b.min.y],
        "max": [b.max.x, b.max.y],
        "water": map.water.iter().map(|w| poly(&w.polygon)).collect::<Vec<_>>(),
        "obstacles": map.obstacles.iter().map(|o| json!({
            "name": o.name, "colour": hex(style::obstacle_colour(o.kind)), "points": poly(&o.polygon)
        })).collect::<Vec<_>>(),
        "regions": map.regions.iter().map(|r| json!({
            "name": r.name,
            "tags": r.tags.iter().map(|t| t.as_str()).collect::<Vec<_>>(),
            "colour": hex(style::primary_tag(&r.tags).map(style::region_colour).unwrap_or(style::MUTED)),
            "min": [r.bounds.min.x, r.bounds.min.y], "max": [r.bounds.max.x, r.bounds.max.y],
        })).collect::<Vec<_>>(),
        "raster": raster,
    })
}

/// The viewer's data: the map, the vessels' states per frame and the plans.
pub fn replay_json(map: &Map, replay: &Replay) -> Value {
    let autonomous: Vec<bool> = replay
        .vessels
        .iter()
        .map(|v| v.kind.is_autonomous())
        .collect();
    let colours = style::fleet_colours(&autonomous);
    let vessels: Vec<Value> = replay
        .vessels
        .iter()
        .enumerate()
        .map(|(i, v)| {
            json!({
                "id": v.id,
                "label": v.label,
                "autonomous": v.kind.is_autonomous(),
                "colour": hex(colours[i]),
                "length": v.length_m,
                "beam": v.beam_m,
                "start": [v.start.x, v.start.y],
                "goal": [v.goal.x, v.goal.y],
                "status": v.status,
                "done_time": v.done_time_s,
                "t0": v.states.first().map(|s| s.0).unwrap_or(0.0),
                // x, y, heading, vx, vy, yaw rate per frame.
                "states": v.states.iter().map(|(_, q)| [round2(q.x), round2(q.y), (q.heading * 1e4).round() / 1e4, round2(q.vx), round2(q.vy), (q.yaw_rate * 1e4).round() / 1e4]).collect::<Vec<_>>(),
            })
        })
        .collect();
    let plans: Vec<Value> = replay
        .plans
        .iter()
        .map(|f| {
            json!({
                "t": f.t,
                "vessels": f.vessels.iter().map(|p| json!({
                    "id": p.id,
                    "goal": [round2(p.goal[0]), round2(p.goal[1])],
                    "planned": p.planned.iter().map(|q| [round2(q[0]), round2(q[1])]).collect::<Vec<_>>(),
                    "estimated": p.estimated.iter().map(|(o, g)| json!({"of": o, "goal": [round2(g[0]), round2(g[1])]})).collect::<Vec<_>>(),
                    "cooperation": p.cooperation.iter().map(|c| json!({"of": c.of, "c": round2(c.estimate), "joint": c.joint})).collect::<Vec<_>>(),
                })).collect::<Vec<_>>(),
            })
        })
        .collect();
    json!({
        "map": map_json(map),
        "colours": { "land": hex(style::LAND), "water": hex(style::WATER), "ink": hex(style::INK) },
        "caption": replay.caption,
        "outcome": replay.outcome,
        "dt": replay.dt_s,
        "goal_tolerance": replay.goal_tolerance_m,
        "duration": replay.duration_s(),
        "vessels": vessels,
        "plans": plans,
    })
}

/// The whole page. The data is JSON inside a `<script type="application/json">` block: every
/// `<`, `>` and `&` in it is written as a `\u` escape (JSON allows them only inside strings), so no
/// map, region or caption text can end the block or open a comment that swallows the viewer's
/// script. The title and the data are put into the template in one pass, so a title that
/// contains a placeholder stays text.
pub fn replay_html(map: &Map, replay: &Replay) -> String {
    let data = json_for_script(&replay_json(map, replay).to_string());
    let title = html_escape(&format!(
        "gracht replay — {} ({})",
        map.title, replay.caption
    ));
    let mut out = String::with_capacity(TEMPLATE.len() + data.len() + title.len());
    let mut rest = TEMPLATE;
    while let Some(i) = rest.find("__") {
        out.push_str(&rest[..i]);
        let tail = &rest[i..];
        if let Some(after) = tail.strip_prefix("__TITLE__") {
            out.push_str(&title);
            rest = after;
        } else if let Some(after) = tail.strip_prefix("__DATA__") {
            out.push_str(&data);
            rest = after;
        } else {
            out.push_str("__");
            rest = &tail[2..];
        }
    }
    out.push_str(rest);
    out
}

/// JSON text safe inside an HTML `<script>` element.
fn json_for_script(json: &str) -> String {
    json.replace('&', "\\u0026")
        .replace('<', "\\u003c")
        .replace('>', "\\u003e")
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Writes the viewer for `replay` to `path`.
pub fn write_replay_html(map: &Map, replay: &Replay, path: &Path) -> Result<(), VizError> {
    gracht_world::files::write_atomic(path, replay_html(map, replay).as_bytes())
        .map_err(|e| VizError::writing(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hostile_text_stays_data() {
        let json = r#"{"name":"<!--<script>","t":"</script><b>&"}"#;
        let safe = json_for_script(json);
        assert!(!safe.contains('<') && !safe.contains('>'), "{safe}");
        // Still the same JSON.
        let a: Value = serde_json::from_str(json).unwrap();
        let b: Value = serde_json::from_str(&safe).unwrap();
        assert_eq!(a, b);
        assert_eq!(TEMPLATE.matches("__TITLE__").count(), 1);
        assert_eq!(TEMPLATE.matches("__DATA__").count(), 1);
    }
}
