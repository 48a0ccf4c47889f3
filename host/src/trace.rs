//! The `--trace` CSV: one row per traced step, flushed as it goes so an interrupted or
//! failed run keeps every row it wrote.

use sionne_kernel::{StepStats, World};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

/// Column names, in order.
pub const COLUMNS: &str = "step,time_s,ke_translational_j,ke_rotational_j,contacts,wall_contacts,max_overlap_ratio,bonds,bonds_broken,bonds_formed";

/// A CSV trace writer.
pub struct Trace {
    out: BufWriter<File>,
    path: String,
}

impl Trace {
    /// Create the file and write the header.
    pub fn create(path: &Path) -> Result<Trace, String> {
        let file = File::create(path).map_err(|e| format!("--trace {}: {e}", path.display()))?;
        let mut t = Trace {
            out: BufWriter::new(file),
            path: path.display().to_string(),
        };
        writeln!(t.out, "{COLUMNS}").map_err(|e| t.io(&e))?;
        Ok(t)
    }

    /// Append the row of the world's current state; `dt` is the scene's time step (s), so
    /// that the time column is `step · dt` in double precision whatever the kernel's.
    pub fn row(&mut self, world: &World<'_>, stats: &StepStats, dt: f64) -> Result<(), String> {
        let (kt, kr) = world.kinetic_energy();
        writeln!(
            self.out,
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
        )
        .map_err(|e| self.io(&e))
    }

    /// Flush what was written.
    pub fn flush(&mut self) -> Result<(), String> {
        self.out.flush().map_err(|e| self.io(&e))
    }

    fn io(&self, e: &std::io::Error) -> String {
        format!("--trace {}: {e}", self.path)
    }
}
