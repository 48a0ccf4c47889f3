//! Why a chart cannot be drawn or written: one line naming the file (or the font) and
//! what to do.

use std::fmt;
use std::path::PathBuf;
use std::sync::Arc;

/// A failure of the charts, one line when displayed.
#[derive(Debug, Clone)]
pub enum ChartError {
    /// The font file cannot be read.
    FontMissing {
        /// The font file.
        path: &'static str,
        /// The system's error (shared: the font is loaded once per process).
        source: Arc<std::io::Error>,
    },
    /// The font file is not a TrueType font.
    NotTrueType {
        /// The font file.
        path: &'static str,
    },
    /// The charts folder cannot be made.
    CreateDir {
        /// The folder.
        dir: PathBuf,
        /// The system's error.
        source: Arc<std::io::Error>,
    },
    /// plotters refused to draw (its message: its error's type depends on the backend).
    Draw(String),
    /// Drawing or writing a chart's file failed.
    File {
        /// The SVG or PNG file.
        path: PathBuf,
        /// What failed.
        why: Box<ChartError>,
    },
}

impl fmt::Display for ChartError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ChartError::FontMissing { path, source } => write!(
                f,
                "charts need the font {path} ({source}): install the Debian package \
                 fonts-dejavu-core"
            ),
            ChartError::NotTrueType { path } => {
                write!(
                    f,
                    "{path}: not a TrueType font (reinstall fonts-dejavu-core)"
                )
            }
            ChartError::CreateDir { dir, source } => {
                write!(f, "{}: cannot create: {source}", dir.display())
            }
            ChartError::Draw(m) => f.write_str(m),
            ChartError::File { path, why } => write!(f, "{}: {why}", path.display()),
        }
    }
}

impl std::error::Error for ChartError {}
