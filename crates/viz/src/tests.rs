//! Renders small maps with scenes and checks the decoded pictures.

use crate::render::Picture;
use crate::{RenderOptions, Scene, VesselTrack, VizError, render_map, style};
use gracht_world::grid::OccupancyGrid;
use gracht_world::{Map, Vec2, VesselParams, VesselState, load_shipped, shipped_names};
use std::path::Path;

/// The straight test canal, with a pier and a houseboat.
fn straight() -> Map {
    gracht_world::test_maps::load(gracht_world::test_maps::STRAIGHT_WITH_PIER, 0.25)
}

/// The same canal as a map_server-style grid, shifted to origin (-10, 5).
fn grid_map() -> Map {
    let res = 0.25;
    let (w, h) = (400, 160);
    let origin = Vec2::new(-10.0, 5.0);
    let mut grid = OccupancyGrid::new(origin, res, w, h);
    for j in 0..h {
        for i in 0..w {
            let c = grid.cell_center(i, j);
            let water = (13.0..37.0).contains(&c.y);
            grid.occupied[j * w + i] = !water;
        }
    }
    Map::from_grid("grid-canal", grid, "grid-canal.yaml")
}

/// Two vessels: 0 going east along `y0`, 1 going west along `y0 - 6`, both for 40 s.
fn scene(x0: f64, y0: f64, time_s: Option<f64>) -> Scene {
    let p = VesselParams::preset("roboat-full").unwrap();
    let mut scene = Scene {
        title: Some("Test run".into()),
        caption: Some("success".into()),
        time_s,
        ..Scene::default()
    };
    for (id, (y, dir)) in [(y0, 1.0), (y0 - 6.0, -1.0)].into_iter().enumerate() {
        let start = Vec2::new(if dir > 0.0 { x0 } else { x0 + 70.0 }, y);
        let goal = Vec2::new(if dir > 0.0 { x0 + 70.0 } else { x0 }, y);
        let mut t = VesselTrack::new(id as u32, format!("vessel {id}"), &p, start, goal);
        for k in 0..=400 {
            let s = k as f64 * 0.1;
            let x = start.x + dir * 1.75 * s;
            let heading = if dir > 0.0 { 0.0 } else { std::f64::consts::PI };
            t.push(s, VesselState::at_rest(Vec2::new(x, y), heading));
        }
        if let Some(ts) = time_s {
            let x = start.x + dir * 1.75 * ts;
            t.planned = (0..=20).map(|k| Vec2::new(x + dir * k as f64, y)).collect();
            t.local_goal = Some(Vec2::new(x + dir * 15.0, y));
        }
        scene.vessels.push(t);
    }
    scene
}

/// Decodes a PNG; with `GRACHT_TEST_OUT=DIR` set, also keeps a copy there to look at.
fn decode(path: &Path) -> image::RgbImage {
    if let (Ok(dir), Some(name)) = (std::env::var("GRACHT_TEST_OUT"), path.file_name()) {
        std::fs::copy(path, Path::new(&dir).join(name)).unwrap();
    }
    image::open(path).unwrap().to_rgb8()
}

fn close(a: [u8; 3], b: [u8; 3], tol: i32) -> bool {
    a.iter()
        .zip(&b)
        .all(|(x, y)| (*x as i32 - *y as i32).abs() <= tol)
}

/// The output pixel of a world point (the canvas is `ss` times larger).
fn pixel_of(map: &Map, scene: Option<&Scene>, opts: &RenderOptions, p: Vec2) -> (u32, u32) {
    let pic = Picture::new(map, scene, opts, opts.supersample).unwrap();
    let (x, y) = pic.layout.px(p);
    let ss = opts.supersample as f64;
    ((x / ss) as u32, (y / ss) as u32)
}

/// Whether some pixel within `r` of `(x, y)` is within `tol` of `c`.
fn has_colour_near(
    img: &image::RgbImage,
    (x, y): (u32, u32),
    r: u32,
    c: [u8; 3],
    tol: i32,
) -> bool {
    (y.saturating_sub(r)..=y + r).any(|yy| {
        (x.saturating_sub(r)..=x + r).any(|xx| {
            xx < img.width() && yy < img.height() && close(img.get_pixel(xx, yy).0, c, tol)
        })
    })
}

fn is_blueish(c: [u8; 3]) -> bool {
    c[2] as i32 > c[0] as i32 + 40 && c[2] > 180
}

