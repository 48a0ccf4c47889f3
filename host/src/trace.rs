//! The `--trace` CSV: one row per traced step. Each row is formatted whole and written to
//! the file with one write, unbuffered, as the run goes: a run that is killed (even by
//! SIGKILL) or fails leaves every row it wrote, and never half a row.

use crate::driver::{Frame, Output};
use crate::error::Error;
use crate::output::OutputPath;
use sionne_kernel::{StepStats, World};
use std::fmt::Write as _;
use std::fs::File;
use std::io::Write as _;

/// Column names, in order.
pub const COLUMNS: &str = "step,time_s,ke_translational_j,ke_rotational_j,contacts,wall_contacts,max_overlap_ratio,bonds,bonds_broken,bonds_formed";

/// A CSV trace writer, an output of the run loop: a row at step 0 and every `every` steps.
pub struct Trace {
    out: File,
    path: OutputPath,
    every: u64,
    row: String,
}

impl Trace {
    /// Create (truncate) the file and write the header; a row every `every` steps.
    ///
    /// # Errors
    ///
    /// [`Error::Write`] naming `--trace`.
    pub fn create(path: &OutputPath, every: u64) -> Result<Trace, Error> {
        let mut t = Trace {
            out: path.stream()?,
            path: path.clone(),
            every: every.max(1),
            row: String::with_capacity(256),
        };
        t.row.push_str(COLUMNS);
        t.row.push('\n');
        t.put()?;
        Ok(t)
    }

    /// Append the row of the world's current state; `dt` is the scene's time step (s), so
    /// that the time column is `step · dt` in double precision whatever the kernel's.
    ///
    /// # Errors
    ///
    /// [`Error::Write`] naming `--trace`.
    pub fn row(&mut self, world: &World<'_>, stats: &StepStats, dt: f64) -> Result<(), Error> {
        let (kt, kr) = world.kinetic_energy();
        self.row.clear();
        let _ = writeln!(
            self.row,
            "{},{},{},{},{},{},{},{},{},{}",
            world.step_count(),
            world.step_count() as f64 * dt,
            kt,
            kr,
            stats.contacts + stats.wall_contacts,
            stats.wall_contacts,
            stats.max_overlap_ratio,
            stats.bonds,
            world.bond_totals().0,
            world.bond_totals().1
        );
        self.put()
    }

    fn put(&mut self) -> Result<(), Error> {
        self.out
            .write_all(self.row.as_bytes())
            .map_err(|e| Error::write(self.path.option, &self.path.path, e))
    }
}

impl Output for Trace {
    fn write(&mut self, f: &Frame<'_, '_>) -> Result<(), Error> {
        if f.world.step_count() % self.every == 0 {
            self.row(f.world, f.stats, f.dt)?;
        }
        Ok(())
    }

    fn start(&mut self, f: &Frame<'_, '_>) -> Result<(), Error> {
        self.row(f.world, f.stats, f.dt)
    }
}
