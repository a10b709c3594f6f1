//! Where everything goes on the canvas: the plot area at an equal aspect ratio (1 m in x is 1 m in
//! y), the axis label areas, the title lines and the legend rows below the plot. All sizes are in
//! canvas pixels (the PNG's supersampled pixels), scaled from a design for a 1600 px wide picture.

use crate::error::VizError;
use crate::font::FAMILY;
use gracht_world::Vec2;
use plotters::style::IntoFont;

/// Design width the pixel constants below are chosen for.
const DESIGN_WIDTH_PX: f64 = 1600.0;
/// Text and line sizes never shrink below this share of the 1600 px design.
const MIN_SCALE: f64 = 0.75;
/// The plot is never taller than this multiple of the picture's width.
const MAX_ASPECT: f64 = 2.0;

/// An axis-aligned pixel rectangle, `(x, y)` its upper-left corner.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PxRect {
    pub x: i32,
    pub y: i32,
    pub w: i32,
    pub h: i32,
}

impl PxRect {
    pub fn overlaps(&self, o: &PxRect) -> bool {
        self.x < o.x + o.w && o.x < self.x + self.w && self.y < o.y + o.h && o.y < self.y + self.h
    }
    pub fn inside(&self, o: &PxRect) -> bool {
        self.x >= o.x
            && self.y >= o.y
            && self.x + self.w <= o.x + o.w
            && self.y + self.h <= o.y + o.h
    }
}

/// Font sizes, px.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Fonts {
    pub title: f64,
    pub caption: f64,
    pub tick: f64,
    pub axis: f64,
    pub legend: f64,
    pub label: f64,
}

/// One legend entry laid out: the swatch's left edge and the row's vertical centre.
#[derive(Clone, Debug)]
pub(crate) struct PlacedEntry<E> {
    pub entry: E,
    pub text: String,
    pub x: i32,
    pub y: i32,
}

#[derive(Clone, Debug)]
pub(crate) struct Layout<E> {
    /// Canvas pixels per design pixel (includes supersampling).
    pub s: f64,
    pub width: u32,
    pub height: u32,
    pub plot: PxRect,
    /// World bounds shown in the plot.
    pub min: Vec2,
    pub max: Vec2,
    /// Canvas pixels per metre (the same in x and y).
    pub px_per_m: f64,
    pub fonts: Fonts,
    /// Title and caption with the vertical centre of their lines.
    pub title: Option<(String, i32)>,
    pub caption: Option<(String, i32)>,
    /// Spacing of the axis ticks, m.
    pub tick_step_m: f64,
    pub tick_len: i32,
    pub legend: Vec<PlacedEntry<E>>,
    /// Width of a legend swatch.
    pub swatch_w: i32,
}

/// Width of `text` in `size_px` of the embedded font.
pub(crate) fn text_width(text: &str, size_px: f64) -> Result<i32, VizError> {
    let (w, _) = (FAMILY, size_px)
        .into_font()
        .box_size(text)
        .map_err(|_| VizError::Font)?;
    Ok(w as i32)
}

/// A "nice" step (1, 2 or 5 × 10ⁿ) at least `raw`.
pub(crate) fn nice_step(raw: f64) -> f64 {
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let mag = 10f64.powf(raw.log10().floor());
    for m in [1.0, 2.0, 5.0, 10.0] {
        if m * mag >= raw * (1.0 - 1e-9) {
            return m * mag;
        }
    }
    10.0 * mag
}

