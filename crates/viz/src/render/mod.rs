//! [`render_map`]: a map, optionally with a [`Scene`] over it, as a PNG or SVG picture.
//!
//! This file holds the options, the entry points, their checks and the PNG/SVG output. The
//! drawing is split by job, each part an `impl Picture` of its own:
//! - `picture`: the [`Picture`] (construction, world ↔ canvas transform, layer order);
//! - `placement`: where the scale bar and the region names go;
//! - `map_layer`: water, obstacles, the occupancy grid and the regions;
//! - `scene_layer`: tracks, hulls, plans, starts, goals and poses;
//! - `chrome`: margins, axes, the scale bar, title and caption;
//! - `legend`: the legend's entries and swatches;
//! - `paint`: plotters fills, strokes and text styles.

use crate::error::VizError;
use crate::scene::{Scene, VesselTrack};
use gracht_world::Map;
use gracht_world::geometry::Aabb;
pub(crate) use picture::Picture;
use plotters::prelude::{BitMapBackend, DrawingAreaErrorKind, DrawingBackend};
use plotters::prelude::{IntoDrawingArea, SVGBackend};
use std::path::Path;

mod chrome;
mod legend;
mod map_layer;
mod paint;
mod picture;
mod placement;
mod scene_layer;

/// How a picture is drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderOptions {
    /// Picture width, px (default: 1600). The height follows from the map's aspect ratio (equal
    /// scales in x and y), plus the title and the legend.
    pub width_px: u32,
    /// Draw the map's start/goal regions, coloured by tag, with their names (default: true).
    pub show_regions: bool,
    /// Interval between the hull outlines drawn along each track, s; 0 draws none (default: 5).
    pub hull_every_s: f64,
    /// Draw the legend under the plot (default: true).
    pub show_legend: bool,
    /// Draw a scale bar in the corner of the plot that hides the least water (default: true).
    pub show_scale_bar: bool,
    /// PNG only: draw at this multiple of the size and average down, for smooth edges, 1–4
    /// (default: 2). Lowered automatically when the canvas would exceed 120 million pixels.
    pub supersample: u32,
    /// The world rectangle shown, m (default: `None`, the whole map). See [`Scene::extent`] for
    /// a view around the vessels.
    pub view: Option<Aabb>,
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            width_px: 1600,
            show_regions: true,
            hull_every_s: 5.0,
            show_legend: true,
            show_scale_bar: true,
            supersample: 2,
            view: None,
        }
    }
}

/// Largest canvas, in pixels, before supersampling is reduced.
const MAX_CANVAS_PX: u64 = 120_000_000;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Png,
    Svg,
}

/// Renders `map` (and `scene` over it, if given) to `path`, a `.png` or `.svg` file (the format
/// follows the extension, case-insensitive). The map is drawn from its polygons when it has them
/// (TOML maps), otherwise from its occupancy grid (map_server maps). Does not create folders.
pub fn render_map(
    map: &Map,
    scene: Option<&Scene>,
    opts: &RenderOptions,
    path: &Path,
) -> Result<(), VizError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let format = match ext.as_deref() {
        Some("png") => Format::Png,
        Some("svg") => Format::Svg,
        Some(other) => {
            return Err(VizError::UnsupportedFormat {
                path: path.to_path_buf(),
                ext: format!("`.{other}`"),
            });
        }
        None => {
            return Err(VizError::UnsupportedFormat {
                path: path.to_path_buf(),
                ext: "(no extension)".to_string(),
            });
        }
    };
    validate(map, scene, opts, path)?;

    let mut ss = if format == Format::Png {
        opts.supersample
    } else {
        1
    };
    loop {
        let pic = Picture::new(map, scene, opts, ss)?;
        let canvas = pic.layout.width as u64 * pic.layout.height as u64;
        if canvas > MAX_CANVAS_PX {
            if ss > 1 {
                ss -= 1;
                continue;
            }
            return Err(too_large(path, pic.layout.width, pic.layout.height));
        }
        return match format {
            Format::Png => write_png(&pic, ss, path),
            Format::Svg => write_svg(&pic, path),
        };
    }
}

fn validate(
    map: &Map,
    scene: Option<&Scene>,
    opts: &RenderOptions,
    path: &Path,
) -> Result<(), VizError> {
    if !(200..=12_000).contains(&opts.width_px) {
        return Err(VizError::invalid(
            path,
            format!("width {} px must be in [200, 12000]", opts.width_px),
        ));
    }
    if !(1..=4).contains(&opts.supersample) {
        return Err(VizError::invalid(
            path,
            format!("supersample {} must be in [1, 4]", opts.supersample),
        ));
    }
    if !(opts.hull_every_s.is_finite() && opts.hull_every_s >= 0.0) {
        return Err(VizError::invalid(
            path,
            format!("hull_every_s {} must be ≥ 0", opts.hull_every_s),
        ));
    }
    let b = map.bounds();
    if !(b.min.is_finite() && b.max.is_finite() && b.width() > 0.0 && b.height() > 0.0) {
        return Err(VizError::invalid(
            path,
            format!("map `{}` has an empty or non-finite extent", map.name),
        ));
    }
    if let Some(v) = &opts.view
        && !(v.min.is_finite() && v.max.is_finite() && v.width() > 0.0 && v.height() > 0.0)
    {
        return Err(VizError::invalid(
            path,
            format!(
                "view [{}, {}] × [{}, {}] m is empty or not finite",
                v.min.x, v.max.x, v.min.y, v.max.y
            ),
        ));
    }
    if let Some(scene) = scene {
        if !(scene.goal_tolerance_m.is_finite() && scene.goal_tolerance_m >= 0.0) {
            return Err(VizError::invalid(
                path,
                format!(
                    "scene goal tolerance {} m must be ≥ 0",
                    scene.goal_tolerance_m
                ),
            ));
        }
        if scene.time_s.is_some_and(|t| !t.is_finite()) {
            return Err(VizError::invalid(path, "scene time is not finite"));
        }
        if let Some(problem) = scene.vessels.iter().find_map(VesselTrack::problem) {
            return Err(VizError::invalid(path, problem));
        }
    }
    Ok(())
}

