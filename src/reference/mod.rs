//! Brute-force references that the diffusion models are measured against.

pub mod adding_doubling;
pub mod chandrasekhar;
pub mod profile_accuracy;
pub mod random_walk;
pub mod scene_accuracy;
