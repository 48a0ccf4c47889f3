//! Telemetry sample types: what the pylon's instruments and the run report, defined once
//! for every transport (iceoryx2 shared memory, MCAP recordings, a defmt link).
//!
//! Each type is `#[repr(C)]` of plain fixed arrays and `f64`/`u64`/`u32`/`f32` fields,
//! whatever the kernel's [`Real`](crate::Real) precision, with explicit padding fields so
//! that there is no implicit padding (every byte is defined, the layout is the same for a
//! subscriber in another language) and a size assertion beside each. Offsets are listed in
//! the README ("Telemetry payloads"). The host marks mirrors of these types zero-copy for
//! iceoryx2; the kernel itself knows no transport.

/// Pressure cells or velocity sensors a sample can carry.
pub const MAX_CELLS: usize = 16;

/// One reading of the pressure cells (each cell's mean normal pressure over its face).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct PressureSample {
    /// Simulated time, s.
    pub time_s: f64,
    /// Step number (0 = the initial state).
    pub step: u64,
    /// Cells in use: entries `0..count` of the arrays are meaningful, the rest are zero.
    pub count: u32,
    /// Padding, always 0.
    pub pad: u32,
    /// Pressure on each cell, Pa.
    pub pressure_pa: [f64; MAX_CELLS],
    /// Height of each cell's centre above the ground, m.
    pub height_m: [f64; MAX_CELLS],
}

const _: () = assert!(core::mem::size_of::<PressureSample>() == 280);

/// One reading of the velocity sensors (the mean flow velocity seen by each sensor).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct VelocitySample {
    /// Simulated time, s.
    pub time_s: f64,
    /// Step number (0 = the initial state).
    pub step: u64,
    /// Sensors in use: entries `0..count` of the arrays are meaningful, the rest are zero.
    pub count: u32,
    /// Padding, always 0.
    pub pad: u32,
    /// Flow speed at each sensor, m/s.
    pub velocity_mps: [f64; MAX_CELLS],
    /// Height of each sensor above the ground, m.
    pub height_m: [f64; MAX_CELLS],
}

const _: () = assert!(core::mem::size_of::<VelocitySample>() == 280);

/// The state of the run, for dashboards.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct RunStatus {
    /// Step number.
    pub step: u64,
    /// Simulated time, s.
    pub time_s: f64,
    /// Wall-clock stepping rate since the previous status, steps/s (0 when unknown; the
    /// only field that is not reproducible between runs).
    pub steps_per_s: f64,
    /// Kinetic energy (translational plus rotational), J.
    pub kinetic_energy_j: f64,
    /// Touching pairs (particle–particle plus particle–wall), count.
    pub contacts: u32,
    /// Live parallel bonds, count.
    pub bonds: u32,
    /// Bonds broken since the start, count.
    pub bonds_broken: u64,
    /// Particles in the world, count.
    pub particles: u32,
    /// Padding, always 0.
    pub pad: u32,
}

const _: () = assert!(core::mem::size_of::<RunStatus>() == 56);

/// One particle of a particle frame (frames are sent as slices of these).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ParticleRecord {
    /// Centre, m.
    pub position_m: [f32; 3],
    /// Radius, m.
    pub radius_m: f32,
    /// Translational velocity, m/s.
    pub velocity_mps: [f32; 3],
    /// Particle id (its spawn order), dimensionless.
    pub id: u32,
}

const _: () = assert!(core::mem::size_of::<ParticleRecord>() == 32);

impl PressureSample {
    /// All zero (no cells).
    pub const ZERO: PressureSample = PressureSample {
        time_s: 0.0,
        step: 0,
        count: 0,
        pad: 0,
        pressure_pa: [0.0; MAX_CELLS],
        height_m: [0.0; MAX_CELLS],
    };
}

impl VelocitySample {
    /// All zero (no sensors).
    pub const ZERO: VelocitySample = VelocitySample {
        time_s: 0.0,
        step: 0,
        count: 0,
        pad: 0,
        velocity_mps: [0.0; MAX_CELLS],
        height_m: [0.0; MAX_CELLS],
    };
}

impl RunStatus {
    /// All zero.
    pub const ZERO: RunStatus = RunStatus {
        step: 0,
        time_s: 0.0,
        steps_per_s: 0.0,
        kinetic_energy_j: 0.0,
        contacts: 0,
        bonds: 0,
        bonds_broken: 0,
        particles: 0,
        pad: 0,
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::mem::{align_of, offset_of};

    #[test]
    fn layouts_are_the_documented_ones() {
        assert_eq!(offset_of!(PressureSample, count), 16);
        assert_eq!(offset_of!(PressureSample, pressure_pa), 24);
        assert_eq!(offset_of!(PressureSample, height_m), 152);
        assert_eq!(offset_of!(VelocitySample, velocity_mps), 24);
        assert_eq!(offset_of!(VelocitySample, height_m), 152);
        assert_eq!(offset_of!(RunStatus, contacts), 32);
        assert_eq!(offset_of!(RunStatus, bonds_broken), 40);
        assert_eq!(offset_of!(RunStatus, particles), 48);
        assert_eq!(offset_of!(ParticleRecord, velocity_mps), 16);
        assert_eq!(offset_of!(ParticleRecord, id), 28);
        assert_eq!(align_of::<PressureSample>(), 8);
        assert_eq!(align_of::<ParticleRecord>(), 4);
    }
}