#[test]
fn png_of_a_polygon_map_with_a_scene() {
    let dir = tempfile::tempdir().unwrap();
    let map = straight();
    let sc = scene(10.0, 22.0, Some(20.0));
    let opts = RenderOptions {
        width_px: 900,
        ..RenderOptions::default()
    };
    let path = dir.path().join("run.png");
    render_map(&map, Some(&sc), &opts, &path).unwrap();
    let img = decode(&path);
    assert_eq!(img.width(), 900);
    let pic = Picture::new(&map, Some(&sc), &opts, opts.supersample).unwrap();
    assert_eq!(img.height(), pic.layout.height / opts.supersample);
    // Equal aspect: 100 m × 40 m.
    let ratio = pic.layout.plot.h as f64 / pic.layout.plot.w as f64;
    assert!((ratio - 0.4).abs() < 0.01, "{ratio}");

    let px = |p: Vec2| pixel_of(&map, Some(&sc), &opts, p);
    // Open water, away from everything drawn over it.
    let w = img
        .get_pixel(px(Vec2::new(40.0, 29.0)).0, px(Vec2::new(40.0, 29.0)).1)
        .0;
    assert!(is_blueish(w), "{w:?}");
    assert!(close(w, style::WATER, 6), "{w:?}");
    // Land, pier and houseboat.
    let land = px(Vec2::new(40.0, 3.0));
    assert!(close(img.get_pixel(land.0, land.1).0, style::LAND, 6));
    let pier = px(Vec2::new(50.0, 30.0));
    assert!(close(
        img.get_pixel(pier.0, pier.1).0,
        style::obstacle_colour(gracht_world::map::PolygonKind::Pier),
        8
    ));
    let boat = px(Vec2::new(71.0, 10.7));
    assert!(close(
        img.get_pixel(boat.0, boat.1).0,
        style::obstacle_colour(gracht_world::map::PolygonKind::Houseboat),
        8
    ));
    // Vessel 0's track (x = 10 … 45 by t = 20 s) at x = 30, between two faded hulls; vessel 1's
    // at x = 65.
    assert!(has_colour_near(
        &img,
        px(Vec2::new(32.5, 22.0)),
        1,
        style::vessel_colour(0),
        30
    ));
    assert!(has_colour_near(
        &img,
        px(Vec2::new(67.5, 16.0)),
        1,
        style::vessel_colour(1),
        30
    ));
    // Beyond the scene's time, vessel 0's track is not drawn (x = 75 is past 45 + the 20 m plan).
    assert!(!has_colour_near(
        &img,
        px(Vec2::new(72.0, 22.0)),
        2,
        style::vessel_colour(0),
        30
    ));
    // The filled hull at t = 20 s (x = 45).
    assert!(has_colour_near(
        &img,
        px(Vec2::new(44.0, 22.6)),
        1,
        style::vessel_colour(0),
        12
    ));
}

#[test]
fn cooperation_estimates_are_drawn_around_the_rated_neighbour() {
    let dir = tempfile::tempdir().unwrap();
    let map = straight();
    let opts = RenderOptions {
        width_px: 900,
        ..RenderOptions::default()
    };
    // At t = 20 s vessel 1 is at (45, 16); vessel 0 rates it 20 % and plans it jointly: a solid
    // ring in vessel 0's colour, 1 m outside vessel 1's circumscribed circle.
    let plain = scene(10.0, 22.0, Some(20.0));
    let mut rated = plain.clone();
    rated.vessels[0].cooperation = vec![(1, 0.2, true)];
    let r = 0.5 * 4.0_f64.hypot(2.0) + 1.0;
    let on_ring = Vec2::new(45.0 - r, 16.0);
    let mut seen = Vec::new();
    for (name, sc) in [("plain.png", &plain), ("rated.png", &rated)] {
        let path = dir.path().join(name);
        render_map(&map, Some(sc), &opts, &path).unwrap();
        let img = decode(&path);
        let at = pixel_of(&map, Some(sc), &opts, on_ring);
        seen.push(has_colour_near(&img, at, 1, style::vessel_colour(0), 30));
    }
    assert_eq!(seen, vec![false, true]);
}

