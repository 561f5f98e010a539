//! lucent: a physically based renderer for translucent materials.
//!
//! The library does the work; the `lucent` binary is a thin command line over it. Parsing a
//! scene ([`scene::desc`]) is separate from building it ([`scene::build`]) and from rendering
//! it ([`render`]).
//!
//! Units: geometry is f32 in scene units; a scene states `scale_mm_per_unit`. Radiometry is
//! linear RGB through [`color::Rgb`].

pub mod accel;
pub mod bench;
pub mod bsdf;
pub mod bssrdf;
pub mod camera;
pub mod color;
pub mod compare;
pub mod error;
pub mod export;
pub mod geometry;
pub mod harness;
pub mod image;
pub mod integrator;
pub mod light;
pub mod math;
pub mod output;
pub mod plan;
pub mod profile;
pub mod reference;
pub mod render;
pub mod sampler;
pub mod scene;
pub mod stats;
pub mod system;
pub mod texture;
pub mod texture_space;

pub use color::Rgb;
pub use error::{Error, Result};
