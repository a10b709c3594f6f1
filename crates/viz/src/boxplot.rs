//! Box plots of a distribution per group and series — the paper's Figs. 6–7 (travelled distance
//! and time per map and method) — as PNG.
//!
//! Each box spans the quartiles with a line at the median; the whiskers reach the furthest values
//! within 1.5 interquartile ranges; values beyond are drawn as points. Quartiles interpolate
//! linearly between order statistics.

use crate::chart::{draw_legend, rgb};
use crate::error::VizError;
use crate::font::{FAMILY, ensure_registered};
use crate::render::save_png;
use crate::style::{INK, vessel_colour};
use plotters::prelude::*;
use std::path::Path;

/// One group of boxes (a map): a box per series (method).
#[derive(Clone, Debug, PartialEq)]
pub struct BoxGroup {
    pub label: String,
    /// Per series, its values (empty: no box).
    pub values: Vec<Vec<f64>>,
}

/// The five numbers of a box and its outliers.
#[derive(Clone, Debug, PartialEq)]
pub struct BoxStats {
    pub q1: f64,
    pub median: f64,
    pub q3: f64,
    pub whisker_low: f64,
    pub whisker_high: f64,
    pub outliers: Vec<f64>,
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    let pos = q * (sorted.len() - 1) as f64;
    let (i, f) = (pos.floor() as usize, pos - pos.floor());
    let next = sorted.get(i + 1).copied().unwrap_or(sorted[i]);
    sorted[i] + f * (next - sorted[i])
}

/// The box of `values` (finite ones); `None` when there are none.
pub fn box_stats(values: &[f64]) -> Option<BoxStats> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let (q1, median, q3) = (quantile(&v, 0.25), quantile(&v, 0.5), quantile(&v, 0.75));
    let (lo, hi) = (q1 - 1.5 * (q3 - q1), q3 + 1.5 * (q3 - q1));
    let inside: Vec<f64> = v.iter().copied().filter(|x| *x >= lo && *x <= hi).collect();
    Some(BoxStats {
        q1,
        median,
        q3,
        whisker_low: inside.first().copied().unwrap_or(q1),
        whisker_high: inside.last().copied().unwrap_or(q3),
        outliers: v.into_iter().filter(|x| *x < lo || *x > hi).collect(),
    })
}

/// The y range of every finite value, padded (8 %, at least 1; never below 0).
fn value_range(groups: &[BoxGroup]) -> (f64, f64) {
    let all: Vec<f64> = groups
        .iter()
        .flat_map(|g| g.values.iter().flatten().copied())
        .filter(|x| x.is_finite())
        .collect();
    let (lo, hi) = all
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(*x), b.max(*x))
        });
    if lo.is_finite() {
        let pad = ((hi - lo) * 0.08).max(1.0);
        ((lo - pad).max(0.0), hi + pad)
    } else {
        (0.0, 1.0)
    }
}

/// A box's outline, median, whiskers and their caps at `x`, `half` wide.
fn box_lines(x: f64, half: f64, b: &BoxStats, line: ShapeStyle) -> [PathElement<(f64, f64)>; 9] {
    [
        PathElement::new(vec![(x - half, b.q1), (x + half, b.q1)], line),
        PathElement::new(vec![(x - half, b.q3), (x + half, b.q3)], line),
        PathElement::new(vec![(x - half, b.q1), (x - half, b.q3)], line),
        PathElement::new(vec![(x + half, b.q1), (x + half, b.q3)], line),
        PathElement::new(
            vec![(x - half, b.median), (x + half, b.median)],
            rgb(INK).stroke_width(3),
        ),
        PathElement::new(vec![(x, b.q3), (x, b.whisker_high)], line),
        PathElement::new(vec![(x, b.q1), (x, b.whisker_low)], line),
        PathElement::new(
            vec![
                (x - half / 2.0, b.whisker_high),
                (x + half / 2.0, b.whisker_high),
            ],
            line,
        ),
        PathElement::new(
            vec![
                (x - half / 2.0, b.whisker_low),
                (x + half / 2.0, b.whisker_low),
            ],
            line,
        ),
    ]
}

