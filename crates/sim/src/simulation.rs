//! One scene (or one network) in its own world: the plugins' plain form on
//! a `World` + `Schedule` stepped at the scene's `dt`, read out row by row
//! for the CSV and the summary.

use bevy_ecs::prelude::*;
use serpens_cpg::CpgErrorKind;
use serpens_cpg::prelude::*;
use serpens_feedback::FeedbackPlugin;
use serpens_model::columns::{self, JointColumn};
use serpens_model::network::{NetworkSpec, SpecErrors};
use serpens_physics::{
    JointState, MetricsSummary, PhysicsError, PhysicsFault, PhysicsPlugin, RobotMetrics, SeriesElasticDrive,
};
use serpens_scene::Scene;
#[cfg(feature = "telemetry")]
use serpens_telemetry::{FinishedRecording, Telemetry, TelemetryError, TelemetryPlugin};

use crate::spawn::{SpawnError, spawn_scene};

/// The steps a run of `duration` seconds takes at `dt`: `⌈duration/dt⌉`
/// (a `duration` within `10⁻⁹` steps of a whole number of steps is that
/// number), at least one.
pub fn step_count(duration: f64, dt: f64) -> u64 {
    (duration / dt - 1e-9).ceil().max(1.0) as u64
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

/// Why a simulation cannot start or go on.
#[derive(Clone, Debug, PartialEq)]
pub enum SimulationError {
    /// The scene's robots could not be spawned.
    Spawn(SpawnError),
    /// The CPG stopped; `message` names the neuron (`pgl.yaw.3`).
    Cpg {
        /// The error.
        error: CpgError,
        /// It, in the network's names: `at t = … s: …`.
        message: String,
    },
    /// The physics stopped; `message` names the robot when there are several.
    Physics {
        /// The error.
        error: PhysicsError,
        /// It, with the robot's name: `physics stopped at t = … s: …`.
        message: String,
    },
}

impl std::fmt::Display for SimulationError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SimulationError::Spawn(e) => write!(f, "{e}"),
            SimulationError::Cpg { message, .. } | SimulationError::Physics { message, .. } => {
                f.write_str(message)
            }
        }
    }
}

impl std::error::Error for SimulationError {}

impl From<SpawnError> for SimulationError {
    fn from(e: SpawnError) -> Self {
        SimulationError::Spawn(e)
    }
}

impl Simulation {
    /// Spawn every robot's network (and, with `physics`, its body, its
    /// feedback controllers and its phase feedback: [`spawn_scene`]) in a
    /// new world with the CPG (and the physics and feedback) plugins.
    pub fn new(scene: &Scene, physics: bool) -> Result<Self, SimulationError> {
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
    /// the joint commands in `CpgSystems::Actuate`).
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

    /// Column names of the CSV: `t`, the CPG's, then with
    /// physics the joints' angle, velocity and torque (and a series-elastic joint's
    /// motor angle `joint.U.k.motor`), the COM and the heading. With
    /// several robots, each robot's columns in turn, prefixed `<robot>.`.
    pub fn columns(&self) -> Vec<String> {
        let several = self.robots.len() > 1;
        let mut cols = vec![columns::TIME.to_string()];
        for m in &self.robots {
            let named = |c: String| if several { columns::of_robot(&m.name, &c) } else { c };
            cols.extend(m.columns(&self.world).into_iter().map(named));
        }
        cols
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

    /// One CSV row for `snapshots` (one per robot, as [`Self::snapshots`]
    /// gives them), in [`Self::columns`] order.
    pub fn row(&self, snapshots: &[NetworkSnapshot]) -> Vec<f64> {
        let mut row = vec![self.time()];
        for (m, snapshot) in self.robots.iter().zip(snapshots) {
            m.row(&self.world, snapshot, &mut row);
        }
        row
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

    fn describe_error(&self, e: &CpgError) -> String {
        let what = match &e.kind {
            CpgErrorKind::StepTooLarge { dt, max_dt, entity } => format!(
                "dt = {dt} s is too large for the couplings of {} (RK4 is stable up to {max_dt:.6} s)",
                self.name_of(*entity)
            ),
            CpgErrorKind::Diverged { entity } => {
                format!("the CPG diverged: the state of {} is no longer finite", self.name_of(*entity))
            }
            CpgErrorKind::DanglingCoupling { neuron, source } => {
                format!(
                    "{} is coupled to {}, which is not a neuron",
                    self.name_of(*neuron),
                    self.name_of(*source)
                )
            }
            CpgErrorKind::DanglingDriver { motoneuron, driver } => {
                format!(
                    "{} is driven by {}, which is not a neuron",
                    self.name_of(*motoneuron),
                    self.name_of(*driver)
                )
            }
        };
        format!("at t = {:.6} s: {what}", e.time)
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

    /// This robot's CSV columns, without `t` and without its prefix.
    fn columns(&self, world: &World) -> Vec<String> {
        let mut cols: Vec<String> =
            self.layout.units.iter().map(|u| columns::rhythm_phase(&u.name)).collect();
        for u in &self.layout.units {
            for k in 0..u.pattern.len() {
                cols.extend(
                    [JointColumn::PatternPhase, JointColumn::Output, JointColumn::Command]
                        .map(|c| c.name(&u.name, k)),
                );
            }
        }
        if let Some((_, joints)) = &self.robot {
            for (u, unit) in self.layout.units.iter().zip(joints) {
                for (k, &joint) in unit.iter().enumerate() {
                    cols.extend(
                        [JointColumn::Angle, JointColumn::Velocity, JointColumn::Torque]
                            .map(|c| c.name(&u.name, k)),
                    );
                    if world.get::<SeriesElasticDrive>(joint).is_some() {
                        cols.push(JointColumn::MotorAngle.name(&u.name, k));
                    }
                }
            }
            cols.extend(columns::COM.map(String::from));
            cols.push(columns::HEADING.to_string());
        }
        cols
    }

    /// Append this robot's values to `row`, in [`Self::columns`] order.
    fn row(&self, world: &World, snapshot: &NetworkSnapshot, row: &mut Vec<f64>) {
        row.extend(snapshot.units.iter().map(|u| u.rhythm_phase));
        for u in &snapshot.units {
            for k in 0..u.pattern_phases.len() {
                row.extend([u.pattern_phases[k], u.outputs[k], u.commands[k]]);
            }
        }
        if let Some((robot, joints)) = &self.robot {
            for unit in joints {
                for &joint in unit {
                    let state = world.get::<JointState>(joint).copied().unwrap_or_default();
                    row.extend([state.angle, state.velocity, state.torque]);
                    if let Some(drive) = world.get::<SeriesElasticDrive>(joint) {
                        row.push(drive.angle);
                    }
                }
            }
            let metrics = world.get::<RobotMetrics>(*robot);
            let (com, heading) = metrics.map_or(([f64::NAN; 3], f64::NAN), |m| (m.com, m.heading));
            row.extend([com[0], com[1], com[2], heading]);
        }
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
