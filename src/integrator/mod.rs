//! Light transport algorithms.

pub mod path;
pub mod reach;
mod single;
mod subsurface;
mod texture_space;
mod walk;

pub use path::{NoObserver, PathTracer, RayObserver, TraceStats};
