//! Displacement error per prediction step (the paper's Fig. 4): for each model, the mean error as
//! a line and 30 % of its standard deviation as a shaded band, as PNG.

use crate::chart::{draw_legend, rgb};
use crate::error::VizError;
use crate::font::{FAMILY, ensure_registered};
use crate::render::save_png;
use crate::style::{INK, vessel_colour};
use plotters::prelude::*;
use std::path::Path;

/// One model's curve: mean and standard deviation of the error at steps 1, 2, …
#[derive(Clone, Debug, PartialEq)]
pub struct ErrorSeries {
    pub label: String,
    pub mean: Vec<f64>,
    pub std: Vec<f64>,
}

/// Fraction of the standard deviation shaded around the mean (the paper: 30 %).
pub const BAND_FRACTION: f64 = 0.3;

/// Writes the error-per-step plot of `series` (x in seconds: step k at `k·dt_s`) to `path`.
pub fn write_error_plot(
    path: &Path,
    title: &str,
    dt_s: f64,
    series: &[ErrorSeries],
) -> Result<(), VizError> {
    ensure_registered()?;
    let steps = series.iter().map(|s| s.mean.len()).max().unwrap_or(0);
    if steps == 0 || series.iter().any(|s| s.std.len() != s.mean.len()) {
        return Err(VizError::invalid(
            path,
            "an error plot needs at least one step and a std per mean",
        ));
    }
    let hi = series
        .iter()
        .flat_map(|s| {
            s.mean
                .iter()
                .zip(&s.std)
                .map(|(m, d)| m + BAND_FRACTION * d)
        })
        .filter(|x| x.is_finite())
        .fold(0.0f64, f64::max);
    let hi = if hi > 0.0 { hi * 1.08 } else { 1.0 };
    let x_max = steps as f64 * dt_s;
    let (w, h) = (720u32, 480u32);
    let mut buf = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let draw = |e: DrawingAreaErrorKind<_>| VizError::draw(path, e);
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FAMILY, 22).into_font().color(&rgb(INK)))
            .margin(16)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(0.0..x_max, 0.0..hi)
            .map_err(draw)?;
        chart
            .configure_mesh()
            .x_desc("prediction time (s)")
            .y_desc("displacement error (m)")
            .label_style((FAMILY, 15).into_font().color(&rgb(INK)))
            .axis_desc_style((FAMILY, 16).into_font().color(&rgb(INK)))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(draw)?;
        for (si, s) in series.iter().enumerate() {
            let colour = rgb(vessel_colour(si));
            let x = |k: usize| (k + 1) as f64 * dt_s;
            let mut band: Vec<(f64, f64)> = (0..s.mean.len())
                .map(|k| (x(k), s.mean[k] + BAND_FRACTION * s.std[k]))
                .collect();
            band.extend(
                (0..s.mean.len())
                    .rev()
                    .map(|k| (x(k), (s.mean[k] - BAND_FRACTION * s.std[k]).max(0.0))),
            );
            chart
                .draw_series(std::iter::once(Polygon::new(
                    band,
                    colour.mix(0.25).filled(),
                )))
                .map_err(draw)?;
            chart
                .draw_series(LineSeries::new(
                    (0..s.mean.len()).map(|k| (x(k), s.mean[k])),
                    colour.stroke_width(3),
                ))
                .map_err(draw)?
                .label(s.label.as_str())
                .legend(move |(px, py)| {
                    PathElement::new(vec![(px, py), (px + 18, py)], colour.stroke_width(3))
                });
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperLeft).map_err(draw)?;
        root.present().map_err(draw)?;
    }
    // save_png writes through a temporary file and a rename.
    save_png(path, &buf, w, h)
}
