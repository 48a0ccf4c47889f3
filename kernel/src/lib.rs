#![no_std]
#![doc = include_str!("../README.md")]
// `f64::from(x)` widens `Real` in the default f32 build and is the identity with `f64`.
#![cfg_attr(feature = "f64", allow(clippy::useless_conversion))]

mod assemble;
mod bond;
mod contact;
mod cut;
mod diagnostics;
mod error;
mod exec;
mod grid;
mod integrate;
pub mod math;
mod neighbor;
mod overlap;
mod params;
pub mod samples;
mod sensor;
mod stability;
mod storage;
mod stress;
mod wall;
mod world;

pub use heapless;

pub use bond::{BondBreak, MAX_BREAKS};
pub use diagnostics::Fnv1a;
pub use error::{Cause, Error};
pub use exec::{Executor, Phase, Serial, MAX_CHUNKS};
pub use math::Real;
pub use overlap::Overlap;
pub use params::{
    Bond, ContactLaw, Domain, Forcing, OverlapPolicy, Params, Profile, Reform, Shape, Wall,
    COINCIDENT_FRACTION, DEFAULT_DT_SAFETY, MAX_PRISM_VERTICES, MAX_WALLS,
};
pub use samples::{ParticleRecord, PressureSample, RunStatus, VelocitySample, MAX_CELLS};
pub use sensor::{PressureCell, ProbeReading, VelocityProbe, MAX_PROBES};
pub use storage::{
    Aux, Body, BondSlot, Capacity, Column, HistorySlot, InlineStorage, Lengths, Listed, Load,
    Moment, PairOut, PairSlot, Storage, WallSlot, MAX_PARTICLES,
};
pub use stress::{ContactForce, ForceSlab, Region};
pub use world::{Parked, Sphere, StepStats, World};
