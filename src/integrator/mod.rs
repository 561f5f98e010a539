//! Light transport algorithms.

mod emitters;
pub mod path;
pub mod reach;
mod single;
mod subsurface;
mod texture_space;
mod walk;
mod walk_nee;
mod wavefront;

pub use path::{NoObserver, PathTracer, RayObserver, TraceStats};
pub use wavefront::Wavefront;
