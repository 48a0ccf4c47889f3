//! The sionne host: scenes, the run loop and its threads, traces and summaries.

pub mod arena;
pub mod build;
pub mod cli;
pub mod packing;
pub mod progress;
pub mod run;
pub mod scene;
pub mod threads;
pub mod trace;