/// Formats a tick value with the decimals the step needs, never as `-0`.
pub(crate) fn tick_label(v: f64, step: f64) -> String {
    let decimals = if step >= 1.0 {
        0
    } else {
        (-step.log10()).ceil().clamp(0.0, 6.0) as usize
    };
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

/// Multiples of `step` within `[lo, hi]`.
pub(crate) fn ticks(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// What the layout needs to know besides the map bounds.
pub(crate) struct LayoutInput<E> {
    pub min: Vec2,
    pub max: Vec2,
    pub width_px: u32,
    pub supersample: u32,
    pub title: Option<String>,
    pub caption: Option<String>,
    /// Legend entries with their label texts.
    pub legend: Vec<(E, String)>,
}

/// The tick spacing, m: about one label per 130 design px of plot width, and at least two ticks
/// on the shorter axis of a flat or tall view.
fn tick_step(min: Vec2, max: Vec2, s: f64, wf: f64) -> f64 {
    let extent = max - min;
    let plot_w_guess = wf - 130.0 * s;
    let mut step = nice_step(extent.x * 130.0 * s / plot_w_guess.max(1.0));
    while ticks(min.y, max.y, step).len() < 2 || ticks(min.x, max.x, step).len() < 2 {
        let smaller = nice_step(step * 0.45);
        if !(smaller < step && smaller > 1e-6) {
            break;
        }
        step = smaller;
    }
    step
}

/// Where the legend goes: the frame its rows are laid out in.
struct LegendFrame<'a> {
    s: f64,
    font: f64,
    swatch_w: i32,
    width: i32,
    margin: i32,
    plot: &'a PxRect,
    top: i32,
}

/// The legend's entries in rows under the plot, each row centred under it; and the rows'
/// height.
fn place_legend<E: Clone>(
    entries: Vec<(E, String)>,
    f: &LegendFrame<'_>,
) -> Result<(Vec<PlacedEntry<E>>, i32), VizError> {
    let (s, swatch_w, width, margin, plot, legend_top) =
        (f.s, f.swatch_w, f.width, f.margin, f.plot, f.top);
    let gap = (8.0 * s).round() as i32;
    let spacing = (26.0 * s).round() as i32;
    let row_h = (f.font * 1.7).round() as i32;
    let avail = width - 2 * margin;
    let mut rows: Vec<Vec<(E, String, i32)>> = Vec::new();
    let mut row_w = 0;
    for (entry, text) in entries {
        let w = swatch_w + gap + text_width(&text, f.font)?;
        let need = if row_w == 0 { w } else { row_w + spacing + w };
        match rows.last_mut() {
            Some(row) if need <= avail => {
                row.push((entry, text, w));
                row_w = need;
            }
            _ => {
                rows.push(vec![(entry, text, w)]);
                row_w = w;
            }
        }
    }
    let mut legend = Vec::new();
    for (r, row) in rows.iter().enumerate() {
        let total: i32 =
            row.iter().map(|(_, _, w)| *w).sum::<i32>() + spacing * (row.len() as i32 - 1);
        let centre = plot.x + plot.w / 2;
        let mut x = (centre - total / 2).clamp(margin, (width - margin - total).max(margin));
        let y = legend_top + r as i32 * row_h + row_h / 2;
        for (entry, text, w) in row {
            legend.push(PlacedEntry {
                entry: entry.clone(),
                text: text.clone(),
                x,
                y,
            });
            x += w + spacing;
        }
    }
    Ok((legend, rows.len() as i32 * row_h))
}

impl<E: Clone> Layout<E> {
    pub fn new(input: LayoutInput<E>) -> Result<Layout<E>, VizError> {
        let ss = input.supersample as f64;
        let width = input.width_px * input.supersample;
        let wf = width as f64;
        let s = ss * (input.width_px as f64 / DESIGN_WIDTH_PX).max(MIN_SCALE);
        let fonts = Fonts {
            title: 30.0 * s,
            caption: 21.0 * s,
            tick: 18.0 * s,
            axis: 19.0 * s,
            legend: 19.0 * s,
            label: 14.0 * s,
        };
        let margin = (18.0 * s).round() as i32;
        let extent = input.max - input.min;

        // Title lines (shrunk to fit the width if needed).
        let mut fonts = fonts;
        let mut y = margin;
        let mut line = |text: Option<String>, size: &mut f64| -> Result<_, VizError> {
            let Some(text) = text else { return Ok(None) };
            // The measured width runs a few per cent short of the drawn one (kerning and the
            // spaces' advance): keep 6 % in hand, so that a long caption is never cut.
            let w = text_width(&text, *size)? as f64 * 1.06;
            let avail = wf - 2.0 * margin as f64;
            if w > avail {
                *size *= avail / w;
            }
            let h = (*size * 1.3).round() as i32;
            let centre = y + h / 2;
            y += h;
            Ok(Some((text, centre)))
        };
        let title = line(input.title, &mut fonts.title)?;
        let caption = line(input.caption, &mut fonts.caption)?;
        let top = if title.is_some() || caption.is_some() {
            y + (10.0 * s) as i32
        } else {
            margin
        };

        // Ticks: about one label per 130 design px of plot width.
        let tick_len = (7.0 * s).round() as i32;
        let tick_step_m = tick_step(input.min, input.max, s, wf);
        let mut widest_y = 0;
        for v in ticks(input.min.y, input.max.y, tick_step_m) {
            widest_y = widest_y.max(text_width(&tick_label(v, tick_step_m), fonts.tick)?);
        }
        let widest_x_last = ticks(input.min.x, input.max.x, tick_step_m)
            .last()
            .map(|v| text_width(&tick_label(*v, tick_step_m), fonts.tick))
            .transpose()?
            .unwrap_or(0);
        let y_label_w = tick_len + (6.0 * s) as i32 + widest_y + (fonts.axis * 1.6) as i32;
        let x_label_h = tick_len + (fonts.tick * 1.2) as i32 + (fonts.axis * 1.7) as i32;
        let right = margin.max(widest_x_last / 2 + (4.0 * s) as i32);
        let left = margin + y_label_w;

        // Plot at an equal aspect ratio, never taller than MAX_ASPECT × the width.
        let mut plot_w = (width as i32 - left - right).max(16);
        let aspect = extent.y / extent.x;
        let mut plot_h = (plot_w as f64 * aspect).round().max(1.0) as i32;
        let max_h = (wf * MAX_ASPECT) as i32;
        let mut plot_x = left;
        if plot_h > max_h {
            plot_h = max_h;
            let w = ((plot_h as f64 / aspect).round() as i32).max(1);
            plot_x = left + (plot_w - w) / 2;
            plot_w = w;
        }
        let plot = PxRect {
            x: plot_x,
            y: top,
            w: plot_w,
            h: plot_h,
        };
        let px_per_m = plot_w as f64 / extent.x;

        // Legend rows under the x axis, each row centred under the plot.
        let swatch_w = (36.0 * s).round() as i32;
        let legend_top = plot.y + plot.h + x_label_h + (6.0 * s) as i32;
        let (legend, legend_h) = place_legend(
            input.legend,
            &LegendFrame {
                s,
                font: fonts.legend,
                swatch_w,
                width: width as i32,
                margin,
                plot: &plot,
                top: legend_top,
            },
        )?;
        let bottom = legend_top + legend_h + margin;
        let height = bottom.max(plot.y + plot.h + x_label_h + margin) as u32;

        Ok(Layout {
            s,
            width,
            height,
            plot,
            min: input.min,
            max: input.max,
            px_per_m,
            fonts,
            title,
            caption,
            tick_step_m,
            tick_len,
            legend,
            swatch_w,
        })
    }

    /// Canvas position of a world point (unclamped, may lie outside the plot).
    pub fn px(&self, p: Vec2) -> (f64, f64) {
        (
            self.plot.x as f64 + (p.x - self.min.x) * self.px_per_m,
            self.plot.y as f64 + self.plot.h as f64 - (p.y - self.min.y) * self.px_per_m,
        )
    }

    /// Canvas pixel of a world point, clamped to a band around the plot so that far-away points
    /// cannot overflow the rasteriser.
    pub fn pxi(&self, p: Vec2) -> (i32, i32) {
        let (x, y) = self.px(p);
        let pad = (self.plot.w.max(self.plot.h) * 2) as f64;
        let cx = x.clamp(
            self.plot.x as f64 - pad,
            (self.plot.x + self.plot.w) as f64 + pad,
        );
        let cy = y.clamp(
            self.plot.y as f64 - pad,
            (self.plot.y + self.plot.h) as f64 + pad,
        );
        (cx.round() as i32, cy.round() as i32)
    }

    /// A design size in canvas pixels.
    pub fn sz(&self, design_px: f64) -> f64 {
        design_px * self.s
    }
    /// A design line width in whole canvas pixels (at least 1).
    pub fn lw(&self, design_px: f64) -> u32 {
        (design_px * self.s).round().max(1.0) as u32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_steps_and_ticks() {
        assert_eq!(nice_step(3.1), 5.0);
        assert_eq!(nice_step(31.0), 50.0);
        assert_eq!(nice_step(10.0), 10.0);
        assert_eq!(nice_step(0.013), 0.02);
        assert_eq!(
            ticks(0.0, 74.0, 10.0),
            vec![0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0]
        );
        assert_eq!(ticks(-5.0, 15.0, 5.0), vec![-5.0, 0.0, 5.0, 10.0, 15.0]);
        assert_eq!(tick_label(-0.0, 5.0), "0");
        assert_eq!(tick_label(2.5, 0.5), "2.5");
        assert_eq!(tick_label(-20.0, 10.0), "-20");
    }
}
