//! What frames the plot: the white margins, the axes with their ticks and titles, the scale bar
//! and the picture's title and caption.

use super::paint::{fill, stroke, text_style};
use super::placement::{BarParts, ScaleBar};
use super::{DrawResult, Picture};
use crate::layout::{tick_label, ticks};
use crate::style;
use gracht_world::Vec2;
use plotters::coord::Shift;
use plotters::element::{PathElement, Rectangle, Text};
use plotters::prelude::{DrawingArea, DrawingBackend};
use plotters::style::FontTransform;
use plotters::style::text_anchor::{HPos, VPos};

/// Title of the x axis.
pub(super) const X_DESC: &str = "x (m, east)";

impl Picture<'_> {
    /// Top edge and horizontal centre of the x-axis title.
    pub(super) fn x_desc_position(&self) -> (i32, i32) {
        let l = &self.layout;
        let gap = l.sz(5.0).round() as i32;
        let bottom = l.plot.y + l.plot.h;
        (
            bottom + l.tick_len + gap + (l.fonts.tick * 1.15) as i32 + gap,
            l.plot.x + l.plot.w / 2,
        )
    }

    /// Paints the margins white, so that nothing drawn in world coordinates spills out of the
    /// plot (plotters does not clip).
    pub(super) fn cover_margins<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> DrawResult<DB> {
        let p = self.layout.plot;
        let (w, h) = (self.layout.width as i32, self.layout.height as i32);
        let white = fill([255, 255, 255], 1.0);
        for r in [
            [(0, 0), (w, p.y)],
            [(0, p.y + p.h), (w, h)],
            [(0, 0), (p.x, h)],
            [(p.x + p.w, 0), (w, h)],
        ] {
            root.draw(&Rectangle::new(r, white))?;
        }
        Ok(())
    }

    pub(super) fn draw_axes<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> DrawResult<DB> {
        let l = &self.layout;
        let p = l.plot;
        let ink = style::INK;
        let lw = l.lw(1.2);
        root.draw(&Rectangle::new(
            [(p.x, p.y), (p.x + p.w, p.y + p.h)],
            stroke(ink, 1.0, lw),
        ))?;
        let step = l.tick_step_m;
        let gap = l.sz(5.0).round() as i32;
        let bottom = p.y + p.h;
        for v in ticks(l.min.x, l.max.x, step) {
            let x = l.px(Vec2::new(v, l.min.y)).0.round() as i32;
            root.draw(&PathElement::new(
                vec![(x, bottom), (x, bottom + l.tick_len)],
                stroke(ink, 1.0, lw),
            ))?;
            root.draw(&Text::new(
                tick_label(v, step),
                (x, bottom + l.tick_len + gap),
                text_style(l.fonts.tick, ink, HPos::Center, VPos::Top),
            ))?;
        }
        let mut widest = 0;
        for v in ticks(l.min.y, l.max.y, step) {
            let y = l.px(Vec2::new(l.min.x, v)).1.round() as i32;
            root.draw(&PathElement::new(
                vec![(p.x - l.tick_len, y), (p.x, y)],
                stroke(ink, 1.0, lw),
            ))?;
            let text = tick_label(v, step);
            widest = widest.max(crate::layout::text_width(&text, l.fonts.tick).unwrap_or(0));
            root.draw(&Text::new(
                text,
                (p.x - l.tick_len - gap, y),
                text_style(l.fonts.tick, ink, HPos::Right, VPos::Center),
            ))?;
        }
        let (x_desc_y, x_desc_x) = self.x_desc_position();
        root.draw(&Text::new(
            X_DESC.to_string(),
            (x_desc_x, x_desc_y),
            text_style(l.fonts.axis, ink, HPos::Center, VPos::Top),
        ))?;
        let y_desc_x = p.x - l.tick_len - gap - widest - gap - (l.fonts.axis * 0.6) as i32;
        let style_ = text_style(l.fonts.axis, ink, HPos::Center, VPos::Center)
            .transform(FontTransform::Rotate270);
        root.draw(&Text::new(
            "y (m, north)".to_string(),
            (y_desc_x, p.y + p.h / 2),
            style_,
        ))
    }

    pub(super) fn draw_scale_bar<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        bar: &ScaleBar,
    ) -> DrawResult<DB> {
        let l = &self.layout;
        let r = bar.rect;
        let BarParts {
            label,
            bar_w,
            bar_h,
            pad,
            text_h: th,
        } = self.bar_parts(bar.length_m);
        let (bx, by, text_at, anchor) = if bar.inside {
            root.draw(&Rectangle::new(
                [(r.x, r.y), (r.x + r.w, r.y + r.h)],
                fill([255, 255, 255], 0.8),
            ))?;
            (
                r.x + (r.w - bar_w) / 2,
                r.y + r.h - pad - bar_h,
                (r.x + r.w / 2, r.y + pad + th / 2),
                HPos::Center,
            )
        } else {
            let cy = r.y + r.h / 2;
            (r.x, cy - bar_h / 2, (r.x + r.w, cy), HPos::Right)
        };
        let half = bar_w / 2;
        root.draw(&Rectangle::new(
            [(bx, by), (bx + half, by + bar_h)],
            fill(style::INK, 1.0),
        ))?;
        root.draw(&Rectangle::new(
            [(bx + half, by), (bx + bar_w, by + bar_h)],
            fill([255, 255, 255], 1.0),
        ))?;
        root.draw(&Rectangle::new(
            [(bx, by), (bx + bar_w, by + bar_h)],
            stroke(style::INK, 1.0, l.lw(1.0)),
        ))?;
        root.draw(&Text::new(
            label,
            text_at,
            text_style(l.fonts.tick, style::INK, anchor, VPos::Center),
        ))
    }

    pub(super) fn draw_titles<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> DrawResult<DB> {
        let l = &self.layout;
        let cx = l.plot.x + l.plot.w / 2;
        let cx = cx.clamp(l.width as i32 / 4, 3 * l.width as i32 / 4);
        if let Some((t, y)) = &l.title {
            root.draw(&Text::new(
                t.clone(),
                (cx, *y),
                text_style(l.fonts.title, style::INK, HPos::Center, VPos::Center),
            ))?;
        }
        if let Some((t, y)) = &l.caption {
            root.draw(&Text::new(
                t.clone(),
                (cx, *y),
                text_style(l.fonts.caption, style::MUTED, HPos::Center, VPos::Center),
            ))?;
        }
        Ok(())
    }
}
