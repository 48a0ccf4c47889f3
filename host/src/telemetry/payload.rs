//! iceoryx2 payloads: `#[repr(C)]` mirrors of the kernel's sample types
//! ([`sionne_kernel::samples`]) marked zero-copy with stable cross-process type names.
//!
//! The kernel is `no_std` and transport-free, so it cannot carry iceoryx2's derive, and the
//! orphan rule forbids implementing iceoryx2's trait for a kernel type here; each mirror has
//! the kernel type's fields in the same order (the size assertions and the conversion tests
//! below hold them together), and a sample is converted by value (a copy of 56 to 280 bytes).

use iceoryx2::prelude::ZeroCopySend;
use sionne_kernel::{ParticleRecord, PressureSample, RunStatus, VelocitySample, MAX_CELLS};

/// Wire form of [`PressureSample`] (type name `sionne::PressureSample`, 280 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
#[type_name("sionne::PressureSample")]
pub struct PressureMsg {
    /// Simulated time, s.
    pub time_s: f64,
    /// Step number.
    pub step: u64,
    /// Cells in use.
    pub count: u32,
    /// Padding, 0.
    pub pad: u32,
    /// Pressure per cell, Pa.
    pub pressure_pa: [f64; MAX_CELLS],
    /// Height per cell, m.
    pub height_m: [f64; MAX_CELLS],
}

/// Wire form of [`VelocitySample`] (type name `sionne::VelocitySample`, 280 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
#[type_name("sionne::VelocitySample")]
pub struct VelocityMsg {
    /// Simulated time, s.
    pub time_s: f64,
    /// Step number.
    pub step: u64,
    /// Sensors in use.
    pub count: u32,
    /// Padding, 0.
    pub pad: u32,
    /// Speed per sensor, m/s.
    pub velocity_mps: [f64; MAX_CELLS],
    /// Height per sensor, m.
    pub height_m: [f64; MAX_CELLS],
}

/// Wire form of [`RunStatus`] (type name `sionne::RunStatus`, 56 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
#[type_name("sionne::RunStatus")]
pub struct StatusMsg {
    /// Step number.
    pub step: u64,
    /// Simulated time, s.
    pub time_s: f64,
    /// Stepping rate, steps/s.
    pub steps_per_s: f64,
    /// Kinetic energy, J.
    pub kinetic_energy_j: f64,
    /// Touching pairs.
    pub contacts: u32,
    /// Live bonds.
    pub bonds: u32,
    /// Bonds broken since the start.
    pub bonds_broken: u64,
    /// Particles.
    pub particles: u32,
    /// Padding, 0.
    pub pad: u32,
}

/// Wire form of [`ParticleRecord`] (type name `sionne::ParticleRecord`, 32 bytes); a frame
/// is a slice of these with a [`ParticleHeader`] user header.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
#[type_name("sionne::ParticleRecord")]
pub struct ParticleMsg {
    /// Centre, m.
    pub position_m: [f32; 3],
    /// Radius, m.
    pub radius_m: f32,
    /// Velocity, m/s.
    pub velocity_mps: [f32; 3],
    /// Particle id.
    pub id: u32,
}

/// Height bands a face-load sample holds (1 m bands: flows up to 31 m deep).
pub const MAX_FACE_BANDS: usize = 32;

/// The streamwise load on the pylon's whole upstream face, whole and per height band,
/// at one sampling instant (type name `sionne::FaceLoadSample`, 800 bytes). A host type
/// (the kernel has no notion of the face's bands), so it is its own wire form. Entries at
/// and beyond `count` are zero.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
#[type_name("sionne::FaceLoadSample")]
pub struct FaceLoadSample {
    /// Simulated time, s.
    pub time_s: f64,
    /// Step number.
    pub step: u64,
    /// Bands in use.
    pub count: u32,
    /// Padding, 0.
    pub pad: u32,
    /// The whole face's streamwise load over its projected area, Pa.
    pub pressure_pa: f64,
    /// Bottom of each band, m.
    pub z_lo_m: [f64; MAX_FACE_BANDS],
    /// Top of each band, m.
    pub z_hi_m: [f64; MAX_FACE_BANDS],
    /// Each band's streamwise load over its projected area, Pa.
    pub band_pa: [f64; MAX_FACE_BANDS],
}

impl FaceLoadSample {
    /// No bands, every field zero.
    pub const ZERO: FaceLoadSample = FaceLoadSample {
        time_s: 0.0,
        step: 0,
        count: 0,
        pad: 0,
        pressure_pa: 0.0,
        z_lo_m: [0.0; MAX_FACE_BANDS],
        z_hi_m: [0.0; MAX_FACE_BANDS],
        band_pa: [0.0; MAX_FACE_BANDS],
    };
}

