//! The integration tests, linked as one binary: each file of this folder is a module.
//! Filter by file with its module path, e.g. `cargo test -p sionne-tests --release pylon::`.

mod bonds;
mod capacity;
mod cli;
mod conservation;
mod contact;
mod determinism;
mod diagnostics;
mod inputs;
mod obstacles;
mod outputs;
mod periodic;
mod properties;
mod pylon;
mod sliding;
mod stability;
mod study;
mod sweep;
mod telemetry_bridge;
mod telemetry_common;
mod telemetry_fuzz;
mod telemetry_live;
mod telemetry_record;
mod telemetry_viewer;
