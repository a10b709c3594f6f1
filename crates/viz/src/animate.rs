//! Animated GIF of a recorded run: every frame is the run's picture at that moment (hulls, trails,
//! local goals, planned trajectories when recorded, a clock in the caption, the legend).
//!
//! Frames are rendered with [`crate::render_rgb`] and mapped onto one fixed global palette (the
//! exact colours of the map and the vessels first, then a colour cube and greys for the
//! anti-aliased edges, with a cache), and each frame stores only the rectangle that changed since
//! the previous one, with unchanged pixels transparent — so a 60 s run stays a few MB.

use crate::error::VizError;
use crate::render::{RenderOptions, render_rgb};
use crate::replay::Replay;
use crate::style;
use gracht_world::Map;
use std::collections::HashMap;
use std::path::Path;

/// Animation settings.
#[derive(Clone, Debug, PartialEq)]
pub struct AnimateOptions {
    /// Frame width, px (default: 800).
    pub width_px: u32,
    /// Frames per second of simulated time; the recording's rate is 10 (default: 10).
    pub fps: f64,
    /// Playback speed: simulated seconds per second of animation (default: 1).
    pub speed: f64,
}

impl Default for AnimateOptions {
    fn default() -> Self {
        Self {
            width_px: 800,
            fps: 10.0,
            speed: 1.0,
        }
    }
}

/// What [`write_gif`] produced.
#[derive(Clone, Debug, PartialEq)]
pub struct AnimationReport {
    pub frames: usize,
    pub width: u32,
    pub height: u32,
    pub bytes: u64,
}

const TRANSPARENT: u8 = 255;

struct Palette {
    colours: Vec<[u8; 3]>,
    cache: HashMap<u32, u8>,
}

impl Palette {
    fn new() -> Self {
        let mut colours: Vec<[u8; 3]> = vec![
            style::LAND,
            style::WATER,
            style::INK,
            style::MUTED,
            [255, 255, 255],
        ];
        colours.extend(style::VESSEL_COLOURS);
        colours.extend(style::TRAFFIC_GREYS);
        for k in [
            gracht_world::map::PolygonKind::Pier,
            gracht_world::map::PolygonKind::Houseboat,
            gracht_world::map::PolygonKind::Quay,
            gracht_world::map::PolygonKind::Island,
        ] {
            colours.push(style::obstacle_colour(k));
        }
        let levels = [0u8, 51, 102, 153, 204, 255];
        for r in levels {
            for g in levels {
                for b in levels {
                    colours.push([r, g, b]);
                }
            }
        }
        let mut grey = 8u8;
        while colours.len() < TRANSPARENT as usize {
            colours.push([grey, grey, grey]);
            grey = grey.saturating_add(16);
        }
        Self {
            colours,
            cache: HashMap::new(),
        }
    }

    fn index(&mut self, c: [u8; 3]) -> u8 {
        let key = (c[0] as u32) << 16 | (c[1] as u32) << 8 | c[2] as u32;
        if let Some(i) = self.cache.get(&key) {
            return *i;
        }
        let mut best = (u32::MAX, 0u8);
        for (i, p) in self.colours.iter().enumerate() {
            let d: u32 = (0..3)
                .map(|k| (p[k] as i32 - c[k] as i32).pow(2) as u32)
                .sum();
            if d < best.0 {
                best = (d, i as u8);
            }
        }
        self.cache.insert(key, best.1);
        best.1
    }

    fn flat(&self) -> Vec<u8> {
        let mut v: Vec<u8> = self.colours.iter().flatten().copied().collect();
        v.resize(256 * 3, 0);
        v
    }
}

/// The most frames an animation may have (an hour at 10 fps): a bound on time and disk that a
/// slow `speed` or a hostile timestamp cannot exceed.
pub const MAX_FRAMES: usize = 36_000;

/// How every frame is drawn.
fn frame_options(opts: &AnimateOptions) -> RenderOptions {
    RenderOptions {
        width_px: opts.width_px,
        show_regions: false,
        hull_every_s: 0.0,
        supersample: 1,
        ..RenderOptions::default()
    }
}

