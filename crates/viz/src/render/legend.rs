//! The legend: which entries a picture lists, and how each swatch is drawn.

use super::paint::{draw_dashed, fill, stroke, text_style};
use super::scene_layer::Marker;
use super::{DrawResult, Picture, RenderOptions, fmt_m};
use crate::scene::Scene;
use crate::style::{self, darken, region_look};
use gracht_world::map::PolygonKind;
use gracht_world::{Map, RegionTag};
use plotters::coord::Shift;
use plotters::element::{Circle, PathElement, Rectangle, Text};
use plotters::prelude::{DrawingArea, DrawingBackend};
use plotters::style::text_anchor::{HPos, VPos};

/// A legend swatch.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Swatch {
    /// A filled patch (water, land, obstacles, regions).
    Patch {
        fill: [u8; 3],
        alpha: f64,
        /// Outline colour and width (design px).
        edge: Option<([u8; 3], f64)>,
        dashed: bool,
    },
    /// A vessel's track.
    Track([u8; 3]),
    /// A planned trajectory.
    Planned([u8; 3]),
    /// A faded hull outline.
    Hull([u8; 3]),
    /// A filled hull (current or final pose).
    Pose([u8; 3]),
    Start([u8; 3]),
    Goal([u8; 3]),
    LocalGoal([u8; 3]),
}

/// The legend's entries, in order: the vessels and their markers for a scene (else water and land),
/// the obstacle kinds present, and the region tags shown. Empty when the legend is off.
pub(super) fn legend_entries(
    map: &Map,
    scene: Option<&Scene>,
    opts: &RenderOptions,
) -> Vec<(Swatch, String)> {
    if !opts.show_legend {
        return Vec::new();
    }
    let mut legend: Vec<(Swatch, String)> = Vec::new();
    if let Some(scene) = scene {
        for (v, c) in scene.vessels.iter().zip(scene.colours()) {
            legend.push((Swatch::Track(c), v.label.clone()));
        }
        if !scene.vessels.is_empty() {
            let ink = style::MUTED;
            legend.push((Swatch::Start(ink), "start".into()));
            legend.push((
                Swatch::Goal(ink),
                format!("goal ({} m tolerance)", fmt_m(scene.goal_tolerance_m)),
            ));
            if opts.hull_every_s > 0.0 {
                legend.push((
                    Swatch::Hull(ink),
                    format!("hull every {} s", fmt_m(opts.hull_every_s)),
                ));
            }
            let pose = match scene.time_s {
                Some(t) => format!("pose at t = {} s", fmt_m(t)),
                None => "final pose".to_string(),
            };
            legend.push((Swatch::Pose(ink), pose));
            if scene.vessels.iter().any(|v| v.planned.len() >= 2) {
                legend.push((Swatch::Planned(ink), "planned trajectory".into()));
            }
            if scene.vessels.iter().any(|v| v.local_goal.is_some()) {
                legend.push((Swatch::LocalGoal(ink), "local goal".into()));
            }
        }
    } else {
        legend.push((
            Swatch::Patch {
                fill: style::WATER,
                alpha: 1.0,
                edge: None,
                dashed: false,
            },
            "water".into(),
        ));
        if map.grid.occupied.iter().any(|o| *o) {
            legend.push((
                Swatch::Patch {
                    fill: style::LAND,
                    alpha: 1.0,
                    edge: Some((darken(style::LAND, 0.25), 1.0)),
                    dashed: false,
                },
                if map.water.is_empty() {
                    "obstacle / land".into()
                } else {
                    "land".into()
                },
            ));
        }
    }
    for kind in obstacle_kinds(map) {
        let c = style::obstacle_colour(kind);
        legend.push((
            Swatch::Patch {
                fill: c,
                alpha: 1.0,
                edge: Some((darken(c, 0.35), 1.5)),
                dashed: false,
            },
            style::obstacle_label(kind).into(),
        ));
    }
    if opts.show_regions {
        for tag in RegionTag::ALL {
            if map
                .regions
                .iter()
                .any(|r| style::primary_tag(&r.tags) == Some(tag))
            {
                let c = style::region_colour(tag);
                let (alpha, width) = region_look(tag);
                legend.push((
                    Swatch::Patch {
                        fill: c,
                        alpha: 2.0 * alpha,
                        edge: Some((c, width)),
                        dashed: tag == RegionTag::Dataset,
                    },
                    format!("{} region", tag.as_str()),
                ));
            }
        }
    }
    legend
}

