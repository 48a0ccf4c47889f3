//! Errors: small `Copy` enums whose message names the setting to change.

use core::fmt;

/// What made a step unstable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Cause {
    /// A position, velocity or force became NaN or infinite.
    NonFinite,
    /// Two particles (or a particle and a wall) overlap by more than `max_overlap_ratio`
    /// of the smaller radius.
    Overlap,
    /// A particle moved more than half the neighbour skin in one step.
    TooFast,
    /// Two particle centres came closer than [`crate::COINCIDENT_FRACTION`] of their
    /// radius sum: the contact normal is undefined ([`crate::OverlapPolicy::Measure`]).
    Coincident,
    /// A particle crossed a plane wall so that its contact normal flipped: its centre more
    /// than one radius behind a full plane, or behind a segment it touched from the front
    /// at the step before ([`crate::OverlapPolicy::Measure`]); or, found at a list build,
    /// its centre left the domain behind a full plane (a floor on the domain's bottom).
    ThroughWall {
        /// Index of the wall in [`crate::Params::walls`].
        wall: u8,
    },
    /// A particle centre more than a radius inside a prism crossed its medial axis (the
    /// least-deep face, the one that pushes it out, changed), or left a thin prism through
    /// the far side ([`crate::OverlapPolicy::Measure`]).
    ThroughPrism {
        /// Index of the wall in [`crate::Params::walls`].
        wall: u8,
    },
}

/// Everything the kernel can refuse or stop on.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Error {
    /// `spawn` on a full particle pool.
    PoolFull {
        /// Capacity of the particle storage.
        capacity: usize,
    },
    /// The particle pool handed to `World::new` is larger than a world can number
    /// ([`crate::MAX_PARTICLES`]).
    PoolTooLarge {
        /// The pool's capacity, particles.
        capacity: usize,
        /// The most a world holds.
        limit: usize,
    },
    /// The storage slices handed to `World::new` have inconsistent lengths.
    StorageMismatch {
        /// Which slice is too short.
        what: &'static str,
        /// Its length.
        len: usize,
        /// The length required.
        required: usize,
    },
    /// A particle parameter is invalid (non-positive radius or mass, non-finite value).
    InvalidParticle {
        /// Index of the particle (spawn order).
        particle: usize,
        /// The offending field.
        field: &'static str,
    },
    /// A parameter of [`crate::Params`] is invalid.
    InvalidParameter {
        /// The offending field.
        field: &'static str,
    },
    /// Too many walls for the fixed wall table.
    TooManyWalls {
        /// The table's capacity.
        capacity: usize,
    },
    /// `dt` exceeds the safety bound derived from the critical time step.
    TimeStepTooLarge {
        /// The requested step, s.
        dt: f64,
        /// The largest accepted step (`dt_safety · dt_crit`), s.
        max_dt: f64,
        /// The critical step of the stiffest contact and lightest particle, s.
        dt_crit: f64,
    },
    /// The pair (contact) table cannot hold every pair within the cutoff.
    PairTableFull {
        /// Pairs that were needed.
        needed: usize,
        /// Capacity of the pair storage.
        capacity: usize,
    },
    /// The history table cannot hold every listed pair with a contact history or a bond
    /// state (checked before a list build changes anything).
    HistoryFull {
        /// Pairs with a history.
        needed: usize,
        /// Capacity of the history storage.
        capacity: usize,
    },
    /// The particle–wall contact table cannot hold every particle–wall pair in reach.
    WallTableFull {
        /// Entries that were needed.
        needed: usize,
        /// Capacity of the wall-contact storage.
        capacity: usize,
    },
    /// The neighbour grid needs more cells than its storage holds.
    GridFull {
        /// Cells needed.
        needed: usize,
        /// Capacity of the cell storage.
        capacity: usize,
    },
    /// A periodic axis is shorter than three neighbour cells (cutoff + skin).
    PeriodicTooShort {
        /// Axis (0 = x, 1 = y, 2 = z).
        axis: usize,
        /// Its length, m.
        length: f64,
        /// Smallest accepted length, m.
        min: f64,
    },
    /// A particle left the domain through a non-periodic side.
    LeftDomain {
        /// Step at which it was detected.
        step: u64,
        /// Stable id of the particle.
        particle: u32,
    },
    /// The state went unstable; the world holds the state at which this was detected.
    Unstable {
        /// Step at which it was detected.
        step: u64,
        /// Stable id of the (first) particle involved.
        particle: u32,
        /// What went wrong.
        cause: Cause,
    },
}

impl fmt::Display for Cause {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Cause::NonFinite => "a non-finite position, velocity or force",
            Cause::Overlap => "an overlap beyond max_overlap_ratio of the smaller radius",
            Cause::TooFast => "a displacement beyond half the neighbour skin in one step",
            Cause::Coincident => {
                "two particle centres within 1 % of their radius sum (the contact normal is undefined)"
            }
            Cause::ThroughWall { .. } => {
                "a particle crossed a wall (its contact normal flipped, or its centre left the domain behind it)"
            }
            Cause::ThroughPrism { .. } => {
                "a particle more than a radius inside a prism crossed its medial axis (the face pushing it out changed)"
            }
        })
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::PoolFull { capacity } => {
                write!(f, "particle pool full ({capacity} particles): raise the pool capacity")
            }
            Error::PoolTooLarge { capacity, limit } => write!(
                f,
                "particle pool of {capacity} particles is over the limit of {limit}"
            ),
            Error::StorageMismatch { what, len, required } => write!(
                f,
                "storage slice `{what}` has length {len}, needs {required}"
            ),
            Error::InvalidParticle { particle, field } => {
                write!(f, "particle id {particle}: invalid `{field}` (must be finite and positive)")
            }
            Error::InvalidParameter { field } => write!(f, "invalid parameter `{field}`"),
            Error::TooManyWalls { capacity } => {
                write!(f, "too many walls: the wall table holds {capacity}")
            }
            Error::TimeStepTooLarge { dt, max_dt, dt_crit } => write!(
                f,
                "dt = {dt:.4e} s exceeds the stability bound {max_dt:.4e} s \
                 (dt_safety x critical step {dt_crit:.4e} s): lower `dt`"
            ),
            Error::PairTableFull { needed, capacity } => write!(
                f,
                "contact table full: {needed} pairs in reach, capacity {capacity}: raise the pair capacity"
            ),
            Error::HistoryFull { needed, capacity } => write!(
                f,
                "history table full: {needed} pairs with a contact history or bond, capacity \
                 {capacity}: raise the history capacity"
            ),
            Error::WallTableFull { needed, capacity } => write!(
                f,
                "wall-contact table full: {needed} particle-wall pairs in reach, capacity {capacity}"
            ),
            Error::GridFull { needed, capacity } => write!(
                f,
                "neighbour grid needs {needed} cells, capacity {capacity}: raise the cell capacity"
            ),
            Error::PeriodicTooShort { axis, length, min } => write!(
                f,
                "periodic axis {} is {length} m long, shorter than three neighbour cells ({min} m)",
                ["x", "y", "z"][axis]
            ),
            Error::LeftDomain { step, particle } => write!(
                f,
                "step {step}: particle id {particle} left the domain through a non-periodic side: \
                 add a wall or enlarge the domain"
            ),
            Error::Unstable { step, particle, cause } => write!(
                f,
                "unstable at step {step}, particle id {particle}: {cause}: lower `dt`, stiffen the contact or slow the flow"
            ),
        }
    }
}

impl core::error::Error for Error {}