/// Writes the animation of `replay` on `map` to `path` (a `.gif`).
pub fn write_gif(
    map: &Map,
    replay: &Replay,
    opts: &AnimateOptions,
    path: &Path,
) -> Result<AnimationReport, VizError> {
    if !(opts.fps > 0.0 && opts.fps <= 50.0 && opts.speed > 0.0 && opts.speed.is_finite()) {
        return Err(VizError::invalid(
            path,
            format!(
                "fps must be in (0, 50] and speed positive, got {} and {}",
                opts.fps, opts.speed
            ),
        ));
    }
    // Every input checked before the target is touched: the frame options and the scene too.
    crate::render::validate(
        map,
        Some(&replay.scene(Some(0.0))),
        &frame_options(opts),
        path,
    )?;
    let frames = replay.duration_s() / opts.speed * opts.fps;
    if !(frames.is_finite() && frames < MAX_FRAMES as f64) {
        return Err(VizError::invalid(
            path,
            format!(
                "{:.0} s of recording at speed {} and {} fps would be {frames:.0} frames (at most {MAX_FRAMES}); raise --speed or lower --fps",
                replay.duration_s(),
                opts.speed,
                opts.fps
            ),
        ));
    }
    let tmp = gracht_world::files::temporary_path(path);
    let written = encode_gif(map, replay, opts, path, &tmp).and_then(|report| {
        std::fs::rename(&tmp, path).map_err(|source| VizError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(report)
    });
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    let mut report = written?;
    report.bytes = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
    Ok(report)
}

/// Encodes the frames into `file` (the temporary file of `path`, which errors name).
fn encode_gif(
    map: &Map,
    replay: &Replay,
    opts: &AnimateOptions,
    path: &Path,
    file: &Path,
) -> Result<AnimationReport, VizError> {
    let render = frame_options(opts);
    let duration = replay.duration_s();
    let n = (duration / opts.speed * opts.fps).floor() as usize + 1;
    let delay_cs = (100.0 / opts.fps).round().max(2.0) as u16;
    let mut palette = Palette::new();
    let file = std::fs::File::create(file)
        .and_then(|f| gracht_world::files::injected_fault(path).map(|_| f))
        .map_err(|source| VizError::Io {
            path: path.to_path_buf(),
            source,
        })?;
    let enc_err = |e: gif::EncodingError| VizError::invalid(path, format!("cannot write GIF: {e}"));
    let mut encoder: Option<gif::Encoder<std::io::BufWriter<std::fs::File>>> = None;
    let mut file = Some(std::io::BufWriter::new(file));
    let mut prev: Vec<u8> = Vec::new();
    let (mut width, mut height) = (0u32, 0u32);
    for k in 0..n {
        let t = (k as f64 * opts.speed / opts.fps).min(duration);
        let scene = replay.scene(Some(t));
        let (w, h, rgb) = render_rgb(map, Some(&scene), &render)?;
        let idx: Vec<u8> = rgb
            .chunks_exact(3)
            .map(|p| palette.index([p[0], p[1], p[2]]))
            .collect();
        if encoder.is_none() {
            let (Ok(w16), Ok(h16)) = (u16::try_from(w), u16::try_from(h)) else {
                return Err(VizError::invalid(
                    path,
                    format!("frames of {w} × {h} px are too large for GIF"),
                ));
            };
            let Some(f) = file.take() else {
                return Err(VizError::invalid(path, "internal: encoder state"));
            };
            let mut e = gif::Encoder::new(f, w16, h16, &palette.flat()).map_err(enc_err)?;
            e.set_repeat(gif::Repeat::Infinite).map_err(enc_err)?;
            encoder = Some(e);
            (width, height) = (w, h);
        }
        let Some(e) = encoder.as_mut() else {
            return Err(VizError::invalid(path, "internal: encoder state"));
        };
        // The rectangle that changed since the previous frame (all of it for the first).
        let (x0, y0, x1, y1) = if prev.is_empty() {
            (0, 0, w - 1, h - 1)
        } else {
            let mut b = (u32::MAX, u32::MAX, 0u32, 0u32);
            for y in 0..h {
                let row = (y * w) as usize;
                for x in 0..w {
                    if idx[row + x as usize] != prev[row + x as usize] {
                        b = (b.0.min(x), b.1.min(y), b.2.max(x), b.3.max(y));
                    }
                }
            }
            if b.0 == u32::MAX { (0, 0, 0, 0) } else { b }
        };
        let (fw, fh) = (x1 - x0 + 1, y1 - y0 + 1);
        let mut buf = Vec::with_capacity((fw * fh) as usize);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let i = (y * w + x) as usize;
                buf.push(if !prev.is_empty() && idx[i] == prev[i] {
                    TRANSPARENT
                } else {
                    idx[i]
                });
            }
        }
        let frame = gif::Frame {
            left: x0 as u16,
            top: y0 as u16,
            width: fw as u16,
            height: fh as u16,
            delay: delay_cs,
            dispose: gif::DisposalMethod::Keep,
            transparent: Some(TRANSPARENT),
            buffer: std::borrow::Cow::Owned(buf),
            ..gif::Frame::default()
        };
        e.write_frame(&frame).map_err(enc_err)?;
        prev = idx;
    }
    if let Some(e) = encoder {
        use std::io::Write;
        let mut w = e.into_inner().map_err(enc_err)?;
        w.flush().map_err(|source| VizError::Io {
            path: path.to_path_buf(),
            source,
        })?;
    }
    Ok(AnimationReport {
        frames: n,
        width,
        height,
        bytes: 0,
    })
}
