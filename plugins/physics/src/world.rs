//! The rapier world as a resource.

use bevy_ecs::prelude::*;
use rapier3d::prelude::*;
use serpens_model::terrain::Terrain;

/// The physics world: z up, gravity −9.81 m/s², and the ground: by default
/// the plane z = 0 (a half-space: one cheap plane test per link instead of a
/// box–box test), or any [`Terrain`] ([`Physics::set_terrain`]).
#[derive(Resource)]
pub struct Physics {
    /// Bodies, colliders, joints and pipelines.
    pub world: PhysicsWorld,
    /// The ground surface's collider.
    pub ground: ColliderHandle,
    /// Every collider of the terrain: the surface's, its steps' and its obstacles'.
    pub(crate) terrain_colliders: Vec<ColliderHandle>,
    /// The terrain they were built from.
    pub(crate) terrain: Terrain,
    /// Whether robots spawned from now on collide with other robots
    /// (default `true`). A robot's own links always collide with each other
    /// (but for the two of each joint) and with the ground.
    pub robot_collisions: bool,
    /// Robots spawned so far (each gets its own collision group).
    pub(crate) robots: u32,
    /// Whether the terrain has friction patches (its colliders then run the
    /// contact hook, [`GroundFrictionHook`](crate::GroundFrictionHook)).
    pub(crate) friction_patches: bool,
}

impl Physics {
    /// An empty world stepping `dt` seconds. The ground's own friction is
    /// high: with the `Min` combine rule each link's coefficient decides.
    pub fn new(dt: f64) -> Self {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -9.81);
        world.integration_parameters.dt = dt as f32;
        // The broad phase's tree is not re-balanced as the links move: a
        // world of a few dozen boxes gains nothing from a better tree, and the
        // incremental optimizer rebuilt a subtree every few steps (2.4 k of a
        // sidewinding step's 239 k instructions; the same pairs, the same
        // run). Its leaves re-fit only when a link moves by 1/8 of its
        // smallest extent (6 mm for 5 cm links) rather than a fixed 4 % of
        // the length unit (2 mm): fewer tree updates, the same pairs.
        world.broad_phase = BroadPhaseBvh::with_optimization_strategy(BvhOptimizationStrategy::None);
        world.broad_phase.adaptive_change_detection_margin = true;
        // Box–half-space manifolds without the general dispatch (see `half_space`).
        world.narrow_phase = NarrowPhase::with_query_dispatcher(crate::half_space::query_dispatcher());
        let mut physics = Self {
            world,
            ground: ColliderHandle::invalid(),
            terrain_colliders: Vec::new(),
            terrain: Terrain::default(),
            robot_collisions: true,
            robots: 0,
            friction_patches: false,
        };
        physics.set_terrain(Terrain::default());
        physics
    }

    /// Replace the ground by `terrain`'s colliders (see [`crate::terrain`])
    /// and its media (see [`crate::media`]).
    pub fn set_terrain(&mut self, terrain: Terrain) {
        for handle in self.terrain_colliders.drain(..) {
            let w = &mut self.world;
            w.colliders.remove(handle, &mut w.islands, &mut w.bodies, &mut w.soft_bodies, false);
        }
        self.terrain_colliders = crate::terrain::colliders(&terrain)
            .into_iter()
            .map(|collider| self.world.colliders.insert(collider))
            .collect();
        self.ground = self.terrain_colliders[0];
        self.friction_patches = crate::media::has_friction_patch(&terrain.media);
        if self.friction_patches {
            for &handle in &self.terrain_colliders {
                if let Some(collider) = self.world.colliders.get_mut(handle) {
                    collider.set_active_hooks(ActiveHooks::MODIFY_SOLVER_CONTACTS);
                }
            }
        }
        self.terrain = terrain;
    }

    /// How many robots have been built in this world.
    pub fn robot_count(&self) -> u32 {
        self.robots
    }

    /// The terrain of the world.
    pub fn terrain(&self) -> &Terrain {
        &self.terrain
    }

    /// Whether `collider` is part of the terrain (surface, steps or obstacles).
    pub fn is_terrain(&self, collider: ColliderHandle) -> bool {
        self.terrain_colliders.contains(&collider)
    }

    /// Collision groups of the links of the `robot`-th robot: everything
    /// when robots collide; else its own group (one of 31, so with more than
    /// 31 robots, robots 31 apart share one) against the ground's and its own.
    pub(crate) fn link_groups(&self, robot: u32) -> InteractionGroups {
        if self.robot_collisions {
            return InteractionGroups::default();
        }
        let own = Group::from_bits_truncate(1 << (1 + robot % 31));
        InteractionGroups::new(own, Group::GROUP_1 | own, InteractionTestMode::And)
    }
}

/// What went wrong with a link.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LinkFailure {
    /// It moved faster than [`MAX_LINK_SPEED`](crate::MAX_LINK_SPEED) (m/s).
    Exploded {
        /// Its speed (m/s).
        speed: f64,
    },
    /// Its position or velocity is no longer finite.
    Diverged,
}

/// Why the physics stopped.
#[derive(Clone, Debug, PartialEq)]
pub struct PhysicsError {
    /// Simulation time of the step (s).
    pub time: f64,
    /// The robot the link belongs to.
    pub robot: Entity,
    /// Link index from the head.
    pub link: usize,
    /// What happened.
    pub failure: LinkFailure,
}

impl std::fmt::Display for PhysicsError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "at t = {:.6} s: link {} ", self.time, self.link)?;
        match self.failure {
            LinkFailure::Exploded { speed } => {
                write!(f, "exploded: speed {speed:.1} m/s (more than {} m/s)", crate::MAX_LINK_SPEED)
            }
            LinkFailure::Diverged => f.write_str("diverged: its state is not finite"),
        }
    }
}

impl std::error::Error for PhysicsError {}

/// The first error that stopped the physics, if any; while set nothing steps.
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct PhysicsFault(pub Option<PhysicsError>);

/// The physics stopped (written once, in the step that failed; [`PhysicsFault`] keeps the error).
#[derive(Message, Clone, Debug, PartialEq)]
pub struct PhysicsFaulted(pub PhysicsError);

impl serpens_core::Fault for PhysicsFault {
    type Message = PhysicsFaulted;
    fn announcement(&self) -> Option<PhysicsFaulted> {
        self.0.clone().map(PhysicsFaulted)
    }
}
