//! Where the scale bar and the region names go: spots that hide the least water, no obstacle and
//! none of the run.

use super::chrome::X_DESC;
use super::{Picture, fmt_m};
use crate::error::VizError;
use crate::layout::PxRect;
use crate::style;
use gracht_world::Vec2;

/// A scale bar's box on the canvas and the length it shows.
#[derive(Clone, Debug)]
pub(crate) struct ScaleBar {
    pub(crate) rect: PxRect,
    pub(super) length_m: f64,
    /// Inside the plot (boxed) or under it (compact).
    pub(crate) inside: bool,
}

/// A region's name, placed.
#[derive(Clone, Debug)]
pub(crate) struct Label {
    pub(crate) text: String,
    pub(super) colour: [u8; 3],
    pub(crate) rect: PxRect,
}

/// What a scale bar of a given length is made of; sizes in canvas px.
#[derive(Clone, Debug)]
pub(super) struct BarParts {
    pub(super) label: String,
    pub(super) bar_w: i32,
    pub(super) bar_h: i32,
    /// Padding inside the bar's box.
    pub(super) pad: i32,
    /// The label's line height.
    pub(super) text_h: i32,
}

impl BarParts {
    /// The box around the bar and its label (of width `text_w`), px.
    fn box_size(&self, text_w: i32) -> (i32, i32) {
        (
            self.bar_w.max(text_w) + 2 * self.pad,
            self.text_h + self.bar_h + 3 * self.pad,
        )
    }
}

