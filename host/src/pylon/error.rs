//! What stops a pylon scene's flow before or during its run: each one line naming the
//! scene and the key to change; `main` prints it after `sionne: ` and exits with code 1.

use super::geometry::WallsError;
use super::limits::EmptyWindow;
use crate::build::BuildError;
use std::fmt;

/// A failure of a pylon scene's flow, one line when displayed.
#[derive(Debug, Clone, PartialEq)]
pub enum FlowError {
    /// The scene cannot be converted for the kernel.
    Build(BuildError),
    /// The pylon's walls cannot be built.
    Walls(WallsError),
    /// The pylon's walls pass the kernel's wall table.
    TooManyWalls {
        /// The scene (file path or `preset:NAME`).
        origin: String,
    },
    /// The settling's floor does not fit the wall table.
    WallTable,
    /// No particles to take the critical step of.
    NoParticles,
    /// The kernel refused a step's storage, a particle or a cell (its message).
    Kernel(sionne_kernel::Error),
    /// The kernel refused the contact-force profile.
    ForceProfile(sionne_kernel::Error),
    /// Walls mode: the upstream wall would come too near the pylon within the run.
    WallTravel {
        /// The scene.
        origin: String,
        /// The run's length, s.
        duration: f64,
        /// How far the upstream wall travels, m.
        travel: f64,
        /// Its fastest speed (the surface's), m/s.
        speed: f64,
        /// `[flow] wall_clearance`, m.
        clearance: f64,
        /// `[pylon] x`, m.
        pylon_x: f64,
    },
    /// The measurement window holds no sample.
    Window {
        /// The scene.
        origin: String,
        /// What to change.
        why: EmptyWindow,
    },
}

impl fmt::Display for FlowError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FlowError::Build(e) => e.fmt(f),
            FlowError::Walls(e) => e.fmt(f),
            FlowError::TooManyWalls { origin } => write!(f, "{origin}: too many walls"),
            FlowError::WallTable => f.write_str("wall table"),
            FlowError::NoParticles => f.write_str("no particles"),
            FlowError::Kernel(e) => e.fmt(f),
            FlowError::ForceProfile(e) => write!(f, "contact-force profile: {e}"),
            FlowError::WallTravel {
                origin,
                duration,
                travel,
                speed,
                clearance,
                pylon_x,
            } => write!(
                f,
                "{origin}: walls mode: in {duration:.3} s the upstream wall travels {travel:.2} m \
                 at {speed} m/s and would come within {clearance} m ([flow] wall_clearance) of \
                 the pylon at x = {pylon_x} m: run at most {:.3} s, lengthen the flow ([flow] \
                 length, [pylon] x) or use mode = \"recirculating\"",
                (pylon_x - clearance) / speed
            ),
            FlowError::Window { origin, why } => write!(f, "{origin}: {why}"),
        }
    }
}

impl std::error::Error for FlowError {}

impl From<FlowError> for crate::error::Error {
    fn from(e: FlowError) -> Self {
        crate::error::Error::Layer(Box::new(e))
    }
}

impl From<BuildError> for FlowError {
    fn from(e: BuildError) -> Self {
        FlowError::Build(e)
    }
}

impl From<WallsError> for FlowError {
    fn from(e: WallsError) -> Self {
        FlowError::Walls(e)
    }
}

impl From<sionne_kernel::Error> for FlowError {
    fn from(e: sionne_kernel::Error) -> Self {
        FlowError::Kernel(e)
    }
}

#[cfg(test)]
mod tests {
    use super::FlowError;

    #[test]
    fn the_wall_travel_line_names_the_keys_and_the_longest_run() {
        let e = FlowError::WallTravel {
            origin: "s.toml".into(),
            duration: 2.0,
            travel: 12.0,
            speed: 6.0,
            clearance: 1.0,
            pylon_x: 10.0,
        };
        assert_eq!(
            e.to_string(),
            "s.toml: walls mode: in 2.000 s the upstream wall travels 12.00 m at 6 m/s and \
             would come within 1 m ([flow] wall_clearance) of the pylon at x = 10 m: run at \
             most 1.500 s, lengthen the flow ([flow] length, [pylon] x) or use mode = \
             \"recirculating\""
        );
    }

    #[test]
    fn a_flow_error_stays_small() {
        // The host's `Error` carries it boxed; clippy's large-error bound is 128 bytes.
        assert!(std::mem::size_of::<FlowError>() <= 96);
    }
}
