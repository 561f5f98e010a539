//! Light transport algorithms.

pub mod path;
mod single;
mod subsurface;
mod walk;

pub use path::{NoObserver, PathTracer, RayObserver, TraceStats};
