//! `gracht animate` and `gracht view`: a recorded run (a `gracht run` folder) as a GIF or as a
//! self-contained HTML replay.

use anyhow::{Context, Result, bail};
use clap::Args;
use gracht_viz::{AnimateOptions, Replay, write_gif, write_replay_html};
use gracht_world::resolve_map_in;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Debug, Args)]
pub struct AnimateArgs {
    /// A folder written by `gracht run`.
    pub run_dir: PathBuf,
    /// The GIF to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Frame width, pixels.
    #[arg(long, default_value_t = 800)]
    pub width: u32,
    /// Frames per second (the recording has 10).
    #[arg(long, default_value_t = 10.0)]
    pub fps: f64,
    /// Simulated seconds per second of animation.
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// Write only the frame at this time of the run, s, as a PNG (--out F.png) instead of the GIF.
    #[arg(long)]
    pub at: Option<f64>,
}

#[derive(Debug, Args)]
pub struct ViewArgs {
    /// A folder written by `gracht run`.
    pub run_dir: PathBuf,
    /// The HTML file to write.
    #[arg(long)]
    pub out: PathBuf,
}

fn load(dir: &std::path::Path) -> Result<(gracht_world::Map, Replay)> {
    let replay = Replay::load(dir)?;
    let map = run_map(dir, &replay.map)?;
    Ok((map, replay))
}

/// The map `summary.json` names: a shipped map, or a map file — a relative path is relative to
/// the run folder and must stay inside it once links are resolved; any path must lead to a
/// regular `.toml` or map_server `.yaml` file. (A run folder is something users pass around: it
/// must not make `view` read whatever file a link points at.)
pub fn run_map(dir: &std::path::Path, source: &str) -> Result<gracht_world::Map> {
    let context = || format!("the map of {}", dir.display());
    if gracht_world::shipped::find_shipped(source).is_some() {
        return resolve_map_in(source, dir, None).with_context(context);
    }
    let given = std::path::Path::new(source);
    let full = if given.is_relative() {
        dir.join(given)
    } else {
        given.to_path_buf()
    };
    let summary = dir.join(gracht_world::run_folder::files::SUMMARY);
    let real = full.canonicalize().with_context(|| {
        format!(
            "{} names map {source}, which cannot be opened",
            summary.display()
        )
    })?;
    if given.is_relative() {
        let inside = dir
            .canonicalize()
            .with_context(|| format!("cannot resolve {}", dir.display()))?;
        if !real.starts_with(&inside) {
            bail!(
                "{} names map {source}, which leads out of the run folder (to {}); refusing to read it",
                summary.display(),
                real.display()
            );
        }
    }
    let map_file = real.is_file()
        && real
            .extension()
            .is_some_and(|e| e == "toml" || e == "yaml" || e == "yml");
    if !map_file {
        bail!(
            "{} names map {source}, which is not a map file (it leads to {}; a map is a regular .toml or map_server .yaml file)",
            summary.display(),
            real.display()
        );
    }
    gracht_world::Map::load(&real).with_context(context)
}

/// Refuses an output that is one of the run's own files (it would overwrite the recording).
fn refuse_input_as_output(run_dir: &std::path::Path, out: &std::path::Path) -> Result<()> {
    use gracht_world::run_folder::files;
    let canon = |p: &std::path::Path| std::fs::canonicalize(p).ok();
    if let Some(o) = canon(out) {
        for f in [
            files::SUMMARY,
            files::TRAJECTORY,
            files::PLANS,
            files::CONFIG,
        ] {
            if canon(&run_dir.join(f)).as_ref() == Some(&o) {
                anyhow::bail!(
                    "--out {} is the run's own {f}: writing there would destroy the recording; choose another file",
                    out.display()
                );
            }
        }
    }
    Ok(())
}

fn ensure_parent(p: &std::path::Path) -> Result<()> {
    if let Some(d) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(d).with_context(|| format!("cannot create {}", d.display()))?;
    }
    Ok(())
}

pub fn animate(a: AnimateArgs) -> Result<()> {
    refuse_input_as_output(&a.run_dir, &a.out)?;
    let (map, replay) = load(&a.run_dir)?;
    ensure_parent(&a.out)?;
    if let Some(at) = a.at {
        let end = replay.duration_s();
        if !(at.is_finite() && (0.0..=end).contains(&at)) {
            anyhow::bail!("--at {at}: the run lasts 0 to {end:.1} s");
        }
        let opts = gracht_viz::RenderOptions {
            width_px: a.width,
            ..gracht_viz::RenderOptions::default()
        };
        gracht_viz::render_map(&map, Some(&replay.scene(Some(at))), &opts, &a.out)?;
        crate::say!("{}: the frame at {at:.1} s", a.out.display())?;
        return Ok(());
    }
    let t = Instant::now();
    let r = write_gif(
        &map,
        &replay,
        &AnimateOptions {
            width_px: a.width,
            fps: a.fps,
            speed: a.speed,
        },
        &a.out,
    )?;
    crate::say!(
        "{}: {} frames of {} × {} px, {:.1} MB, in {:.1} s",
        a.out.display(),
        r.frames,
        r.width,
        r.height,
        r.bytes as f64 / 1e6,
        t.elapsed().as_secs_f64()
    )?;
    Ok(())
}

pub fn view(a: ViewArgs) -> Result<()> {
    refuse_input_as_output(&a.run_dir, &a.out)?;
    let (map, replay) = load(&a.run_dir)?;
    ensure_parent(&a.out)?;
    write_replay_html(&map, &replay, &a.out)?;
    crate::say!("{}", a.out.display())?;
    Ok(())
}