impl Picture<'_> {
    /// The parts of a scale bar `length_m` long, for placing and for drawing it.
    pub(super) fn bar_parts(&self, length_m: f64) -> BarParts {
        let l = &self.layout;
        BarParts {
            label: format!("{} m", fmt_m(length_m)),
            bar_w: (length_m * l.px_per_m).round() as i32,
            bar_h: l.sz(6.0).round() as i32,
            pad: l.sz(8.0).round() as i32,
            text_h: (l.fonts.tick * 1.1).round() as i32,
        }
    }

    /// Shares of a canvas box that lie on open water and on obstacle polygons (sampled).
    fn coverage(&self, r: &PxRect) -> (f64, f64) {
        let (nx, ny) = (12, 5);
        let (mut water, mut obstacle) = (0, 0);
        for a in 0..nx {
            for b in 0..ny {
                let p = self.world(
                    r.x as f64 + r.w as f64 * (a as f64 + 0.5) / nx as f64,
                    r.y as f64 + r.h as f64 * (b as f64 + 0.5) / ny as f64,
                );
                if self.map.is_free(p) {
                    water += 1;
                } else if self.map.obstacles.iter().any(|o| o.polygon.contains(p)) {
                    obstacle += 1;
                }
            }
        }
        let n = (nx * ny) as f64;
        (water as f64 / n, obstacle as f64 / n)
    }

    /// Canvas points that a scale bar or a label should not hide: every vessel's start, goal,
    /// local goal, planned trajectory and states (about one per hull length), each inflated to a
    /// box of the hull's size.
    fn scene_points(&self) -> Vec<PxRect> {
        let Some(scene) = self.scene else {
            return Vec::new();
        };
        let l = &self.layout;
        let mut out = Vec::new();
        for v in &scene.vessels {
            let r = (0.5 * v.length_m * l.px_per_m).max(l.sz(9.0)).round() as i32;
            let mut push = |p: Vec2| {
                let (x, y) = l.pxi(p);
                out.push(PxRect {
                    x: x - r,
                    y: y - r,
                    w: 2 * r,
                    h: 2 * r,
                });
            };
            push(v.start);
            push(v.goal);
            v.local_goal.into_iter().for_each(&mut push);
            let mut last: Option<Vec2> = None;
            let states = v
                .states_until(scene.time_s)
                .iter()
                .map(|(_, s)| s.position());
            for p in states.chain(v.planned.iter().copied()) {
                if last.is_none_or(|q| q.distance(p) >= 0.5 * v.length_m) {
                    push(p);
                    last = Some(p);
                }
            }
        }
        out
    }

    /// A scale bar of a round length (about a fifth of the map's width), placed along the edge of
    /// the plot where it hides the least water and no obstacle.
    pub(super) fn place_scale_bar(&self) -> Result<ScaleBar, VizError> {
        let l = &self.layout;
        let target = 0.2 * (l.max.x - l.min.x);
        let mut length_m = [
            1.0, 2.0, 5.0, 10.0, 20.0, 25.0, 50.0, 100.0, 200.0, 250.0, 500.0, 1000.0, 2000.0,
            5000.0,
        ]
        .into_iter()
        .rev()
        .find(|v| *v <= target)
        .unwrap_or(0.5);
        if length_m * l.px_per_m < l.sz(40.0) {
            length_m *= 2.0;
        }
        let parts = self.bar_parts(length_m);
        let text_w = crate::layout::text_width(&parts.label, l.fonts.tick)?;
        let (w, h) = parts.box_size(text_w);
        let inset = l.sz(10.0).round() as i32;
        let p = l.plot;
        let (x0, x1) = (p.x + inset, (p.x + p.w - inset - w).max(p.x + inset));
        let (y0, y1) = (p.y + inset, (p.y + p.h - inset - h).max(p.y + inset));
        // Candidates along the bottom, top, left and right edges, bottom-left first.
        let steps = 10;
        let mut candidates = Vec::new();
        for k in 0..=steps {
            let x = x0 + (x1 - x0) * k / steps;
            candidates.push((x, y1));
        }
        for k in 0..=steps {
            candidates.push((x0 + (x1 - x0) * k / steps, y0));
        }
        for k in 1..steps {
            let y = y1 - (y1 - y0) * k / steps;
            candidates.push((x0, y));
            candidates.push((x1, y));
        }
        let scene_pts = self.scene_points();
        let cost = |&(x, y): &(i32, i32)| {
            let r = PxRect { x, y, w, h };
            let (water, obstacle) = self.coverage(&r);
            water + 10.0 * obstacle + 20.0 * hits(&r, &scene_pts) as f64
        };
        let mut best = (f64::INFINITY, (x0, y1));
        for c in &candidates {
            let v = cost(c);
            // Only a clearly better spot moves the bar away from the bottom-left corner.
            if v < best.0 - 0.02 {
                best = (v, *c);
            }
        }
        let (x, y) = best.1;
        if best.0 >= 20.0 {
            // Every spot inside would hide part of the run: put a compact bar (label to its
            // right) under the plot's bottom-right corner, level with the x-axis title, if that
            // leaves the title free.
            let gap = l.sz(6.0).round() as i32;
            let (cw, ch) = (parts.bar_w + gap + text_w, parts.text_h.max(parts.bar_h));
            let (desc_top, _) = self.x_desc_position();
            let cy = desc_top + (l.fonts.axis * 0.55) as i32;
            let cx = p.x + p.w - cw;
            let desc_half = crate::layout::text_width(X_DESC, l.fonts.axis)? / 2;
            if cx > p.x + p.w / 2 + desc_half + 2 * gap {
                return Ok(ScaleBar {
                    rect: PxRect {
                        x: cx,
                        y: cy - ch / 2,
                        w: cw,
                        h: ch,
                    },
                    length_m,
                    inside: false,
                });
            }
        }
        Ok(ScaleBar {
            rect: PxRect { x, y, w, h },
            length_m,
            inside: true,
        })
    }

    /// Region names, each placed greedily at the candidate spot (inside a corner of its region,
    /// or just outside it) that overlaps no earlier name nor the scale bar, leaves the plot least,
    /// and hides the fewest obstacles.
    pub(super) fn place_labels(&self) -> Result<Vec<Label>, VizError> {
        let l = &self.layout;
        let size = l.fonts.label;
        let pad = l.sz(3.0).round() as i32;
        let m = l.sz(2.0).round() as i32;
        let h = (size * 1.05).round() as i32 + 2 * pad;
        let mut taken: Vec<PxRect> = self.scale_bar.iter().map(|b| b.rect).collect();
        let scene_pts = self.scene_points();
        let mut labels = Vec::new();
        for r in &self.map.regions {
            let Some(tag) = style::primary_tag(&r.tags) else {
                continue;
            };
            let visible = r.bounds.max.x > l.min.x
                && r.bounds.min.x < l.max.x
                && r.bounds.max.y > l.min.y
                && r.bounds.min.y < l.max.y;
            if !visible {
                continue;
            }
            let (a, b) = self.box_px(&r.bounds);
            let rb = PxRect {
                x: a.0,
                y: a.1,
                w: b.0 - a.0,
                h: b.1 - a.1,
            };
            let w = crate::layout::text_width(&r.name, size)? + 2 * pad;
            let candidates = [
                (rb.x + m, rb.y + m),
                (rb.x + m, rb.y + rb.h - m - h),
                (rb.x + rb.w - m - w, rb.y + m),
                (rb.x + rb.w - m - w, rb.y + rb.h - m - h),
                (rb.x, rb.y - h - m),
                (rb.x, rb.y + rb.h + m),
                (rb.x + rb.w - w, rb.y - h - m),
                (rb.x + rb.w - w, rb.y + rb.h + m),
                (rb.x + rb.w + m, rb.y + m),
                (rb.x - w - m, rb.y + m),
            ];
            let mut best: Option<(f64, PxRect)> = None;
            for (k, (x, y)) in candidates.iter().copied().enumerate() {
                let bx = PxRect { x, y, w, h };
                let collides = taken.iter().any(|o| o.overlaps(&bx));
                let (_, obstacle) = self.coverage(&bx);
                let outside_region = 1.0 - overlap_share(&bx, &rb);
                let cost = if collides { 100.0 } else { 0.0 }
                    + if bx.inside(&l.plot) { 0.0 } else { 50.0 }
                    + 8.0 * obstacle
                    + 3.0 * hits(&bx, &scene_pts).min(1) as f64
                    + 0.6 * outside_region
                    + 0.01 * k as f64;
                if best.as_ref().is_none_or(|(c, _)| cost < *c) {
                    best = Some((cost, bx));
                }
            }
            if let Some((_, rect)) = best {
                taken.push(rect);
                labels.push(Label {
                    text: r.name.clone(),
                    colour: style::region_colour(tag),
                    rect,
                });
            }
        }
        Ok(labels)
    }
}

/// How many of `boxes` overlap `r`.
fn hits(r: &PxRect, boxes: &[PxRect]) -> usize {
    boxes.iter().filter(|b| b.overlaps(r)).count()
}

/// Share of `a`'s area that lies inside `b`.
fn overlap_share(a: &PxRect, b: &PxRect) -> f64 {
    let w = (a.x + a.w).min(b.x + b.w) - a.x.max(b.x);
    let h = (a.y + a.h).min(b.y + b.h) - a.y.max(b.y);
    if w <= 0 || h <= 0 || a.w <= 0 || a.h <= 0 {
        0.0
    } else {
        (w as f64 * h as f64) / (a.w as f64 * a.h as f64)
    }
}