/// User header of a particle frame (type name `sionne::ParticleHeader`, 16 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
#[type_name("sionne::ParticleHeader")]
pub struct ParticleHeader {
    /// Simulated time, s.
    pub time_s: f64,
    /// Step number.
    pub step: u64,
}

const _: () = assert!(size_of::<PressureMsg>() == size_of::<PressureSample>());
const _: () = assert!(size_of::<VelocityMsg>() == size_of::<VelocitySample>());
const _: () = assert!(size_of::<StatusMsg>() == size_of::<RunStatus>());
const _: () = assert!(size_of::<ParticleMsg>() == size_of::<ParticleRecord>());
const _: () = assert!(size_of::<ParticleHeader>() == 16);
const _: () = assert!(size_of::<FaceLoadSample>() == 32 + 24 * MAX_FACE_BANDS);

impl From<&PressureSample> for PressureMsg {
    fn from(s: &PressureSample) -> Self {
        PressureMsg {
            time_s: s.time_s,
            step: s.step,
            count: s.count,
            pad: 0,
            pressure_pa: s.pressure_pa,
            height_m: s.height_m,
        }
    }
}

impl From<&PressureMsg> for PressureSample {
    fn from(m: &PressureMsg) -> Self {
        PressureSample {
            time_s: m.time_s,
            step: m.step,
            count: m.count,
            pad: 0,
            pressure_pa: m.pressure_pa,
            height_m: m.height_m,
        }
    }
}

impl From<&VelocitySample> for VelocityMsg {
    fn from(s: &VelocitySample) -> Self {
        VelocityMsg {
            time_s: s.time_s,
            step: s.step,
            count: s.count,
            pad: 0,
            velocity_mps: s.velocity_mps,
            height_m: s.height_m,
        }
    }
}

impl From<&VelocityMsg> for VelocitySample {
    fn from(m: &VelocityMsg) -> Self {
        VelocitySample {
            time_s: m.time_s,
            step: m.step,
            count: m.count,
            pad: 0,
            velocity_mps: m.velocity_mps,
            height_m: m.height_m,
        }
    }
}

impl From<&RunStatus> for StatusMsg {
    fn from(s: &RunStatus) -> Self {
        StatusMsg {
            step: s.step,
            time_s: s.time_s,
            steps_per_s: s.steps_per_s,
            kinetic_energy_j: s.kinetic_energy_j,
            contacts: s.contacts,
            bonds: s.bonds,
            bonds_broken: s.bonds_broken,
            particles: s.particles,
            pad: 0,
        }
    }
}

impl From<&StatusMsg> for RunStatus {
    fn from(m: &StatusMsg) -> Self {
        RunStatus {
            step: m.step,
            time_s: m.time_s,
            steps_per_s: m.steps_per_s,
            kinetic_energy_j: m.kinetic_energy_j,
            contacts: m.contacts,
            bonds: m.bonds,
            bonds_broken: m.bonds_broken,
            particles: m.particles,
            pad: 0,
        }
    }
}

impl From<&ParticleRecord> for ParticleMsg {
    fn from(p: &ParticleRecord) -> Self {
        ParticleMsg {
            position_m: p.position_m,
            radius_m: p.radius_m,
            velocity_mps: p.velocity_mps,
            id: p.id,
        }
    }
}

impl From<&ParticleMsg> for ParticleRecord {
    fn from(p: &ParticleMsg) -> Self {
        ParticleRecord {
            position_m: p.position_m,
            radius_m: p.radius_m,
            velocity_mps: p.velocity_mps,
            id: p.id,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::mem::offset_of;

    #[test]
    fn mirrors_have_the_kernel_offsets() {
        assert_eq!(
            offset_of!(PressureMsg, pressure_pa),
            offset_of!(PressureSample, pressure_pa)
        );
        assert_eq!(
            offset_of!(PressureMsg, height_m),
            offset_of!(PressureSample, height_m)
        );
        assert_eq!(
            offset_of!(VelocityMsg, height_m),
            offset_of!(VelocitySample, height_m)
        );
        assert_eq!(
            offset_of!(StatusMsg, bonds_broken),
            offset_of!(RunStatus, bonds_broken)
        );
        assert_eq!(
            offset_of!(StatusMsg, particles),
            offset_of!(RunStatus, particles)
        );
        assert_eq!(offset_of!(ParticleMsg, id), offset_of!(ParticleRecord, id));
    }

    #[test]
    fn conversions_round_trip() {
        let mut p = PressureSample::ZERO;
        p.time_s = 0.125;
        p.step = 7;
        p.count = 2;
        p.pressure_pa[1] = 3.5e3;
        p.height_m[1] = 1.25;
        assert_eq!(PressureSample::from(&PressureMsg::from(&p)), p);
        let mut s = RunStatus::ZERO;
        s.bonds_broken = 9;
        s.particles = 441;
        assert_eq!(RunStatus::from(&StatusMsg::from(&s)), s);
    }
}
