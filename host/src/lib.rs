//! The sionne host: scenes, the run loop and its threads, traces and summaries, telemetry
//! (live streams, recordings, replay, listener, inspect), parametric sweeps and the study's
//! report (analysis, charts, report.md) of a sweep folder.

// `f64::from(x)` widens the kernel's `Real` in the default f32 build and is the identity with `f64`.
#![cfg_attr(feature = "f64", allow(clippy::useless_conversion))]

pub mod arena;
pub mod bridge;
pub mod build;
pub mod cli;
pub mod driver;
pub mod error;
pub mod inspect;
pub mod interrupt;
pub mod listen;
pub mod live_error;
pub mod output;
pub mod packing;
pub mod probe;
pub mod progress;
pub mod pylon;
pub mod replay;
pub mod run;
pub mod scene;
pub mod scene_file;
pub mod stand_in;
pub mod study;
pub mod sweep;
pub mod telemetry;
pub mod threads;
pub mod trace;