fn obstacle_kinds(map: &Map) -> Vec<PolygonKind> {
    let order = [
        PolygonKind::Pier,
        PolygonKind::Houseboat,
        PolygonKind::Quay,
        PolygonKind::Island,
        PolygonKind::Other,
    ];
    order
        .into_iter()
        .filter(|k| {
            map.obstacles
                .iter()
                .any(|o| o.kind == *k || (*k == PolygonKind::Other && o.kind == PolygonKind::Water))
        })
        .collect()
}

impl Picture<'_> {
    pub(super) fn draw_legend<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> DrawResult<DB> {
        let l = &self.layout;
        let sw = l.swatch_w;
        for e in &l.legend {
            let (swatch, text) = (&e.entry, &e.text);
            let (x0, y) = (e.x, e.y);
            let mid = (x0 + sw / 2, y);
            match swatch {
                Swatch::Patch {
                    fill: f,
                    alpha,
                    edge,
                    dashed,
                } => {
                    let hh = l.sz(9.0).round() as i32;
                    let (a, b) = (
                        (x0 + l.sz(4.0) as i32, y - hh),
                        (x0 + sw - l.sz(4.0) as i32, y + hh),
                    );
                    root.draw(&Rectangle::new([a, b], fill(*f, *alpha)))?;
                    if let Some((c, w)) = edge {
                        let edge = stroke(*c, 1.0, l.lw(*w));
                        self.draw_box_edge(root, a, b, edge, *dashed)?;
                    }
                }
                Swatch::Track(c) => {
                    root.draw(&PathElement::new(
                        vec![(x0, y), (x0 + sw, y)],
                        stroke(*c, 1.0, l.lw(3.0)),
                    ))?;
                }
                Swatch::Planned(c) => {
                    let line = vec![(x0, y), (x0 + sw, y)];
                    draw_dashed(root, line, l.sz(7.0), l.sz(5.0), stroke(*c, 1.0, l.lw(1.8)))?;
                }
                Swatch::Hull(c) | Swatch::Pose(c) => {
                    let (hl, hb) = (l.sz(12.0) as i32, l.sz(6.0) as i32);
                    let r = [(mid.0 - hl, y - hb), (mid.0 + hl, y + hb)];
                    if matches!(swatch, Swatch::Pose(_)) {
                        root.draw(&Rectangle::new(r, fill(*c, 1.0)))?;
                        root.draw(&Rectangle::new(r, stroke(style::INK, 1.0, l.lw(1.2))))?;
                    } else {
                        root.draw(&Rectangle::new(r, fill(*c, 0.25)))?;
                        root.draw(&Rectangle::new(r, stroke(*c, 0.8, l.lw(1.2))))?;
                    }
                }
                Swatch::Start(c) => self.draw_marker(root, Marker::Start, mid, *c)?,
                Swatch::Goal(c) => {
                    let rr = l.sz(13.0).round() as i32;
                    root.draw(&Circle::new(mid, rr, stroke(*c, 0.9, l.lw(1.3))))?;
                    self.draw_marker(root, Marker::Goal, mid, *c)?;
                }
                Swatch::LocalGoal(c) => self.draw_marker(root, Marker::LocalGoal, mid, *c)?,
            }
            root.draw(&Text::new(
                text.clone(),
                (x0 + sw + l.sz(8.0).round() as i32, y),
                text_style(l.fonts.legend, style::INK, HPos::Left, VPos::Center),
            ))?;
        }
        Ok(())
    }
}
