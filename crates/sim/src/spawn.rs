//! A scene's robots as entities, in one call.
//!
//! For each robot, in the scene's order: its CPG network; then, when the
//! world has the physics plugin ([`Physics`]), its body at its placement
//! (links, joints, motors; every joint's motoneuron gets [`Actuates`](serpens_physics::Actuates)),
//! the scene's course on its metrics, and its feedback controllers and
//! phase feedback. Before the robots, the scene's world settings: its
//! terrain and whether robots collide with each other.
//!
//! ```
//! use bevy_ecs::prelude::*;
//! use serpens_cpg::CpgPlugin;
//! use serpens_physics::PhysicsPlugin;
//! use serpens_sim::spawn_scene;
//!
//! let scene = serpens_scene::presets::find("two_snakes").unwrap().scene().unwrap();
//! let (mut world, mut schedule) = (World::new(), Schedule::default());
//! CpgPlugin::new(scene.simulation().dt).add_to(&mut world, &mut schedule);
//! PhysicsPlugin.add_to(&mut world, &mut schedule);
//! let spawned = spawn_scene(&mut world, &scene).unwrap();
//! assert_eq!(spawned.robots.len(), 2);
//! assert!(spawned.robots.iter().all(|r| r.robot.is_some()), "with physics, every robot has a body");
//! ```

use bevy_ecs::prelude::*;
use serpens_cpg::{SimClock, spawn_network_at};
use serpens_feedback::{FeedbackError, spawn_feedback};
use serpens_model::network::SpecErrors;
use serpens_physics::{LinkPose, Physics, Placement, RobotMetrics, build_robot, link_centre};
use serpens_scene::Scene;

/// The entities of one spawned robot.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RobotEntities {
    /// Its name in the scene.
    pub name: String,
    /// Its CPG network's root.
    pub network: Entity,
    /// Its body (the robot entity), with physics.
    pub robot: Option<Entity>,
}

/// The entities of a spawned scene, robot by robot in its order.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SceneEntities {
    /// One entry per robot.
    pub robots: Vec<RobotEntities>,
}

/// Why a scene could not be spawned.
#[derive(Clone, Debug, PartialEq)]
pub enum SpawnError {
    /// The world has no CPG ([`serpens_cpg::CpgPlugin`] not added).
    NoClock,
    /// The scene's step differs from the world's.
    StepMismatch {
        /// The scene's `dt` (s).
        scene: f64,
        /// The world's [`SimClock::dt`] (s).
        world: f64,
    },
    /// A robot's network is invalid.
    Network {
        /// The robot.
        robot: String,
        /// What is wrong.
        errors: SpecErrors,
    },
    /// A robot's feedback cannot be spawned.
    Feedback {
        /// The robot.
        robot: String,
        /// What is wrong.
        error: FeedbackError,
    },
    /// The world already holds robots on another terrain: a scene's terrain
    /// replaces nothing under robots already there.
    TerrainConflict,
    /// A robot would start inside a robot already in the world.
    Overlap {
        /// The robot.
        robot: String,
        /// The nearest existing link centre to one of its links (m).
        distance: f64,
    },
}

impl std::fmt::Display for SpawnError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SpawnError::NoClock => {
                f.write_str("the world has no CPG: add CpgPlugin (or SerpensPlugins) first")
            }
            SpawnError::StepMismatch { scene, world } => write!(
                f,
                "the scene steps dt = {scene} s but the world steps {world} s: set the plugins' dt from the scene"
            ),
            SpawnError::Network { errors, .. } => write!(f, "{errors}"),
            SpawnError::Feedback { error, .. } => write!(f, "{error}"),
            SpawnError::TerrainConflict => f.write_str(
                "the world's robots stand on another terrain: spawn scenes of one terrain into one world",
            ),
            SpawnError::Overlap { robot, distance } => write!(
                f,
                "robot `{robot}` would start inside a robot already in the world (link centres {distance:.3} m apart): place it elsewhere with spawn_scene_at"
            ),
        }
    }
}

