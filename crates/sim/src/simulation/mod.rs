//! One scene (or one network) in its own world: the plugins' plain form on
//! a `World` + `Schedule` stepped at the scene's `dt`, read out row by row
//! for the CSV and the summary.

use bevy_ecs::prelude::*;
use serpens_cpg::prelude::*;
use serpens_feedback::FeedbackPlugin;
use serpens_model::network::{NetworkSpec, SpecErrors};
use serpens_physics::{JointState, LinkPose, MetricsSummary, PhysicsFault, PhysicsPlugin, RobotMetrics};
use serpens_scene::Scene;
#[cfg(feature = "telemetry")]
use serpens_telemetry::{FinishedRecording, Telemetry, TelemetryError, TelemetryPlugin};

use crate::spawn::spawn_scene;

mod csv;
mod error;

pub use error::SimulationError;

/// The steps a run of `duration` seconds takes at `dt`: `⌈duration/dt⌉`
/// (a `duration` within `10⁻⁹` steps of a whole number of steps is that
/// number), at least one.
pub fn step_count(duration: f64, dt: f64) -> u64 {
    (duration / dt - 1e-9).ceil().max(1.0) as u64
}

/// What a [`Simulation`] builds of a scene beside its CPG.
///
/// ```
/// use serpens_sim::{Simulation, SimulationOptions};
///
/// let scene = serpens_scene::presets::find("sidewinding").unwrap().scene().unwrap();
/// let cpg = Simulation::with_options(&scene, SimulationOptions::cpg_only()).unwrap();
/// assert!(cpg.robot().is_none(), "no body without physics");
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SimulationOptions {
    /// The robots' bodies, their physics and feedback: `None` as the
    /// scene's `simulation.physics` says, `Some(false)` the CPG alone,
    /// `Some(true)` with physics whatever the scene says.
    pub physics: Option<bool>,
}

impl SimulationOptions {
    /// The CPG alone: no bodies, no physics, no feedback.
    pub fn cpg_only() -> Self {
        Self { physics: Some(false) }
    }

    /// The robots' bodies, physics and feedback, whatever the scene says.
    pub fn with_physics() -> Self {
        Self { physics: Some(true) }
    }

    /// With or without the robots' physics (`--no-physics` is `physics(false)`).
    pub fn physics(self, physics: bool) -> Self {
        Self { physics: Some(physics), ..self }
    }
}

/// A scene's world and schedule.
pub struct Simulation {
    world: World,
    schedule: Schedule,
    /// The scene's robots, in its order.
    robots: Vec<Member>,
}

/// One robot of the world: its network and, with physics, its body.
struct Member {
    /// Its name: prefixes CSV columns and entity names when there are several.
    name: String,
    root: Entity,
    layout: NetworkLayout,
    /// The robot entity and, per unit and joint, the joint entity.
    robot: Option<(Entity, Vec<Vec<Entity>>)>,
}

impl Simulation {
    /// The scene as it says: every robot's network and, with
    /// `simulation.physics`, its body, feedback controllers and phase
    /// feedback ([`spawn_scene`]), in a new world with the CPG (and the
    /// physics and feedback) plugins.
    pub fn new(scene: &Scene) -> Result<Self, SimulationError> {
        Self::with_options(scene, SimulationOptions::default())
    }

    /// The scene with `options` (e.g. [`SimulationOptions::cpg_only`]).
    pub fn with_options(scene: &Scene, options: SimulationOptions) -> Result<Self, SimulationError> {
        let physics = options.physics.unwrap_or(scene.simulation().physics);
        let (mut world, schedule) = Self::plugged_world(scene.simulation().dt, physics);
        let spawned = spawn_scene(&mut world, scene)?;
        let robots =
            spawned.robots.into_iter().map(|r| Member::new(&world, r.name, r.network, r.robot)).collect();
        Ok(Self { world, schedule, robots })
    }

    /// One network without a body, stepping `dt` seconds.
    pub fn from_network(network: &NetworkSpec, dt: f64) -> Result<Self, SpecErrors> {
        let (mut world, schedule) = Self::plugged_world(dt, false);
        let root = spawn_network(&mut world, network)?;
        let robots = vec![Member::new(&world, network.name.clone(), root, None)];
        Ok(Self { world, schedule, robots })
    }

    /// A world with the CPG (and, with `physics`, the physics and feedback) plugins.
    fn plugged_world(dt: f64, physics: bool) -> (World, Schedule) {
        let mut world = World::new();
        let mut schedule = Schedule::default();
        CpgPlugin::new(dt).add_to(&mut world, &mut schedule);
        if physics {
            PhysicsPlugin.add_to(&mut world, &mut schedule);
            FeedbackPlugin.add_to(&mut world, &mut schedule);
        }
        (world, schedule)
    }

