//! `gracht maps …`: list the shipped maps and draw any map.

use anyhow::Context;
use clap::{Args, Subcommand};
use gracht_viz::{RenderOptions, render_map};
use gracht_world::{RegionTag, load_shipped, resolve_map, shipped_names};
use std::path::PathBuf;

/// Cell size for `maps list`: coarse, since only extents and shares are shown.
const LIST_RESOLUTION_M: f64 = 0.5;

#[derive(Debug, Subcommand)]
pub enum MapsCommand {
    /// Table of the shipped maps: code, name, extent, free water and regions per tag.
    List,
    /// Draw a map with its regions to a PNG or SVG file.
    Show(ShowArgs),
}

#[derive(Debug, Args)]
pub struct ShowArgs {
    /// A shipped map's name or code (e.g. prinsengracht, PG), or a path to a .toml map or a ROS
    /// map_server .yaml.
    pub map: String,
    /// Output picture; the format follows the extension (.png or .svg). Missing folders are
    /// created.
    #[arg(long, short)]
    pub out: PathBuf,
    /// Leave out the start/goal regions.
    #[arg(long)]
    pub no_regions: bool,
    /// Picture width in pixels (200–12000).
    #[arg(
        long,
        default_value_t = RenderOptions::default().width_px,
        value_parser = clap::value_parser!(u32).range(200..=12_000)
    )]
    pub width: u32,
    /// Rasterisation cell size in metres for a .toml map (default: the map's own, 0.1 m unless it
    /// says otherwise). Only affects the occupancy grid, not the drawn polygons.
    #[arg(long, allow_negative_numbers = true)]
    pub resolution: Option<f64>,
}

pub fn run(cmd: MapsCommand) -> anyhow::Result<()> {
    match cmd {
        MapsCommand::List => list(),
        MapsCommand::Show(args) => show(&args),
    }
}

fn list() -> anyhow::Result<()> {
    let mut rows = Vec::new();
    for name in shipped_names() {
        let m = load_shipped(name, Some(LIST_RESOLUTION_M))
            .with_context(|| format!("loading shipped map `{name}`"))?;
        rows.push([
            m.code.clone(),
            m.name.clone(),
            format!("{:.0} × {:.0}", m.width_m, m.height_m),
            format!("{:.0} %", 100.0 * m.grid.free_fraction()),
            m.region_count(RegionTag::High).to_string(),
            m.region_count(RegionTag::Low).to_string(),
            m.region_count(RegionTag::Dataset).to_string(),
        ]);
    }
    let header = [
        "code",
        "name",
        "extent (m)",
        "free water",
        "high",
        "low",
        "dataset",
    ];
    let mut widths = header.map(|h| h.chars().count());
    for r in &rows {
        for (w, c) in widths.iter_mut().zip(r) {
            *w = (*w).max(c.chars().count());
        }
    }
    // Text columns left-aligned, numbers right-aligned.
    let right = [false, false, true, true, true, true, true];
    let line = |cells: &[String]| {
        let mut s = String::new();
        for (i, c) in cells.iter().enumerate() {
            let pad = widths[i] - c.chars().count();
            if i > 0 {
                s.push_str("  ");
            }
            if right[i] {
                s.push_str(&" ".repeat(pad));
                s.push_str(c);
            } else {
                s.push_str(c);
                if i + 1 < cells.len() {
                    s.push_str(&" ".repeat(pad));
                }
            }
        }
        s
    };
    crate::say!("{}", line(&header.map(String::from)))?;
    for r in &rows {
        crate::say!("{}", line(r))?;
    }
    Ok(())
}

fn show(args: &ShowArgs) -> anyhow::Result<()> {
    let map = resolve_map(&args.map, args.resolution)?;
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create the folder {}", dir.display()))?;
    }
    let opts = RenderOptions {
        width_px: args.width,
        show_regions: !args.no_regions,
        ..RenderOptions::default()
    };
    render_map(&map, None, &opts, &args.out)?;
    crate::say!("{}", args.out.display())?;
    Ok(())
}