impl std::error::Error for SpawnError {}

/// Spawn every robot of `scene` (see the module docs) and return their entities.
pub fn spawn_scene(world: &mut World, scene: &Scene) -> Result<SceneEntities, SpawnError> {
    spawn_scene_at(world, scene, Placement::default())
}

/// [`spawn_scene`] with the whole scene moved: every robot's start turned by
/// `placement.heading` about the origin, then shifted by `placement.origin`
/// (a second copy of a scene beside the first). Refused, with nothing
/// spawned, if a robot would start inside one already in the world, or if
/// the world's robots stand on another terrain.
///
/// ```
/// use bevy_ecs::prelude::*;
/// use serpens_cpg::CpgPlugin;
/// use serpens_physics::{PhysicsPlugin, Placement};
/// use serpens_sim::{SpawnError, spawn_scene, spawn_scene_at};
///
/// let scene = serpens_scene::presets::find("sidewinding").unwrap().scene().unwrap();
/// let (mut world, mut schedule) = (World::new(), Schedule::default());
/// CpgPlugin::new(scene.simulation().dt).add_to(&mut world, &mut schedule);
/// PhysicsPlugin.add_to(&mut world, &mut schedule);
/// spawn_scene(&mut world, &scene).unwrap();
/// // The same spot again: refused.
/// assert!(matches!(spawn_scene(&mut world, &scene), Err(SpawnError::Overlap { .. })));
/// // A metre to the side: a second robot.
/// spawn_scene_at(&mut world, &scene, Placement { origin: [0.0, 1.0], heading: 0.0 }).unwrap();
/// ```
pub fn spawn_scene_at(
    world: &mut World,
    scene: &Scene,
    placement: Placement,
) -> Result<SceneEntities, SpawnError> {
    let physics = world.contains_resource::<Physics>();
    let robots: Vec<(Entity, Option<Entity>)> = scene
        .robots()
        .iter()
        .map(|_| (world.spawn_empty().id(), physics.then(|| world.spawn_empty().id())))
        .collect();
    let spawned = spawn_scene_into(world, scene, &robots, placement);
    if spawned.is_err() {
        for &(network, robot) in &robots {
            for entity in std::iter::once(network).chain(robot) {
                world.despawn(entity);
            }
        }
    }
    spawned
}

/// [`spawn_scene`] on entities reserved for it: per robot its network root
/// and, with physics, its body.
fn spawn_scene_into(
    world: &mut World,
    scene: &Scene,
    reserved: &[(Entity, Option<Entity>)],
    moved: Placement,
) -> Result<SceneEntities, SpawnError> {
    let dt = world.get_resource::<SimClock>().ok_or(SpawnError::NoClock)?.dt();
    if dt != scene.simulation().dt {
        return Err(SpawnError::StepMismatch { scene: scene.simulation().dt, world: dt });
    }
    // Each robot's start, the whole scene turned and shifted by `moved`.
    let (sin, cos) = moved.heading.sin_cos();
    let placements: Vec<Placement> = scene
        .robots()
        .iter()
        .map(|r| {
            let [x, y] = r.origin;
            Placement {
                origin: [moved.origin[0] + cos * x - sin * y, moved.origin[1] + sin * x + cos * y],
                heading: r.heading + moved.heading,
            }
        })
        .collect();
    if let Some(physics) = world.get_resource::<Physics>() {
        if physics.robot_count() > 0 && physics.terrain() != scene.terrain() {
            return Err(SpawnError::TerrainConflict);
        }
        let existing: Vec<[f64; 3]> =
            world.iter_entities().filter_map(|e| e.get::<LinkPose>()).map(|p| p.translation).collect();
        for (r, &placement) in scene.robots().iter().zip(&placements) {
            let nearest = (0..r.body.link_count())
                .map(|i| link_centre(&r.body, placement, i))
                .flat_map(|(x, y)| existing.iter().map(move |p| (p[0] - x).hypot(p[1] - y)))
                .fold(f64::INFINITY, f64::min);
            // Closer than a link is wide: the two bodies would start interpenetrating.
            if nearest < r.body.link.width {
                return Err(SpawnError::Overlap { robot: r.name.clone(), distance: nearest });
            }
        }
    }
    if let Some(mut physics) = world.get_resource_mut::<Physics>() {
        physics.robot_collisions = scene.simulation().robot_collisions;
        physics.set_terrain(scene.terrain().clone());
    }
    let mut robots = Vec::new();
    for ((r, &(network, robot)), &placement) in scene.robots().iter().zip(reserved).zip(&placements) {
        spawn_network_at(world, network, &r.network)
            .map_err(|errors| SpawnError::Network { robot: r.name.clone(), errors })?;
        if let Some(robot) = robot {
            build_robot(world, robot, network, &r.body, placement);
            if let Some(mut metrics) = world.get_mut::<RobotMetrics>(robot) {
                metrics.course = scene.course();
            }
            spawn_feedback(world, network, &r.network, robot)
                .map_err(|error| SpawnError::Feedback { robot: r.name.clone(), error })?;
        }
        robots.push(RobotEntities { name: r.name.clone(), network, robot });
    }
    Ok(SceneEntities { robots })
}

