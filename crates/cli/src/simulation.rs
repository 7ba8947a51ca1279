//! One scene running in its own world: the CPG plugin's schedule stepped at
//! the scene's `dt`, read out row by row for the CSV and the summary.

use bevy_ecs::prelude::*;
use serpens_cpg::CpgErrorKind;
use serpens_cpg::prelude::*;
use serpens_physics::{
    Actuates, JointState, MetricsSummary, Physics, PhysicsFault, PhysicsPlugin, Placement, RobotMetrics,
    SeriesElasticDrive,
};
use serpens_scene::Scene;
use serpens_telemetry::{FinishedRecording, Recording, Telemetry, TelemetryError, TelemetryPlugin};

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
    /// Spawn every robot's network (and, with `physics`, its body, its
    /// feedback controllers and its phase feedback) in a new world.
    pub fn new(scene: &Scene, physics: bool) -> Result<Self, String> {
        let mut world = World::new();
        let mut schedule = Schedule::default();
        let dt = scene.simulation().dt;
        CpgPlugin::new(dt).add_to(&mut world, &mut schedule);
        if physics {
            PhysicsPlugin::new(dt).add_to(&mut world, &mut schedule);
            serpens_feedback::FeedbackPlugin.add_to(&mut schedule);
            let mut p = world.resource_mut::<Physics>();
            p.robot_collisions = scene.simulation().robot_collisions;
            p.set_terrain(scene.terrain().clone());
        }
        let mut robots = Vec::new();
        for r in scene.robots() {
            let root = spawn_network(&mut world, &r.network).map_err(|e| e.to_string())?;
            let layout = world.get::<NetworkLayout>(root).cloned().unwrap_or_default();
            let robot = physics.then(|| {
                let placement = Placement { origin: r.origin, heading: r.heading };
                let robot = serpens_physics::spawn_robot_at(&mut world, root, &r.body, placement);
                if let Some(mut metrics) = world.get_mut::<RobotMetrics>(robot) {
                    metrics.course = scene.course();
                }
                let joints = layout
                    .units
                    .iter()
                    .map(|u| {
                        u.motoneurons.iter().filter_map(|&m| world.get::<Actuates>(m).map(|a| a.0)).collect()
                    })
                    .collect();
                (robot, joints)
            });
            if let Some((robot, _)) = &robot {
                serpens_feedback::spawn_feedback(&mut world, root, &r.network, *robot)
                    .map_err(|e| e.to_string())?;
            }
            robots.push(Member { name: r.name.clone(), root, layout, robot });
        }
        Ok(Self { world, schedule, robots })
    }

    /// Record telemetry to `recording` as `plugin` says (sample rate, batch
    /// length) from now on; the current instant is the first sample.
    pub fn record_to(&mut self, recording: Recording, plugin: TelemetryPlugin) {
        plugin.add_to(&mut self.world, &mut self.schedule, recording);
        serpens_telemetry::record_telemetry(&mut self.world);
    }

    /// Telemetry warnings not yet reported (a viewer that is missing or went away).
    pub fn telemetry_warnings(&mut self) -> Vec<String> {
        self.world
            .get_resource_mut::<Telemetry>()
            .map_or_else(Vec::new, |mut t| t.recording_mut().take_warnings())
    }

    /// Send the rest of the recording and close it: the `.rrd` written, if
    /// any, and warnings not reported yet.
    pub fn finish_recording(&mut self) -> Result<FinishedRecording, TelemetryError> {
        serpens_telemetry::finish_telemetry(&mut self.world)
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

    /// One step; the error says when and where the CPG stopped.
    pub fn step(&mut self) -> Result<(), String> {
        self.schedule.run(&mut self.world);
        // As bevy_app does after each update: drop the removal messages of
        // the step before last (retired transitions, a resource taken out by
        // `resource_scope`), which would otherwise pile up over a long run.
        self.world.clear_trackers();
        if let Some(e) = &self.world.resource::<CpgFault>().0 {
            return Err(self.describe_error(e));
        }
        match self.world.get_resource::<PhysicsFault>().and_then(|f| f.0.as_ref()) {
            Some(e) => {
                let robot = self.robots.iter().find(|m| m.robot.as_ref().is_some_and(|(r, _)| *r == e.robot));
                let which = match robot {
                    Some(m) if self.robots.len() > 1 => format!(" (robot `{}`)", m.name),
                    _ => String::new(),
                };
                Err(format!("physics stopped {e}{which}"))
            }
            None => Ok(()),
        }
    }

    /// Column names of the CSV: `t`, the CPG's, then with
    /// physics the joints' angle and torque (and a series-elastic joint's
    /// motor angle `joint.U.k.motor`), the COM and the heading. With
    /// several robots, each robot's columns in turn, prefixed `<robot>.`.
    pub fn columns(&self) -> Vec<String> {
        let several = self.robots.len() > 1;
        let mut cols = vec!["t".to_string()];
        for m in &self.robots {
            let prefix = if several { format!("{}.", m.name) } else { String::new() };
            cols.extend(m.columns(&self.world).into_iter().map(|c| format!("{prefix}{c}")));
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
    /// This robot's CSV columns, without `t` and without its prefix.
    fn columns(&self, world: &World) -> Vec<String> {
        let mut cols: Vec<String> =
            self.layout.units.iter().map(|u| format!("rgl.{}.theta", u.name)).collect();
        for u in &self.layout.units {
            for k in 0..u.pattern.len() {
                cols.extend([
                    format!("pgl.{}.{k}.theta", u.name),
                    format!("mnl.{}.{k}.y", u.name),
                    format!("out.{}.{k}", u.name),
                ]);
            }
        }
        if let Some((_, joints)) = &self.robot {
            for (u, unit) in self.layout.units.iter().zip(joints) {
                for (k, &joint) in unit.iter().enumerate() {
                    cols.extend([
                        format!("joint.{}.{k}.angle", u.name),
                        format!("joint.{}.{k}.torque", u.name),
                    ]);
                    if world.get::<SeriesElasticDrive>(joint).is_some() {
                        cols.push(format!("joint.{}.{k}.motor", u.name));
                    }
                }
            }
            cols.extend(["com.x", "com.y", "com.z", "heading"].map(String::from));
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
                    row.extend([state.angle, state.torque]);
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