    /// Record telemetry with `plugin` (its recording, sample rate, batch
    /// length) from now on; the current instant is the first sample.
    #[cfg(feature = "telemetry")]
    pub fn record_to(&mut self, plugin: TelemetryPlugin) {
        plugin.add_to(&mut self.world, &mut self.schedule);
        serpens_telemetry::record_telemetry(&mut self.world);
    }

    /// Add systems of your own to the schedule (e.g. a system that reads
    /// the joint commands in `SimSystems::Actuate`).
    pub fn schedule_mut(&mut self) -> &mut Schedule {
        &mut self.schedule
    }

    /// Telemetry warnings not yet reported (a viewer that is missing or went away).
    #[cfg(feature = "telemetry")]
    pub fn telemetry_warnings(&mut self) -> Vec<String> {
        self.world
            .get_resource_mut::<Telemetry>()
            .map_or_else(Vec::new, |mut t| t.recording_mut().take_warnings())
    }

    /// Send the rest of the recording and close it: the `.rrd` written, if
    /// any, and warnings not reported yet.
    #[cfg(feature = "telemetry")]
    pub fn finish_recording(&mut self) -> Result<FinishedRecording, TelemetryError> {
        serpens_telemetry::finish_telemetry(&mut self.world)
    }

    /// The network root of robot `index` (in the scene's order).
    pub fn network(&self, index: usize) -> Entity {
        self.robots[index].root
    }

    /// The (first) robot's network: its units and their entities.
    pub fn layout(&self) -> &NetworkLayout {
        &self.robots[0].layout
    }

    /// The (first) robot's entity (with physics).
    pub fn robot(&self) -> Option<Entity> {
        self.robots[0].robot.as_ref().map(|(r, _)| *r)
    }

    /// Every robot's name and, with physics, its entity, in the scene's order.
    pub fn robots(&self) -> Vec<(&str, Option<Entity>)> {
        self.robots.iter().map(|m| (m.name.as_str(), m.robot.as_ref().map(|(r, _)| *r))).collect()
    }

    /// Every joint's state of the (first) robot (with physics), in unit order then joint order.
    pub fn joint_states(&self) -> Vec<JointState> {
        let Some((_, joints)) = &self.robots[0].robot else { return Vec::new() };
        joints.iter().flatten().filter_map(|&j| self.world.get::<JointState>(j).copied()).collect()
    }

    /// Every link's pose and twist of the (first) robot (with physics), head first.
    pub fn link_poses(&self) -> Vec<LinkPose> {
        let links = self.robots[0].links(&self.world);
        links.iter().map(|&l| self.world.get::<LinkPose>(l).copied().unwrap_or_default()).collect()
    }

    /// The world, for inspection.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The world, to change it between steps.
    pub fn world_mut(&mut self) -> &mut World {
        &mut self.world
    }

    /// The (first) robot's gait metrics so far (with physics), for a gait of `frequency` Hz.
    pub fn metrics(&self, body_length: f64, frequency: f64) -> Option<MetricsSummary> {
        self.robot_metrics(0, body_length, frequency)
    }

    /// Robot `index`'s gait metrics so far (with physics).
    pub fn robot_metrics(&self, index: usize, body_length: f64, frequency: f64) -> Option<MetricsSummary> {
        let (robot, _) = self.robots.get(index)?.robot.as_ref()?;
        Some(self.world.get::<RobotMetrics>(*robot)?.summary(body_length, frequency))
    }

    /// Robot `index`'s work done on it by each medium of the terrain so far
    /// (J, one per `Terrain::media` region; with physics).
    pub fn media_work(&self, index: usize) -> Option<Vec<f64>> {
        let (robot, _) = self.robots.get(index)?.robot.as_ref()?;
        Some(self.world.get::<serpens_physics::MediaWork>(*robot)?.0.clone())
    }

    /// Robot `index`'s triggers: each one's name and when it fired (s; `None`: not yet).
    pub fn trigger_times(&self, index: usize) -> Vec<(String, Option<f64>)> {
        let root = self.robots[index].root;
        self.world
            .iter_entities()
            .filter(|e| e.get::<serpens_cpg::InNetwork>().is_some_and(|n| n.0 == root))
            .filter_map(|e| e.get::<serpens_feedback::Trigger>())
            .map(|trigger| (trigger.spec.name.clone(), trigger.fired_at))
            .collect()
    }

    /// Simulation time (s).
    pub fn time(&self) -> f64 {
        self.world.resource::<SimClock>().time()
    }

