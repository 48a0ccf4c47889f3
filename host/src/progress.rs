//! A progress bar with ETA on a terminal; nothing otherwise.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;

/// Progress over a known number of steps.
pub struct Progress(Option<ProgressBar>);

impl Progress {
    /// A bar over `total` steps if `enabled` and stderr is a terminal.
    pub fn new(total: u64, enabled: bool) -> Progress {
        if !(enabled && std::io::stderr().is_terminal()) {
            return Progress(None);
        }
        let bar = ProgressBar::new(total);
        if let Ok(style) =
            ProgressStyle::with_template("{bar:40} {pos}/{len} steps  {per_sec}  ETA {eta}")
        {
            bar.set_style(style);
        }
        Progress(Some(bar))
    }

    /// Set the position (cheap: redrawn at most a few times a second).
    pub fn set(&mut self, pos: u64) {
        if let Some(b) = &self.0 {
            if pos % 64 == 0 {
                b.set_position(pos);
            }
        }
    }

    /// Remove the bar.
    pub fn finish(&mut self) {
        if let Some(b) = self.0.take() {
            b.finish_and_clear();
        }
    }
}

impl crate::driver::Output for Progress {
    fn start(&mut self, _: &crate::driver::Frame<'_, '_>) -> Result<(), crate::error::Error> {
        Ok(())
    }

    fn write(&mut self, f: &crate::driver::Frame<'_, '_>) -> Result<(), crate::error::Error> {
        self.set(f.world.step_count());
        Ok(())
    }

    fn finish(&mut self, _: &crate::driver::Frame<'_, '_>) -> Result<(), crate::error::Error> {
        Progress::finish(self);
        Ok(())
    }
}