#[test]
fn png_and_svg_of_a_grid_map() {
    let dir = tempfile::tempdir().unwrap();
    let map = grid_map();
    let sc = scene(-5.0, 28.0, None);
    let opts = RenderOptions::default();
    let png = dir.path().join("grid.PNG");
    render_map(&map, Some(&sc), &opts, &png).unwrap();
    let img = decode(&png);
    assert_eq!(img.width(), 1600);
    let px = |p: Vec2| pixel_of(&map, Some(&sc), &opts, p);
    let w = px(Vec2::new(30.0, 33.0));
    assert!(is_blueish(img.get_pixel(w.0, w.1).0));
    let land = px(Vec2::new(30.0, 8.0));
    assert!(close(
        img.get_pixel(land.0, land.1).0,
        style::RASTER_OBSTACLE,
        6
    ));
    assert!(has_colour_near(
        &img,
        px(Vec2::new(27.5, 28.0)),
        1,
        style::vessel_colour(0),
        30
    ));
    assert!(has_colour_near(
        &img,
        px(Vec2::new(27.5, 22.0)),
        1,
        style::vessel_colour(1),
        30
    ));

    let svg = dir.path().join("grid.svg");
    render_map(&map, Some(&sc), &opts, &svg).unwrap();
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg"), "{}", &text[..40]);
    assert!(text.trim_end().ends_with("</svg>"));
    assert!(text.contains("Test run — grid-canal"));
    assert!(text.contains("vessel 1"));
    let hex = |c: [u8; 3]| format!("#{:02X}{:02X}{:02X}", c[0], c[1], c[2]);
    assert!(text.contains(&hex(style::vessel_colour(0))));
    assert!(text.contains(&hex(style::WATER)));
}

#[test]
fn svg_of_a_polygon_map_without_scene() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("map.svg");
    render_map(&straight(), None, &RenderOptions::default(), &path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains("Straight test canal (ST)"));
    // Region names and the legend.
    assert!(
        text.contains(">\nwest\n") || text.contains(">west<"),
        "region label missing"
    );
    assert!(text.contains("houseboat") && text.contains("high region"));
}

#[test]
fn bad_outputs_and_inputs_are_errors_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let map = straight();
    let opts = RenderOptions::default();
    for name in ["map.jpg", "map"] {
        let path = dir.path().join(name);
        let e = render_map(&map, None, &opts, &path).unwrap_err();
        assert!(matches!(e, VizError::UnsupportedFormat { .. }), "{e}");
        let msg = e.to_string();
        assert!(msg.contains(name) && msg.contains(".png"), "{msg}");
        assert!(!path.exists());
    }
    let path = dir.path().join("nowhere").join("map.png");
    let e = render_map(&map, None, &opts, &path)
        .unwrap_err()
        .to_string();
    assert!(e.contains("map.png"), "{e}");

    let path = dir.path().join("bad.png");
    let mut sc = scene(10.0, 22.0, None);
    sc.vessels[1].states[3].1.x = f64::NAN;
    let e = render_map(&map, Some(&sc), &opts, &path)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("bad.png") && e.contains("vessel 1") && e.contains("state 3"),
        "{e}"
    );
    let e = render_map(
        &map,
        None,
        &RenderOptions {
            width_px: 5,
            ..opts.clone()
        },
        &path,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("bad.png") && e.contains("width"), "{e}");
}

/// Region names on every shipped map: none overlaps another or the scale bar, all inside the plot.
#[test]
fn region_labels_never_overlap() {
    for name in shipped_names() {
        let map = load_shipped(name, Some(0.5)).unwrap();
        let opts = RenderOptions::default();
        let pic = Picture::new(&map, None, &opts, 2).unwrap();
        assert_eq!(pic.labels.len(), map.regions.len(), "{name}");
        let bar = pic.scale_bar.as_ref().unwrap().rect;
        for (i, a) in pic.labels.iter().enumerate() {
            assert!(a.rect.inside(&pic.layout.plot), "{name}: {}", a.text);
            assert!(
                !a.rect.overlaps(&bar),
                "{name}: {} hides the scale bar",
                a.text
            );
            for b in &pic.labels[..i] {
                assert!(
                    !a.rect.overlaps(&b.rect),
                    "{name}: {} and {}",
                    a.text,
                    b.text
                );
            }
        }
    }
}

