//! Errors of the viz crate. Every variant that concerns an output names the file.

use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum VizError {
    /// The output's extension is not one we can write.
    #[error("{}: unsupported picture format {ext} (use a .png or .svg file name)", .path.display())]
    UnsupportedFormat { path: PathBuf, ext: String },
    /// A render option or a scene value that cannot be drawn (non-finite state, bad width, …).
    #[error("{}: {message}", .path.display())]
    InvalidInput { path: PathBuf, message: String },
    /// Plotters failed while drawing.
    #[error("{}: drawing failed: {message}", .path.display())]
    Draw { path: PathBuf, message: String },
    #[error("{}: cannot write the picture: {source}", .path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// An input file (a run's summary, log or plans) that cannot be read.
    #[error("{}: cannot read: {source}", .path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: cannot encode the PNG: {source}", .path.display())]
    Encode {
        path: PathBuf,
        #[source]
        source: image::ImageError,
    },
    /// The embedded font did not parse (a build problem, not a user one).
    #[error("the embedded font assets/fonts/DejaVuSans.ttf could not be loaded")]
    Font,
}

impl VizError {
    pub(crate) fn invalid(path: &Path, message: impl Into<String>) -> Self {
        VizError::InvalidInput {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }
    /// A world-crate error while reading the input `path`.
    pub(crate) fn reading(path: &Path, e: gracht_world::WorldError) -> Self {
        match e {
            gracht_world::WorldError::Io { path, source } => VizError::Read { path, source },
            // The origin already names the file (and the line).
            gracht_world::WorldError::Parse { origin, message } => VizError::InvalidInput {
                path: PathBuf::from(origin),
                message,
            },
            other => VizError::invalid(path, other.to_string()),
        }
    }
    /// A world-crate error while writing the output `path`.
    pub(crate) fn writing(path: &Path, e: gracht_world::WorldError) -> Self {
        match e {
            gracht_world::WorldError::Io { path, source } => VizError::Io { path, source },
            other => VizError::invalid(path, other.to_string()),
        }
    }
    pub(crate) fn draw(path: &Path, message: impl std::fmt::Display) -> Self {
        VizError::Draw {
            path: path.to_path_buf(),
            message: message.to_string(),
        }
    }
}
