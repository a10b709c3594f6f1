//! The map layer: land and water, obstacle polygons or the occupancy grid, and the start/goal
//! regions with their names.

use super::paint::{draw_dashed, draw_filled, fill, stroke, text_style};
use super::{DrawResult, Picture};
use crate::style::{self, darken, region_look};
use gracht_world::geometry::Aabb;
use gracht_world::{RegionTag, Vec2};
use plotters::coord::Shift;
use plotters::element::{Rectangle, Text};
use plotters::prelude::{DrawingArea, DrawingBackend};
use plotters::style::ShapeStyle;
use plotters::style::text_anchor::{HPos, VPos};

impl Picture<'_> {
    pub(super) fn draw_map<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> DrawResult<DB> {
        let map = self.map;
        if map.water.is_empty() {
            root.draw(&Rectangle::new(self.plot_rect(), fill(style::WATER, 1.0)))?;
            return self.draw_grid(root);
        }
        root.draw(&Rectangle::new(self.plot_rect(), fill(style::LAND, 1.0)))?;
        for w in &map.water {
            draw_filled(
                root,
                self.ring(&w.polygon.points),
                fill(style::WATER, 1.0),
                None,
            )?;
        }
        // Wide enough to hide the fill's staircase along slanted edges.
        let lw = self.layout.lw(1.5);
        for o in &map.obstacles {
            let c = style::obstacle_colour(o.kind);
            let edge = stroke(darken(c, 0.35), 1.0, lw);
            draw_filled(root, self.ring(&o.polygon.points), fill(c, 1.0), Some(edge))?;
        }
        Ok(())
    }

    /// The occupancy grid as runs of obstacle cells, at most one sample per canvas pixel.
    fn draw_grid<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let grid = &self.map.grid;
        let p = self.layout.plot;
        let b = Aabb {
            min: self.layout.min,
            max: self.layout.max,
        };
        let cells = |m: f64| (m / grid.resolution_m).ceil().max(1.0) as usize;
        let rows = cells(b.height()).min(p.h.max(1) as usize);
        let cols = cells(b.width()).min(p.w.max(1) as usize);
        let (dx, dy) = (b.width() / cols as f64, b.height() / rows as f64);
        let style_ = fill(style::RASTER_OBSTACLE, 1.0);
        let col_px = |c: usize| p.x + (c as f64 * p.w as f64 / cols as f64).round() as i32;
        for r in 0..rows {
            // Row r counts from the top (north) of the picture.
            let y = b.max.y - (r as f64 + 0.5) * dy;
            let y0 = p.y + (r as f64 * p.h as f64 / rows as f64).round() as i32;
            let y1 = p.y + ((r + 1) as f64 * p.h as f64 / rows as f64).round() as i32;
            let mut run: Option<usize> = None;
            for c in 0..=cols {
                let occ =
                    c < cols && grid.is_occupied(Vec2::new(b.min.x + (c as f64 + 0.5) * dx, y));
                match (occ, run) {
                    (true, None) => run = Some(c),
                    (false, Some(c0)) => {
                        root.draw(&Rectangle::new([(col_px(c0), y0), (col_px(c), y1)], style_))?;
                        run = None;
                    }
                    _ => {}
                }
            }
        }
        Ok(())
    }

    pub(super) fn draw_regions<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> DrawResult<DB> {
        let l = &self.layout;
        for r in &self.map.regions {
            let Some(tag) = style::primary_tag(&r.tags) else {
                continue;
            };
            let c = style::region_colour(tag);
            let (a, b) = self.box_px(&r.bounds);
            let (alpha, width) = region_look(tag);
            root.draw(&Rectangle::new([a, b], fill(c, alpha)))?;
            let edge = stroke(c, 0.9, l.lw(width));
            self.draw_box_edge(root, a, b, edge, tag == RegionTag::Dataset)?;
        }
        let pad = l.sz(3.0).round() as i32;
        for label in &self.labels {
            let bx = label.rect;
            root.draw(&Rectangle::new(
                [(bx.x, bx.y), (bx.x + bx.w, bx.y + bx.h)],
                fill([255, 255, 255], 0.75),
            ))?;
            root.draw(&Text::new(
                label.text.clone(),
                (bx.x + pad, bx.y + bx.h / 2),
                text_style(
                    l.fonts.label,
                    darken(label.colour, 0.2),
                    HPos::Left,
                    VPos::Center,
                ),
            ))?;
        }
        Ok(())
    }

    /// The outline of a box, corner `a` to corner `b`: solid, or dashed as dataset regions are.
    pub(super) fn draw_box_edge<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        a: (i32, i32),
        b: (i32, i32),
        edge: ShapeStyle,
        dashed: bool,
    ) -> DrawResult<DB> {
        if dashed {
            let l = &self.layout;
            let ring = vec![a, (b.0, a.1), b, (a.0, b.1), a];
            draw_dashed(root, ring, l.sz(6.0), l.sz(4.0), edge)
        } else {
            root.draw(&Rectangle::new([a, b], edge))
        }
    }
}