#[test]
fn a_view_shows_part_of_the_map() {
    let dir = tempfile::tempdir().unwrap();
    let map = straight();
    let sc = scene(10.0, 22.0, None);
    let view = sc.extent(5.0).unwrap();
    assert_eq!(view.min, Vec2::new(5.0, 11.0));
    assert_eq!(view.max, Vec2::new(85.0, 27.0));
    let opts = RenderOptions {
        width_px: 800,
        view: Some(view),
        ..RenderOptions::default()
    };
    let pic = Picture::new(&map, Some(&sc), &opts, 2).unwrap();
    let ratio = pic.layout.plot.h as f64 / pic.layout.plot.w as f64;
    assert!((ratio - 16.0 / 80.0).abs() < 0.01, "{ratio}");
    let path = dir.path().join("view.png");
    render_map(&map, Some(&sc), &opts, &path).unwrap();
    let img = decode(&path);
    let px = |p: Vec2| pixel_of(&map, Some(&sc), &opts, p);
    let w = px(Vec2::new(40.0, 25.0));
    assert!(is_blueish(img.get_pixel(w.0, w.1).0));
    assert!(has_colour_near(
        &img,
        px(Vec2::new(32.5, 22.0)),
        1,
        style::vessel_colour(0),
        30
    ));

    // A grid map seen through a view reaching past its edge.
    let gmap = grid_map();
    let opts = RenderOptions {
        view: Some(gracht_world::geometry::Aabb {
            min: Vec2::new(-20.0, 0.0),
            max: Vec2::new(20.0, 40.0),
        }),
        ..RenderOptions::default()
    };
    let path = dir.path().join("grid-view.png");
    render_map(&gmap, None, &opts, &path).unwrap();
    let img = decode(&path);
    let px = |p: Vec2| pixel_of(&gmap, None, &opts, p);
    let w = px(Vec2::new(0.0, 25.0));
    assert!(is_blueish(img.get_pixel(w.0, w.1).0));
    // West of the grid (x < -10) counts as obstacle.
    let out = px(Vec2::new(-15.0, 25.0));
    assert!(close(
        img.get_pixel(out.0, out.1).0,
        style::RASTER_OBSTACLE,
        6
    ));

    let bad = RenderOptions {
        view: Some(gracht_world::geometry::Aabb {
            min: Vec2::new(5.0, 5.0),
            max: Vec2::new(5.0, 9.0),
        }),
        ..RenderOptions::default()
    };
    let e = render_map(&map, None, &bad, &path).unwrap_err().to_string();
    assert!(e.contains("view") && e.contains("grid-view.png"), "{e}");
}

#[test]
fn hostile_map_text_cannot_break_the_html_replay() {
    let text = gracht_world::test_maps::STRAIGHT_WITH_PIER
        .replace(
            "title = \"Straight test canal\"",
            "title = \"Canal __DATA__ & co\"",
        )
        .replace("name = \"west\"", "name = \"<!--<script>west</script>\"")
        .replace(
            "goals = [\"west\"]",
            "goals = [\"<!--<script>west</script>\"]",
        );
    let map = gracht_world::Map::from_toml_str(&text, "hostile.toml", Some(0.25)).unwrap();
    let p = VesselParams::preset("roboat-full").unwrap();
    let replay = crate::Replay {
        dir: std::path::PathBuf::from("."),
        map: "hostile.toml".into(),
        caption: "a caption with __TITLE__ and </script>".into(),
        outcome: "success".into(),
        dt_s: 0.1,
        goal_tolerance_m: 2.0,
        vessels: vec![crate::replay::ReplayVessel {
            id: 0,
            label: "vessel 0".into(),
            kind: Default::default(),
            length_m: p.length_m,
            beam_m: p.beam_m,
            start: Vec2::new(10.0, 20.0),
            goal: Vec2::new(90.0, 20.0),
            states: vec![(0.0, VesselState::at_rest(Vec2::new(10.0, 20.0), 0.0))],
            status: "done".into(),
            done_time_s: Some(0.0),
        }],
        plans: Vec::new(),
    };
    let html = crate::html::replay_html(&map, &replay);
    let template = include_str!("viewer.html");
    // As many script elements as the viewer has, and the data block is whole JSON.
    assert_eq!(
        html.matches("<script").count(),
        template.matches("<script").count()
    );
    assert!(!html.contains("<!--<script>"));
    let start = html
        .find(r#"<script id="data" type="application/json">"#)
        .unwrap();
    let body = &html[start..];
    let body = &body[body.find('>').unwrap() + 1..body.find("</script>").unwrap()];
    let data: serde_json::Value = serde_json::from_str(body).unwrap();
    assert_eq!(
        data["map"]["regions"][0]["name"],
        "<!--<script>west</script>"
    );
    // The title keeps the placeholder as text, escaped, and no JSON in it.
    let title = &html[html.find("<title>").unwrap()..html.find("</title>").unwrap()];
    assert!(
        title.contains("Canal __DATA__ &amp; co") && !title.contains('{'),
        "{title}"
    );
    assert!(title.contains("__TITLE__ and &lt;/script&gt;"), "{title}");
}
