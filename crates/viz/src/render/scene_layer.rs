//! The scene layer: each vessel's track, faded hulls, planned trajectory, start, goal, local goal
//! and current pose, and the marker shapes the legend shares.

use super::paint::{draw_dashed, draw_filled, fill, stroke, text_style};
use super::{DrawResult, Picture};
use crate::scene::{Scene, VesselTrack};
use crate::style;
use gracht_world::{Vec2, VesselState};
use plotters::coord::Shift;
use plotters::element::{Circle, PathElement, Text};
use plotters::prelude::{DrawingArea, DrawingBackend};
use plotters::style::text_anchor::{HPos, VPos};

/// The marker shapes of a scene, which the legend shows too.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Marker {
    Start,
    Goal,
    LocalGoal,
}

/// The pose shown as the filled hull: the last state at or before the scene's time.
fn current_state(track: &VesselTrack, time_s: Option<f64>) -> Option<VesselState> {
    track.states_until(time_s).last().map(|(_, s)| *s)
}

impl Picture<'_> {
    fn hull_ring(&self, track: &VesselTrack, s: &VesselState) -> Vec<(i32, i32)> {
        let hull = gracht_world::OrientedRect {
            center: s.position(),
            heading: s.heading,
            half_length: 0.5 * track.length_m,
            half_beam: 0.5 * track.beam_m,
        };
        self.ring(&hull.corners())
    }

    pub(super) fn draw_scene<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        scene: &Scene,
    ) -> DrawResult<DB> {
        let l = &self.layout;
        let t = scene.time_s;
        let colours = scene.colours();
        // Tracks and faded hulls first, then plans, markers and the current poses on top.
        for (i, v) in scene.vessels.iter().enumerate() {
            let c = colours[i];
            let states = v.states_until(t);
            let pts: Vec<(i32, i32)> = states.iter().map(|(_, s)| l.pxi(s.position())).collect();
            if pts.len() >= 2 {
                if v.autonomous {
                    root.draw(&PathElement::new(pts, stroke(c, 1.0, l.lw(2.5))))?;
                } else {
                    // Non-cooperative traffic: a dotted track.
                    draw_dashed(root, pts, l.sz(3.0), l.sz(3.0), stroke(c, 1.0, l.lw(2.5)))?;
                }
            }
            if self.opts.hull_every_s > 0.0
                && let (Some(first), Some(last)) = (states.first(), states.last())
            {
                let every = self.opts.hull_every_s;
                let mut picks = Vec::new();
                let mut k = 0usize;
                loop {
                    let tk = first.0 + k as f64 * every;
                    if tk > last.0 - 0.5 * every {
                        break;
                    }
                    let idx = states.partition_point(|(ts, _)| *ts < tk);
                    if let Some(s) = states.get(idx) {
                        picks.push(s.1);
                    }
                    k += 1;
                }
                let n = picks.len().max(2) as f64;
                for (j, s) in picks.iter().enumerate() {
                    let alpha = 0.15 + 0.45 * j as f64 / (n - 1.0);
                    let edge = stroke(c, alpha, l.lw(1.2));
                    draw_filled(
                        root,
                        self.hull_ring(v, s),
                        fill(c, alpha * 0.35),
                        Some(edge),
                    )?;
                }
            }
        }
        for (i, v) in scene.vessels.iter().enumerate() {
            let c = colours[i];
            if v.planned.len() >= 2 {
                let pts = self.ring(&v.planned);
                draw_dashed(root, pts, l.sz(7.0), l.sz(5.0), stroke(c, 0.95, l.lw(1.8)))?;
            }
        }
        for (i, v) in scene.vessels.iter().enumerate() {
            let c = colours[i];
            self.draw_marker(root, Marker::Start, l.pxi(v.start), c)?;
            self.draw_goal(root, v.goal, c, scene.goal_tolerance_m)?;
        }
        for (i, v) in scene.vessels.iter().enumerate() {
            let c = colours[i];
            if let Some(s) = current_state(v, t) {
                self.draw_pose(root, v, &s, c)?;
            }
            if let Some(g) = v.local_goal {
                self.draw_marker(root, Marker::LocalGoal, l.pxi(g), c)?;
            }
        }
        // Cooperation estimates: around each rated neighbour, a ring per rater in the rater's
        // colour (solid: planned jointly, dashed: a fixed obstacle) and the estimate in per cent.
        let mut rings: std::collections::BTreeMap<gracht_world::AgentId, usize> =
            Default::default();
        for (i, v) in scene.vessels.iter().enumerate() {
            let c = colours[i];
            for &(of, estimate, joint) in &v.cooperation {
                let Some(o) = scene.vessels.iter().find(|o| o.id == of) else {
                    continue;
                };
                let Some(s) = current_state(o, t) else {
                    continue;
                };
                let k = rings.entry(of).or_default();
                let r = 0.5 * o.length_m.hypot(o.beam_m) + 1.0 + 1.2 * *k as f64;
                *k += 1;
                let n = 48;
                let circle: Vec<(i32, i32)> = (0..=n)
                    .map(|j| {
                        let a = std::f64::consts::TAU * j as f64 / n as f64;
                        l.pxi(s.position() + Vec2::from_angle(a) * r)
                    })
                    .collect();
                let line = stroke(c, 0.9, l.lw(1.4));
                if joint {
                    root.draw(&PathElement::new(circle, line))?;
                } else {
                    draw_dashed(root, circle, l.sz(3.0), l.sz(3.0), line)?;
                }
                let at = l.pxi(s.position() + Vec2::new(r * 0.71, r * 0.71));
                root.draw(&Text::new(
                    format!("{:.0}%", 100.0 * estimate.clamp(0.0, 1.0)),
                    (at.0 + l.sz(2.0) as i32, at.1),
                    text_style(l.fonts.tick, c, HPos::Left, VPos::Bottom),
                ))?;
            }
        }
        Ok(())
    }

    fn draw_goal<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        g: Vec2,
        c: [u8; 3],
        tolerance_m: f64,
    ) -> DrawResult<DB> {
        let l = &self.layout;
        if tolerance_m > 0.0 {
            let n = 72;
            let circle: Vec<(i32, i32)> = (0..=n)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / n as f64;
                    l.pxi(g + Vec2::from_angle(a) * tolerance_m)
                })
                .collect();
            draw_dashed(
                root,
                circle,
                l.sz(4.0),
                l.sz(3.0),
                stroke(c, 0.9, l.lw(1.3)),
            )?;
        }
        self.draw_marker(root, Marker::Goal, l.pxi(g), c)
    }

    /// A marker centred on a canvas point: a white disc ringed in `c` (start), a star (goal) or a
    /// diamond (local goal) filled with `c`.
    pub(super) fn draw_marker<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        marker: Marker,
        at: (i32, i32),
        c: [u8; 3],
    ) -> DrawResult<DB> {
        let l = &self.layout;
        match marker {
            Marker::Start => {
                let r = l.sz(5.5).round() as i32;
                root.draw(&Circle::new(at, r, fill([255, 255, 255], 1.0)))?;
                root.draw(&Circle::new(at, r, stroke(c, 1.0, l.lw(2.2))))
            }
            Marker::Goal => {
                let (ro, ri) = (l.sz(9.0), l.sz(3.8));
                let pts: Vec<(i32, i32)> = (0..10)
                    .map(|k| {
                        let r = if k % 2 == 0 { ro } else { ri };
                        let a = std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * k as f64 / 5.0;
                        (
                            at.0 + (r * a.cos()).round() as i32,
                            at.1 - (r * a.sin()).round() as i32,
                        )
                    })
                    .collect();
                let edge = stroke(style::INK, 0.9, l.lw(1.0));
                draw_filled(root, pts, fill(c, 1.0), Some(edge))
            }
            Marker::LocalGoal => {
                let r = l.sz(7.0).round() as i32;
                let pts = vec![
                    (at.0, at.1 - r),
                    (at.0 + r, at.1),
                    (at.0, at.1 + r),
                    (at.0 - r, at.1),
                ];
                let edge = stroke([255, 255, 255], 1.0, l.lw(1.5));
                draw_filled(root, pts, fill(c, 1.0), Some(edge))
            }
        }
    }

    /// The filled hull with a white chevron towards the bow.
    fn draw_pose<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        track: &VesselTrack,
        s: &VesselState,
        c: [u8; 3],
    ) -> DrawResult<DB> {
        let l = &self.layout;
        if !track.autonomous {
            // Non-cooperative traffic: a hollow hull in its colour.
            let edge = stroke(c, 1.0, l.lw(2.4));
            return draw_filled(
                root,
                self.hull_ring(track, s),
                fill([255, 255, 255], 0.85),
                Some(edge),
            );
        }
        let edge = stroke(style::INK, 1.0, l.lw(1.2));
        draw_filled(root, self.hull_ring(track, s), fill(c, 1.0), Some(edge))?;
        let f = Vec2::from_angle(s.heading);
        let side = f.perp();
        let p = s.position();
        let (hl, hb) = (0.5 * track.length_m, 0.5 * track.beam_m);
        let tip = p + f * (0.8 * hl);
        let chevron = [
            p + f * (0.15 * hl) + side * (0.55 * hb),
            tip,
            p + f * (0.15 * hl) - side * (0.55 * hb),
        ];
        root.draw(&PathElement::new(
            self.ring(&chevron),
            stroke([255, 255, 255], 1.0, l.lw(1.4)),
        ))
    }
}
