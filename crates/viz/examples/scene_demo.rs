//! Draws a made-up four-vessel encounter on a shipped map: every vessel glides along its global
//! route at its cruise speed (no planner, no dynamics), which is enough to see what a run picture
//! looks like.
//!
//! `cargo run --release -p gracht-viz --example scene_demo -- [MAP] [OUT.png|OUT.svg] [TIME_S] [zoom]`
//!
//! `zoom` shows only the vessels' surroundings.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use gracht_viz::{RenderOptions, Scene, VesselTrack, render_map};
use gracht_world::{
    RegionTag, RouteConfig, RoutePlanner, ScenarioRequest, VesselParams, VesselState, load_shipped,
    sample_scenario,
};
use std::path::PathBuf;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().map_or("prinsengracht", String::as_str);
    let out = PathBuf::from(args.get(1).map_or("scene_demo.png", String::as_str));
    let time_s: Option<f64> = args
        .get(2)
        .map(|t| t.parse().expect("TIME_S must be a number"));
    let map = load_shipped(name, Some(0.25)).expect("map");
    let params = VesselParams::preset(&map.vessel).expect("preset");
    let planner = RoutePlanner::new(&map, RouteConfig::for_beam(params.beam_m));
    let tag = if map.region_count(RegionTag::High) > 0 {
        RegionTag::High
    } else {
        RegionTag::Low
    };
    let scenario = sample_scenario(
        &map,
        &planner,
        &params,
        &ScenarioRequest::new(4, tag, 7, &params),
    )
    .expect("scenario");
    let dt = 0.1;
    let mut scene = Scene {
        title: Some("Demo: vessels following their routes".into()),
        caption: Some(format!(
            "{} scenario, seed {}; kinematic, not a planner",
            tag.as_str(),
            7
        )),
        time_s,
        ..Scene::default()
    };
    for (v, route) in scenario.vessels.iter().zip(&scenario.routes) {
        let mut track = VesselTrack::new(
            v.id,
            format!("vessel {}", v.id),
            &params,
            v.start.position(),
            v.goal,
        );
        let speed = params.v_ref_mps * (0.8 + 0.1 * v.id as f64);
        let n = (route.length() / (speed * dt)).ceil() as usize;
        let pose = |s: f64| {
            let p = route.point_at(s);
            let ahead = route.point_at(s + 1.0) - route.point_at((s - 1.0).max(0.0));
            VesselState {
                x: p.x,
                y: p.y,
                heading: ahead.angle(),
                vx: 0.0,
                vy: 0.0,
                yaw_rate: 0.0,
            }
        };
        for k in 0..=n {
            let s = (k as f64 * speed * dt).min(route.length());
            track.push(k as f64 * dt, pose(s));
        }
        if let Some(t) = time_s {
            let s = (t * speed).min(route.length());
            track.planned = (0..=100)
                .map(|k| route.point_at(s + k as f64 * speed * dt))
                .collect();
            track.local_goal = Some(route.point_at(s + params.local_goal_radius_m));
        }
        scene.vessels.push(track);
    }
    let zoom = args.get(3).is_some_and(|a| a == "zoom");
    let opts = RenderOptions {
        show_regions: false,
        view: if zoom { scene.extent(10.0) } else { None },
        ..RenderOptions::default()
    };
    let t0 = std::time::Instant::now();
    render_map(&map, Some(&scene), &opts, &out).expect("render");
    eprintln!(
        "{} in {:.0} ms",
        out.display(),
        t0.elapsed().as_secs_f64() * 1e3
    );
}