    /// One step; the error says when and where the CPG or the physics stopped.
    pub fn step(&mut self) -> Result<(), SimulationError> {
        self.schedule.run(&mut self.world);
        // As bevy_app does after each update: drop the removal messages of
        // the step before last (retired transitions, a resource taken out by
        // `resource_scope`), which would otherwise pile up over a long run.
        self.world.clear_trackers();
        if let Some(error) = &self.world.resource::<CpgFault>().0 {
            return Err(SimulationError::Cpg { error: error.clone(), message: self.describe_error(error) });
        }
        match self.world.get_resource::<PhysicsFault>().and_then(|f| f.0.as_ref()) {
            Some(error) => {
                let robot =
                    self.robots.iter().find(|m| m.robot.as_ref().is_some_and(|(r, _)| *r == error.robot));
                let which = match robot {
                    Some(m) if self.robots.len() > 1 => format!(" (robot `{}`)", m.name),
                    _ => String::new(),
                };
                Err(SimulationError::Physics {
                    error: error.clone(),
                    message: format!("physics stopped {error}{which}"),
                })
            }
            None => Ok(()),
        }
    }

    /// Run for `duration` seconds ([`step_count`] steps), or to the first error.
    pub fn run(&mut self, duration: f64) -> Result<(), SimulationError> {
        for _ in 0..step_count(duration, self.world.resource::<SimClock>().dt()) {
            self.step()?;
        }
        Ok(())
    }

    /// The (first) robot's CPG state, unit by unit.
    pub fn snapshot(&mut self) -> NetworkSnapshot {
        self.snapshot_of(0)
    }

    /// Every robot's CPG state, unit by unit, in the scene's order.
    pub fn snapshots(&mut self) -> Vec<NetworkSnapshot> {
        (0..self.robots.len()).map(|i| self.snapshot_of(i)).collect()
    }

    fn snapshot_of(&mut self, index: usize) -> NetworkSnapshot {
        NetworkSnapshot::read(&mut self.world, self.robots[index].root)
            .expect("the network lives as long as the run")
    }

    /// Per unit of robot `index`, how far its neurons are from phase lock:
    /// the largest `|sin(θ_source − θ − ϕ)|` over their couplings (0 when locked).
    pub fn lock_errors(&self, index: usize) -> Vec<f64> {
        let phase = |e: Entity| self.world.get::<Phase>(e).map_or(f64::NAN, |p| p.0);
        self.robots[index]
            .layout
            .units
            .iter()
            .map(|u| {
                std::iter::once(u.rhythm)
                    .chain(u.pattern.iter().copied())
                    .flat_map(|n| {
                        let own = phase(n);
                        self.world.get::<Couplings>(n).into_iter().flat_map(move |c| {
                            c.0.iter().map(move |c| (c.source, c.phase_bias, own)).collect::<Vec<_>>()
                        })
                    })
                    .map(|(source, bias, own)| (phase(source) - own - bias).sin().abs())
                    .fold(0.0, f64::max)
            })
            .collect()
    }

    /// Name an entity of a network by its layer and place, e.g. `pgl.yaw.3`
    /// (`<robot>.pgl.yaw.3` with several robots).
    pub fn name_of(&self, entity: Entity) -> String {
        let several = self.robots.len() > 1;
        self.robots
            .iter()
            .find_map(|m| {
                let name = m.name_of(entity)?;
                Some(if several { format!("{}.{name}", m.name) } else { name })
            })
            .unwrap_or_else(|| format!("entity {entity}"))
    }
}

impl Member {
    /// The member for network `root` and, with physics, `robot`.
    fn new(world: &World, name: String, root: Entity, robot: Option<Entity>) -> Self {
        let layout = world.get::<NetworkLayout>(root).cloned().unwrap_or_default();
        let robot = robot.map(|robot| {
            let joints = layout
                .units
                .iter()
                .map(|u| {
                    u.motoneurons
                        .iter()
                        .filter_map(|&m| world.get::<serpens_physics::Actuates>(m).map(|a| a.0))
                        .collect()
                })
                .collect();
            (robot, joints)
        });
        Self { name, root, layout, robot }
    }

    /// `rgl.U`, `pgl.U.k` or `mnl.U.k` for a neuron of this robot's network.
    fn name_of(&self, entity: Entity) -> Option<String> {
        for u in &self.layout.units {
            if u.rhythm == entity {
                return Some(format!("rgl.{}", u.name));
            }
            if let Some(k) = u.pattern.iter().position(|&e| e == entity) {
                return Some(format!("pgl.{}.{k}", u.name));
            }
            if let Some(k) = u.motoneurons.iter().position(|&e| e == entity) {
                return Some(format!("mnl.{}.{k}", u.name));
            }
        }
        None
    }
}
