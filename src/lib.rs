//! # serpens
//!
//! Simulation of CPG-controlled snake robots: a triple-layered central
//! pattern generator (rhythm generation, pattern generation and motoneuron
//! layers) as a `bevy_ecs` dataflow.
//!
//! This facade re-exports the building blocks:
//!
//! | module | crate | what |
//! |---|---|---|
//! | [`model`] | `serpens_model` | the equations, plain `f64`, no ECS |
//! | [`cpg`] | `serpens_cpg` | the CPG as entities, components and ordered system sets |
//! | [`scene`] | `serpens_scene` | the RON scene format (feature `scene`, on by default) |
//! | [`physics`] | `serpens_physics` | the rapier3d robot and gait metrics (feature `physics`, on by default) |
//! | [`feedback`] | `serpens_feedback` | sensors and feedback controllers around the CPG (feature `physics`) |
//! | [`telemetry`] | `serpens_telemetry` | Rerun recordings and live viewing (feature `telemetry`, with `cli`) |
//! | [`cli`] | `serpens_cli` | the command line and its scene runner (feature `cli`, on by default) |
//!
//! An app that embeds only the CPG (and the physics) builds without the
//! Rerun SDK: `serpens = { default-features = false, features = ["physics"] }`.
//!
//! ```
//! use serpens::prelude::*;
//!
//! let mut world = World::new();
//! let mut schedule = Schedule::default();
//! CpgPlugin::new(1.0 / 240.0).add_to(&mut world, &mut schedule);
//! let network = spawn_network(&mut world, &serpens::model::network::figure8()).unwrap();
//! for _ in 0..(20 * 240) {
//!     schedule.run(&mut world);
//! }
//! let s = NetworkSnapshot::read(&mut world, network).unwrap();
//! let lead = s.units[1].rhythm_phase - s.units[0].rhythm_phase;
//! assert!((lead - std::f64::consts::FRAC_PI_4).abs() < 1e-6);
//! ```

#[cfg(feature = "cli")]
pub use serpens_cli as cli;
pub use serpens_cpg as cpg;
#[cfg(feature = "physics")]
pub use serpens_feedback as feedback;
pub use serpens_model as model;
#[cfg(feature = "physics")]
pub use serpens_physics as physics;
#[cfg(feature = "scene")]
pub use serpens_scene as scene;
#[cfg(feature = "telemetry")]
pub use serpens_telemetry as telemetry;

/// The model's types, the CPG plugin and `bevy_ecs`'s own prelude.
pub mod prelude {
    pub use bevy_ecs::prelude::*;
    pub use serpens_cpg::prelude::*;
    pub use serpens_model::prelude::*;
}