/// Writes a box plot of `groups` (x) × `series` (colours) to a PNG at `path`.
pub fn write_box_plot(
    path: &Path,
    title: &str,
    y_label: &str,
    series: &[String],
    groups: &[BoxGroup],
) -> Result<(), VizError> {
    ensure_registered()?;
    if groups.is_empty() || series.is_empty() {
        return Err(VizError::invalid(
            path,
            "a box plot needs a group and a series",
        ));
    }
    let (lo, hi) = value_range(groups);
    let (w, h) = (320 + 220 * groups.len() as u32, 560u32);
    let mut buf = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let draw = |e: DrawingAreaErrorKind<_>| VizError::draw(path, e);
        let n = groups.len() as f64;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FAMILY, 22).into_font().color(&rgb(INK)))
            .margin(16)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..n, lo..hi)
            .map_err(draw)?;
        let labels: Vec<String> = groups.iter().map(|g| g.label.clone()).collect();
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(groups.len() * 2 + 1)
            .x_label_formatter(&|x: &f64| {
                let i = x.floor() as usize;
                if (x - x.floor() - 0.5).abs() < 1e-6 {
                    labels.get(i).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .y_desc(y_label)
            .label_style((FAMILY, 15).into_font().color(&rgb(INK)))
            .axis_desc_style((FAMILY, 16).into_font().color(&rgb(INK)))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(draw)?;
        let s_n = series.len() as f64;
        let half = 0.32 / s_n;
        for (si, name) in series.iter().enumerate() {
            let colour = rgb(vessel_colour(si));
            let mut first = true;
            for (gi, g) in groups.iter().enumerate() {
                let Some(b) = g.values.get(si).and_then(|v| box_stats(v)) else {
                    continue;
                };
                let x = gi as f64 + (si as f64 + 0.5) / s_n * 0.8 + 0.1;
                let body = chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(x - half, b.q1), (x + half, b.q3)],
                        colour.mix(0.35).filled(),
                    )))
                    .map_err(draw)?;
                if first {
                    body.label(name.as_str()).legend(move |(px, py)| {
                        Rectangle::new([(px, py - 6), (px + 14, py + 6)], colour.mix(0.6).filled())
                    });
                    first = false;
                }
                let line = colour.stroke_width(2);
                chart
                    .draw_series(box_lines(x, half, &b, line))
                    .map_err(draw)?;
                chart
                    .draw_series(
                        b.outliers
                            .iter()
                            .map(|y| Circle::new((x, *y), 3, colour.stroke_width(1))),
                    )
                    .map_err(draw)?;
            }
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight).map_err(draw)?;
        root.present().map_err(draw)?;
    }
    save_png(path, &buf, w, h)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_statistics_are_the_quartiles_whiskers_and_outliers() {
        let b = box_stats(&[1.0, 2.0, 3.0, 4.0, 5.0, 100.0, f64::NAN]).unwrap();
        // Sorted 1 2 3 4 5 100: q1 at 1.25 → 2.25, median 3.5, q3 at 3.75 → 4.75.
        assert!((b.q1 - 2.25).abs() < 1e-12 && (b.median - 3.5).abs() < 1e-12);
        assert!((b.q3 - 4.75).abs() < 1e-12);
        assert_eq!((b.whisker_low, b.whisker_high), (1.0, 5.0));
        assert_eq!(b.outliers, vec![100.0]);
        assert!(box_stats(&[]).is_none());
    }

    #[test]
    fn writes_a_png_of_the_boxes() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("d.png");
        let groups = vec![
            BoxGroup {
                label: "HG".into(),
                values: vec![vec![60.0, 62.0, 70.0, 90.0], vec![58.0, 61.0, 64.0]],
            },
            BoxGroup {
                label: "PG".into(),
                values: vec![vec![50.0, 52.0], Vec::new()],
            },
        ];
        let series = vec!["IA-MPPI-CVM".to_string(), "IA-MPPI-w/comm.".to_string()];
        write_box_plot(&path, "Distance", "m", &series, &groups).unwrap();
        let img = image::open(&path).unwrap().to_rgb8();
        assert_eq!(img.width(), 320 + 440);
        // The first series' colour (mixed with white) appears somewhere: boxes were drawn.
        let c = vessel_colour(0);
        let tinted = |p: &image::Rgb<u8>| {
            (0..3).all(|i| {
                let want = 0.35 * c[i] as f64 + 0.65 * 255.0;
                (p[i] as f64 - want).abs() < 4.0
            })
        };
        assert!(img.pixels().filter(|p| tinted(p)).count() > 200);
        assert!(write_box_plot(&path, "x", "m", &[], &groups).is_err());
    }
}