/// A [`Command`] that spawns a scene on entities reserved for it (see
/// [`SpawnSceneExt::spawn_scene`]); an error goes to the world's error handler.
pub struct SpawnScene {
    scene: Scene,
    reserved: Vec<(Entity, Option<Entity>)>,
}

impl Command for SpawnScene {
    type Out = Result<(), SpawnError>;

    fn apply(self, world: &mut World) -> Self::Out {
        let mut reserved = self.reserved;
        if !world.contains_resource::<Physics>() {
            // No physics: the bodies reserved for the robots stay unused.
            for (_, robot) in &mut reserved {
                if let Some(entity) = robot.take() {
                    world.despawn(entity);
                }
            }
        }
        spawn_scene_into(world, &self.scene, &reserved, Placement::default()).map(|_| ())
    }
}

/// Spawning scenes from a system.
pub trait SpawnSceneExt {
    /// Queue the spawn of `scene`'s robots and return their entities now:
    /// every robot's network root and body entity (a body entity stays
    /// empty, and is despawned, in a world without physics).
    ///
    /// ```
    /// use bevy_ecs::prelude::*;
    /// use bevy_ecs::system::RunSystemOnce;
    /// use serpens_cpg::CpgPlugin;
    /// use serpens_physics::{PhysicsPlugin, Robot};
    /// use serpens_sim::SpawnSceneExt;
    ///
    /// let scene = serpens_scene::presets::find("sidewinding").unwrap().scene().unwrap();
    /// let (mut world, mut schedule) = (World::new(), Schedule::default());
    /// CpgPlugin::new(scene.simulation().dt).add_to(&mut world, &mut schedule);
    /// PhysicsPlugin.add_to(&mut world, &mut schedule);
    /// let spawned = world.run_system_once(move |mut commands: Commands| commands.spawn_scene(scene.clone())).unwrap();
    /// let robot = spawned.robots[0].robot.unwrap();
    /// assert!(world.get::<Robot>(robot).is_some());
    /// ```
    fn spawn_scene(&mut self, scene: Scene) -> SceneEntities;
}

impl SpawnSceneExt for Commands<'_, '_> {
    fn spawn_scene(&mut self, scene: Scene) -> SceneEntities {
        let reserved: Vec<(Entity, Option<Entity>)> =
            scene.robots().iter().map(|_| (self.spawn_empty().id(), Some(self.spawn_empty().id()))).collect();
        let robots = scene
            .robots()
            .iter()
            .zip(&reserved)
            .map(|(r, &(network, robot))| RobotEntities { name: r.name.clone(), network, robot })
            .collect();
        self.queue(SpawnScene { scene, reserved });
        SceneEntities { robots }
    }
}
