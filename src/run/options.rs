//! How to run a scene (not part of the physics).

use std::path::PathBuf;

/// How to run (not part of the physics).
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Output directory.
    pub out_dir: PathBuf,
    /// Show a progress bar (only honoured on a terminal).
    pub progress: bool,
    /// Wall-clock time between checkpoints (`<out_dir>/checkpoint.json`, written atomically;
    /// [`crate::run::resume`] continues from it); `None`: no checkpoints. The file is removed when the run
    /// ends normally and kept when it stops unstable or is killed.
    pub checkpoint_every: Option<std::time::Duration>,
    /// A name printed before each progress line (a study member's, `<study>/<member>`); with a
    /// label, progress is shown as lines even on a terminal, since several labelled runs may
    /// share one. `None` (the default): no name.
    pub label: Option<String>,
}

impl RunOptions {
    /// Outputs into `out_dir`, no progress bar, no checkpoints.
    pub fn quiet(out_dir: impl Into<PathBuf>) -> Self {
        RunOptions {
            out_dir: out_dir.into(),
            progress: false,
            checkpoint_every: None,
            label: None,
        }
    }
}
