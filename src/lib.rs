//! # serpens
//!
//! Simulation of CPG-controlled snake robots: a triple-layered central
//! pattern generator (rhythm generation, pattern generation and motoneuron
//! layers) as a `bevy_ecs` dataflow driving a `rapier3d` snake.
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
//! | [`sim`] | `serpens_sim` | a scene's robots spawned in one call; the stepping loop (feature `physics`) |
//! | [`telemetry`] | `serpens_telemetry` | Rerun recordings and live viewing (feature `telemetry`, with `cli`) |
//! | [`cli`] | `serpens_cli` | the command line (feature `cli`, on by default) |
//!
//! and [`SerpensPlugins`], every plugin as one Bevy plugin group.
//!
//! An app that embeds the CPG and the physics builds without the Rerun SDK:
//!
//! (the README's "Embedding" section has the whole set, with the profile
//! lines for fast debug builds; `examples/dependent/` is a crate built that
//! way)
//!
//! ```toml
//! [dependencies]
//! serpens = { path = "…/serpens", default-features = false, features = ["physics"] }   # or git = "…"
//! bevy_ecs = { version = "0.20", default-features = false, features = ["std"] }
//! bevy_app = { version = "0.20", default-features = false, features = ["std"] }
//! ```
//!
//! ```
//! use bevy_app::App;
//! use serpens::prelude::*;
//!
//! let scene = Scene::find("sidewinding").unwrap();
//! let mut app = App::new();
//! // With the `telemetry` feature (as here) the group holds the Rerun plugin
//! // too, a live viewer by default; with `physics` alone, `for_scene(&scene)`.
//! app.add_plugins(SerpensPlugins::for_scene(&scene).build().disable::<serpens::telemetry::TelemetryPlugin>());
//! let spawned = spawn_scene(app.world_mut(), &scene).unwrap();
//! for _ in 0..240 {
//!     app.update();
//! }
//! assert_eq!(app.world().resource::<SimClock>().steps(), 240);
//! let network = spawned.robots[0].network;
//! let layout = app.world().get::<NetworkLayout>(network).unwrap();
//! assert!(app.world().get::<MotorCommand>(layout.motoneuron("yaw", 3).unwrap()).is_some());
//! ```

#[cfg(feature = "cli")]
pub use serpens_cli as cli;
pub use serpens_core as core;
pub use serpens_cpg as cpg;
#[cfg(feature = "physics")]
pub use serpens_feedback as feedback;
pub use serpens_model as model;
#[cfg(feature = "physics")]
pub use serpens_physics as physics;
#[cfg(feature = "scene")]
pub use serpens_scene as scene;
#[cfg(feature = "physics")]
pub use serpens_sim as sim;
#[cfg(feature = "telemetry")]
pub use serpens_telemetry as telemetry;

mod plugins;
pub use plugins::{ExitOnFaultPlugin, NEVER_STEPPED_AFTER, NeverStepped, SerpensPlugins};

/// The plugins, the model's types, spawning and run-time control, and
/// `bevy_ecs`'s own prelude.
pub mod prelude {
    pub use crate::{ExitOnFaultPlugin, NeverStepped, SerpensPlugins};
    pub use bevy_app::PluginGroup;
    pub use bevy_ecs::prelude::*;
    pub use serpens_core::prelude::*;
    pub use serpens_cpg::prelude::*;
    #[cfg(feature = "physics")]
    pub use serpens_feedback::{FeedbackPlugin, FeedbackSystems};
    pub use serpens_model::prelude::*;
    #[cfg(feature = "physics")]
    pub use serpens_physics::{
        JointLookup, JointState, LinkPose, PhysicsFaulted, PhysicsPlugin, PhysicsSystems, Placement, Robot,
        RobotLinks, RobotMetrics, head_pose, spawn_robot, spawn_robot_at,
    };
    #[cfg(feature = "scene")]
    pub use serpens_scene::Scene;
    #[cfg(feature = "physics")]
    pub use serpens_sim::{
        SceneEntities, Simulation, SimulationOptions, SpawnError, SpawnSceneExt, spawn_scene, spawn_scene_at,
    };
}
