#![doc = include_str!("../README.md")]
//!
//! # Example
//!
//! ```
//! use serpens_sim::Simulation;
//!
//! let scene = serpens_scene::presets::find("sidewinding").unwrap().scene().unwrap();
//! let mut sim = Simulation::new(&scene).unwrap();
//! sim.run(2.0).unwrap();
//! let metrics = sim.metrics(scene.body().length(), 0.3).unwrap();
//! assert!(metrics.com[2] > 0.0, "on the ground");
//! ```

pub mod simulation;
pub mod spawn;

pub use simulation::{Simulation, SimulationError, SimulationOptions, step_count};
pub use spawn::{
    RobotEntities, SceneEntities, SpawnError, SpawnScene, SpawnSceneExt, spawn_scene, spawn_scene_at,
};
