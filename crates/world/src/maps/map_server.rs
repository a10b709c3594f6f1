//! ROS `map_server` maps: a YAML file naming an image (PGM or PNG) with `resolution`, `origin`,
//! `negate`, `occupied_thresh` and `free_thresh`, as documented for ROS `map_server`.
//!
//! A pixel's occupancy probability is `(255 − v)/255` (`v/255` with `negate: 1`); above
//! `occupied_thresh` it is an obstacle, below `free_thresh` free water, and in between unknown,
//! which we treat as an obstacle. Image row 0 is the northern edge; `origin` is the world position
//! of the south-west corner of the bottom-left pixel. Maps loaded this way have no regions.

use crate::error::WorldError;
use crate::geometry::Vec2;
use crate::grid::OccupancyGrid;
use crate::map::Map;
use serde::Deserialize;
use std::path::Path;

#[derive(Deserialize)]
struct MapServerYaml {
    image: String,
    resolution: f64,
    origin: Vec<f64>,
    #[serde(default)]
    negate: i64,
    occupied_thresh: f64,
    free_thresh: f64,
    #[serde(default)]
    mode: Option<String>,
}

/// Loads a map_server YAML and the image it names (relative to the YAML's folder).
pub fn load(path: &Path) -> Result<Map, WorldError> {
    let origin_s = path.display().to_string();
    let text = crate::files::read_text(path)?;
    let y: MapServerYaml = serde_yaml_ng::from_str(&text).map_err(|e| WorldError::Parse {
        origin: origin_s.clone(),
        message: e.to_string(),
    })?;
    let bad = |key: &str, msg: String| WorldError::config(origin_s.clone(), key, msg);
    if !(0.01..=5.0).contains(&y.resolution) {
        return Err(bad(
            "resolution",
            format!(
                "must be in [0.01, 5] metres per pixel, got {}",
                y.resolution
            ),
        ));
    }
    if y.origin.len() != 3 || y.origin.iter().any(|v| !v.is_finite()) {
        return Err(bad(
            "origin",
            "must be [x, y, yaw] with finite numbers".into(),
        ));
    }
    if y.origin[2].abs() > 1e-9 {
        return Err(bad(
            "origin",
            format!(
                "yaw {} is not supported: rotate the image so that yaw is 0",
                y.origin[2]
            ),
        ));
    }
    for (key, v) in [
        ("occupied_thresh", y.occupied_thresh),
        ("free_thresh", y.free_thresh),
    ] {
        if !(0.0..=1.0).contains(&v) {
            return Err(bad(key, format!("must be in [0, 1], got {v}")));
        }
    }
    if y.free_thresh > y.occupied_thresh {
        return Err(bad("free_thresh", "must not exceed occupied_thresh".into()));
    }
    if !(y.negate == 0 || y.negate == 1) {
        return Err(bad("negate", format!("must be 0 or 1, got {}", y.negate)));
    }
    if let Some(mode) = &y.mode
        && mode != "trinary"
    {
        return Err(bad(
            "mode",
            format!("`{mode}` is not supported (only trinary)"),
        ));
    }
    let image_path = path.parent().unwrap_or(Path::new(".")).join(&y.image);
    if !image_path.exists() {
        return Err(bad(
            "image",
            format!("names {}, which does not exist", image_path.display()),
        ));
    }
    // A regular file (not a FIFO that would block), then the size from the header, before the
    // pixels are decoded and the grid allocated.
    crate::files::open_regular(&image_path, crate::files::MAX_TEXT_FILE_BYTES)?;
    let (w, h) = image::ImageReader::open(&image_path)
        .and_then(|r| r.with_guessed_format())
        .map_err(|e| WorldError::io(&image_path, e))?
        .into_dimensions()
        .map_err(|e| WorldError::Parse {
            origin: image_path.display().to_string(),
            message: format!("cannot read image: {e}"),
        })?;
    if w as f64 * h as f64 > crate::map::MAX_MAP_CELLS {
        return Err(bad(
            "image",
            format!(
                "{w} × {h} pixels is more than {:.0} million cells",
                crate::map::MAX_MAP_CELLS / 1e6
            ),
        ));
    }
    let img = image::open(&image_path)
        .map_err(|e| WorldError::Parse {
            origin: image_path.display().to_string(),
            message: format!("cannot read image: {e}"),
        })?
        .to_luma8();
    let (w, h) = (img.width() as usize, img.height() as usize);
    if w == 0 || h == 0 {
        return Err(bad("image", "is empty".into()));
    }
    let mut grid = OccupancyGrid::new(Vec2::new(y.origin[0], y.origin[1]), y.resolution, w, h);
    for (r, row) in img.rows().enumerate() {
        let j = h - 1 - r;
        for (i, px) in row.enumerate() {
            let v = px.0[0] as f64 / 255.0;
            let p_occ = if y.negate == 1 { v } else { 1.0 - v };
            let free = p_occ < y.free_thresh;
            grid.occupied[j * w + i] = !free;
        }
    }
    let name = path.file_stem().and_then(|s| s.to_str()).unwrap_or("map");
    Ok(Map::from_grid(name, grid, &origin_s))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loads_pgm_with_resolution_origin_and_negate() {
        let dir = tempfile::tempdir().unwrap();
        // 40 × 20 pixels: white (free) except a black obstacle column at pixels 10..12 and a grey
        // (unknown) top row.
        let (w, h) = (40u32, 20u32);
        let img = image::GrayImage::from_fn(w, h, |x, y| {
            if y == 0 {
                image::Luma([180])
            } else if (10..12).contains(&x) {
                image::Luma([0])
            } else {
                image::Luma([254])
            }
        });
        img.save(dir.path().join("canal.pgm")).unwrap();
        let yaml = "image: canal.pgm\nresolution: 0.5\norigin: [-5.0, 3.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
        std::fs::write(dir.path().join("canal.yaml"), yaml).unwrap();
        let m = Map::load(&dir.path().join("canal.yaml")).unwrap();
        assert_eq!((m.grid.width, m.grid.height), (40, 20));
        assert_eq!(m.grid.resolution_m, 0.5);
        assert_eq!(m.bounds().min, Vec2::new(-5.0, 3.0));
        assert_eq!(m.bounds().max, Vec2::new(15.0, 13.0));
        // Pixel column 10 spans x ∈ [0, 0.5]; bottom rows are free water.
        assert!(!m.is_free(Vec2::new(0.25, 5.0)));
        assert!(m.is_free(Vec2::new(-3.0, 5.0)));
        // The top image row (north edge, unknown) is an obstacle.
        assert!(!m.is_free(Vec2::new(-3.0, 12.8)));
        assert!(m.is_free(Vec2::new(-3.0, 12.2)));

        // Negated, the same image is mostly obstacle.
        std::fs::write(
            dir.path().join("neg.yaml"),
            yaml.replace("negate: 0", "negate: 1"),
        )
        .unwrap();
        let n = Map::load(&dir.path().join("neg.yaml")).unwrap();
        assert!(!n.is_free(Vec2::new(-3.0, 5.0)));
        assert!(n.is_free(Vec2::new(0.25, 5.0)));
    }

    #[test]
    fn missing_image_and_bad_keys_are_clear_errors() {
        let dir = tempfile::tempdir().unwrap();
        let yaml = "image: nowhere.png\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
        let p = dir.path().join("m.yaml");
        std::fs::write(&p, yaml).unwrap();
        let e = Map::load(&p).unwrap_err().to_string();
        assert!(
            e.contains("m.yaml") && e.contains("image") && e.contains("nowhere.png"),
            "{e}"
        );
        std::fs::write(&p, yaml.replace("resolution: 0.1", "resolution: -1")).unwrap();
        let e = Map::load(&p).unwrap_err().to_string();
        assert!(e.contains("resolution"), "{e}");
        std::fs::write(&p, yaml.replace("resolution: 0.1", "resolution: 5e-324")).unwrap();
        let e = Map::load(&p).unwrap_err().to_string();
        assert!(e.contains("resolution") && e.contains("[0.01, 5]"), "{e}");
        // A 20000 × 20000 image is refused from its header, before anything is allocated (the
        // file holds only the header).
        std::fs::write(dir.path().join("huge.pgm"), b"P5\n20000 20000\n255\n\0\0\0").unwrap();
        std::fs::write(&p, yaml.replace("nowhere.png", "huge.pgm")).unwrap();
        let e = Map::load(&p).unwrap_err().to_string();
        assert!(e.contains("image") && e.contains("20000 × 20000"), "{e}");
        std::fs::write(&p, "image: [oops\n").unwrap();
        let e = Map::load(&p).unwrap_err().to_string();
        assert!(e.contains("m.yaml"), "{e}");
    }
}