/// Renders `map` (and `scene`) to an RGB buffer, as the PNG would look: `(width, height, rgb)`.
/// For animations, which encode the frames themselves.
pub fn render_rgb(
    map: &Map,
    scene: Option<&Scene>,
    opts: &RenderOptions,
) -> Result<(u32, u32, Vec<u8>), VizError> {
    let path = Path::new("<frame>");
    validate(map, scene, opts, path)?;
    let ss = opts.supersample.max(1);
    let pic = Picture::new(map, scene, opts, ss)?;
    let (w, h) = (pic.layout.width, pic.layout.height);
    if w as u64 * h as u64 > MAX_CANVAS_PX {
        return Err(too_large(path, w, h));
    }
    draw_rgb(&pic, ss, path)
}

/// The error for a canvas over [`MAX_CANVAS_PX`].
fn too_large(path: &Path, w: u32, h: u32) -> VizError {
    VizError::invalid(
        path,
        format!("the picture would be {w} × {h} px; use a smaller width"),
    )
}

/// Encodes an RGB buffer as a PNG file (through a temporary file and a rename), naming the file
/// in any error.
pub(crate) fn save_png(path: &Path, rgb: &[u8], w: u32, h: u32) -> Result<(), VizError> {
    let mut png = Vec::new();
    image::ImageEncoder::write_image(
        image::codecs::png::PngEncoder::new(&mut png),
        rgb,
        w,
        h,
        image::ExtendedColorType::Rgb8,
    )
    .map_err(|source| VizError::Encode {
        path: path.to_path_buf(),
        source,
    })?;
    gracht_world::files::write_atomic(path, &png).map_err(|e| VizError::writing(path, e))
}

/// Draws `pic` on a white RGB canvas and averages it down by `ss`: `(width, height, rgb)`.
fn draw_rgb(pic: &Picture<'_>, ss: u32, path: &Path) -> Result<(u32, u32, Vec<u8>), VizError> {
    let (w, h) = (pic.layout.width, pic.layout.height);
    let mut buf = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        pic.draw(&root).map_err(|e| VizError::draw(path, e))?;
        root.present().map_err(|e| VizError::draw(path, e))?;
    }
    Ok(downsample(&buf, w, h, ss))
}

fn write_png(pic: &Picture<'_>, ss: u32, path: &Path) -> Result<(), VizError> {
    let (w, h, rgb) = draw_rgb(pic, ss, path)?;
    save_png(path, &rgb, w, h)
}

fn write_svg(pic: &Picture<'_>, path: &Path) -> Result<(), VizError> {
    let (w, h) = (pic.layout.width, pic.layout.height);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        pic.draw(&root).map_err(|e| VizError::draw(path, e))?;
        root.present().map_err(|e| VizError::draw(path, e))?;
    }
    gracht_world::files::write_atomic(path, svg.as_bytes()).map_err(|e| VizError::writing(path, e))
}

/// Box-filters an RGB canvas down by `ss` in both directions.
fn downsample(buf: &[u8], w: u32, h: u32, ss: u32) -> (u32, u32, Vec<u8>) {
    if ss <= 1 {
        return (w, h, buf.to_vec());
    }
    let (ow, oh) = (w / ss, h / ss);
    let (ssu, wu) = (ss as usize, w as usize);
    let n = (ssu * ssu) as u32;
    let mut out = vec![0u8; ow as usize * oh as usize * 3];
    for oy in 0..oh as usize {
        for ox in 0..ow as usize {
            let mut acc = [0u32; 3];
            for dy in 0..ssu {
                let row = (oy * ssu + dy) * wu;
                for dx in 0..ssu {
                    let k = (row + ox * ssu + dx) * 3;
                    for c in 0..3 {
                        acc[c] += buf[k + c] as u32;
                    }
                }
            }
            let k = (oy * ow as usize + ox) * 3;
            for c in 0..3 {
                out[k + c] = ((acc[c] + n / 2) / n) as u8;
            }
        }
    }
    (ow, oh, out)
}

/// What drawing on a plotters backend returns.
type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// A number of metres or seconds without needless decimals.
fn fmt_m(v: f64) -> String {
    if (v - v.round()).abs() < 1e-9 {
        format!("{v:.0}")
    } else {
        format!("{v}")
    }
}
