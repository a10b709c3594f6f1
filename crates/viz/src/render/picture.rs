//! A picture being drawn: the map, scene and options, the layout of the canvas, where the scale
//! bar and region names go; the world-to-canvas transform and the order of the layers.

use super::legend::{Swatch, legend_entries};
use super::paint::rgb;
use super::placement::{Label, ScaleBar};
use super::{DrawResult, RenderOptions};
use crate::error::VizError;
use crate::font;
use crate::layout::{Layout, LayoutInput};
use crate::scene::Scene;
use gracht_world::geometry::Aabb;
use gracht_world::{Map, Vec2};
use plotters::coord::Shift;
use plotters::prelude::{DrawingArea, DrawingBackend};

/// Everything needed to draw one picture.
pub(crate) struct Picture<'a> {
    pub(super) map: &'a Map,
    pub(super) scene: Option<&'a Scene>,
    pub(super) opts: &'a RenderOptions,
    pub(crate) layout: Layout<Swatch>,
    pub(crate) scale_bar: Option<ScaleBar>,
    pub(crate) labels: Vec<Label>,
}

impl<'a> Picture<'a> {
    /// Lays the picture out: title, legend, plot at `ss` times the size, scale bar and region
    /// names.
    pub(crate) fn new(
        map: &'a Map,
        scene: Option<&'a Scene>,
        opts: &'a RenderOptions,
        ss: u32,
    ) -> Result<Picture<'a>, VizError> {
        font::ensure_registered()?;
        let map_title = if map.code.is_empty() {
            map.title.clone()
        } else {
            format!("{} ({})", map.title, map.code)
        };
        let title = match scene.and_then(|s| s.title.as_ref()) {
            Some(t) => format!("{t} — {map_title}"),
            None => map_title,
        };
        let caption = scene.and_then(|s| s.caption.clone());

        let legend = legend_entries(map, scene, opts);

        let b = opts.view.unwrap_or_else(|| map.bounds());
        let layout = Layout::new(LayoutInput {
            min: b.min,
            max: b.max,
            width_px: opts.width_px,
            supersample: ss,
            title: Some(title),
            caption,
            legend,
        })?;
        let mut pic = Picture {
            map,
            scene,
            opts,
            layout,
            scale_bar: None,
            labels: Vec::new(),
        };
        if opts.show_scale_bar {
            pic.scale_bar = Some(pic.place_scale_bar()?);
        }
        if opts.show_regions {
            pic.labels = pic.place_labels()?;
        }
        Ok(pic)
    }

    /// The world point under a canvas position.
    pub(super) fn world(&self, x: f64, y: f64) -> Vec2 {
        let l = &self.layout;
        Vec2::new(
            l.min.x + (x - l.plot.x as f64) / l.px_per_m,
            l.min.y + (l.plot.y as f64 + l.plot.h as f64 - y) / l.px_per_m,
        )
    }

    /// Draws every layer, back to front: map, regions, scene, then margins, axes, scale bar,
    /// titles and legend over them.
    pub(super) fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        root.fill(&rgb([255, 255, 255]))?;
        self.draw_map(root)?;
        if self.opts.show_regions {
            self.draw_regions(root)?;
        }
        if let Some(scene) = self.scene {
            self.draw_scene(root, scene)?;
        }
        self.cover_margins(root)?;
        self.draw_axes(root)?;
        if let Some(bar) = &self.scale_bar {
            self.draw_scale_bar(root, bar)?;
        }
        self.draw_titles(root)?;
        self.draw_legend(root)?;
        Ok(())
    }

    /// The plot's corners on the canvas.
    pub(super) fn plot_rect(&self) -> [(i32, i32); 2] {
        let p = self.layout.plot;
        [(p.x, p.y), (p.x + p.w, p.y + p.h)]
    }

    /// The canvas corners of a world box: top-left (west, north) and bottom-right.
    pub(super) fn box_px(&self, b: &Aabb) -> ((i32, i32), (i32, i32)) {
        let l = &self.layout;
        (
            l.pxi(Vec2::new(b.min.x, b.max.y)),
            l.pxi(Vec2::new(b.max.x, b.min.y)),
        )
    }

    /// World points to canvas points.
    pub(super) fn ring(&self, pts: &[Vec2]) -> Vec<(i32, i32)> {
        pts.iter().map(|p| self.layout.pxi(*p)).collect()
    }
}
