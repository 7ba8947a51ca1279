//! Sampling the world into columns and sending them to the recording.
//!
//! Each sample (the [`Sampler`] at the plugin's rate, on the `sim_time`
//! timeline) appends one value per series to in-memory columns; every
//! `flush_every` samples the columns go out as one chunk per entity path
//! (`send_columns`), so the per-step cost is a few pushes, not a log call
//! per scalar. Static data — link boxes, the ground, the view's up axis,
//! series names, the blueprint — is logged once, when a network is first seen.

use std::collections::HashMap;

use bevy_ecs::prelude::*;
use rerun::{EntityPath, RecordingStream, TimeColumn};
use serpens_cpg::prelude::*;
use serpens_feedback::{BodySensors, FeedbackController, FeedbackState, PhaseFeedback, PhaseFeedbackState};
use serpens_physics::{JointState, LinkPose, Robot, RobotMetrics};

use crate::graph::NetworkGraph;
use crate::paths;
use crate::recording::{FinishedRecording, Recording, TelemetryError};

/// The timeline every sample is on (seconds of simulated time).
pub const TIMELINE: &str = "sim_time";

/// Columns are sent every this many simulated seconds by default (at 30×
/// real time, about every 150 ms of wall time: still live in the viewer).
/// Each chunk costs tens of microseconds whatever its length, and about 1 kB
/// of the file writer's memory for the footer's manifest until the recording
/// ends, so fewer, longer chunks keep both small.
pub const FLUSH_SECONDS: f64 = 5.0;

/// COM trail: at most this many points (the most recent), so that a long
/// run's trail costs the same per batch as a short one's.
const TRAIL_POINTS: usize = 2000;

/// COM trail: one point every this many samples.
const TRAIL_STRIDE: usize = 5;

/// The filter that finds network roots.
type NetworkRoots = (With<CpgNetwork>, With<NetworkLayout>);

/// The recording and the columns not yet sent.
#[derive(Resource)]
pub struct Telemetry {
    recording: Recording,
    sampler: Sampler,
    flush_every: usize,
    blueprint_sent: bool,
    send_blueprint: bool,
    sample_hz: f64,
    contacts: bool,
    networks: Vec<NetworkRecorder>,
    /// The ground grid's extent so far: `[x0, y0, x1, y1]` (m).
    ground: Option<[f32; 4]>,
    /// Whether the ground is the flat plane (drawn as the grid; else the terrain's surface is drawn).
    flat_ground: bool,
    /// Scheduled transitions: entity → its description.
    running: HashMap<Entity, TransitionLabel>,
    error: Option<TelemetryError>,
    samples: u64,
    /// Cached queries (made on first use): no per-step query building.
    roots: Option<QueryState<Entity, NetworkRoots>>,
    scheduled: Option<QueryState<(Entity, &'static ParameterTransition)>>,
}

/// What a transition moves, for its log line.
#[derive(Clone, Debug, PartialEq)]
struct TransitionLabel {
    prefix: Vec<String>,
    unit: String,
    neuron: String,
    parameter: String,
    to: f64,
    /// Nominal duration `D` (0 for a step).
    duration: f64,
    /// Nominal start `t1` (s).
    start: f64,
}

/// Where a scalar series reads its value.
#[derive(Clone, Copy, Debug)]
enum Source {
    Phase(Entity),
    PhaseSine(Entity),
    Output(Entity),
    Command(Entity),
    JointAngle(Entity),
    JointTorque(Entity),
    MotorAngle(Entity),
    HeadingDegrees(Entity),
    Energy(Entity),
    MeanHeadingDegrees(Entity),
    CourseDegrees(Entity),
    FeedbackErrorDegrees(Entity),
    FeedbackCorrection(Entity),
    PhaseFeedbackInput(Entity),
}

impl Source {
    /// The value now; NaN if the entity or its component is gone.
    fn read(self, world: &World) -> f64 {
        match self {
            Source::Phase(e) => world.get::<Phase>(e).map(|p| p.0),
            Source::PhaseSine(e) => world.get::<Phase>(e).map(|p| p.0.sin()),
            Source::Output(e) => world.get::<MotoneuronState>(e).map(|s| s.y),
            Source::Command(e) => world.get::<MotorCommand>(e).map(|c| c.position),
            Source::JointAngle(e) => world.get::<JointState>(e).map(|s| s.angle),
            Source::JointTorque(e) => world.get::<JointState>(e).map(|s| s.torque),
            Source::MotorAngle(e) => world.get::<serpens_physics::SeriesElasticDrive>(e).map(|d| d.angle),
            Source::HeadingDegrees(e) => world.get::<RobotMetrics>(e).map(|m| m.heading.to_degrees()),
            Source::Energy(e) => world.get::<RobotMetrics>(e).map(|m| m.energy),
            Source::MeanHeadingDegrees(e) => world.get::<BodySensors>(e).map(|s| s.mean_heading.to_degrees()),
            Source::CourseDegrees(e) => world.get::<BodySensors>(e).map(|s| s.course.to_degrees()),
            Source::FeedbackErrorDegrees(e) => world.get::<FeedbackState>(e).map(|s| s.error.to_degrees()),
            Source::FeedbackCorrection(e) => world.get::<FeedbackState>(e).map(|s| s.correction),
            Source::PhaseFeedbackInput(e) => world.get::<PhaseFeedbackState>(e).map(|s| s.input),
        }
        .unwrap_or(f64::NAN)
    }
}

/// One scalar entity path and its unsent values.
pub(crate) struct Series {
    pub(crate) path: EntityPath,
    source: Source,
    values: Vec<f64>,
}

/// One link's pose column.
struct LinkSeries {
    path: EntityPath,
    entity: Entity,
    translations: Vec<[f32; 3]>,
    rotations: Vec<rerun::Quaternion>,
}

/// The robot a network drives: links, COM and its speed.
struct RobotRecorder {
    entity: Entity,
    links: Vec<LinkSeries>,
    com_path: EntityPath,
    com: Vec<[f32; 3]>,
    trail: std::collections::VecDeque<[f32; 3]>,
    speed_path: EntityPath,
    speed: Vec<f64>,
    last_com: Option<(f64, [f64; 3])>,
    contacts: Option<ContactSeries>,
}

/// The contacts of a robot's links: per sample, a point and a force each.
struct ContactSeries {
    path: EntityPath,
    origins: Vec<[f32; 3]>,
    forces: Vec<[f32; 3]>,
    /// Contacts per sample.
    counts: Vec<usize>,
}

/// Contact force arrows: metres per newton.
const FORCE_SCALE: f32 = 0.02;

impl ContactSeries {
    /// Append the contacts of the colliders `links` now: each point that
    /// presses on the link, at its world position, with the force on the
    /// link there (`n·λ/dt`, `n` pushing the link away).
    fn sample(&mut self, world: &World, links: &[LinkSeries], dt: f64) {
        let Some(physics) = world.get_resource::<serpens_physics::Physics>() else {
            self.counts.push(0);
            return;
        };
        let before = self.origins.len();
        for link in links {
            let Some(collider) = world.get::<serpens_physics::Link>(link.entity).map(|l| l.collider) else {
                continue;
            };
            for contact in serpens_physics::pressing_contacts(physics, collider) {
                let (p, f) = (contact.point, contact.normal * (contact.impulse / dt as f32 * FORCE_SCALE));
                self.origins.push([p.x, p.y, p.z]);
                self.forces.push([f.x, f.y, f.z]);
            }
        }
        self.counts.push(self.origins.len() - before);
    }
}

/// Everything recorded of one network.
pub(crate) struct NetworkRecorder {
    root: Entity,
    pub(crate) prefix: Vec<String>,
    /// Its units' names, in layout order, and their joint counts.
    pub(crate) units: Vec<String>,
    joint_counts: Vec<usize>,
    /// Neuron or motoneuron → (unit name, its name for log lines).
    names: HashMap<Entity, (String, String)>,
    times: Vec<f64>,
    pub(crate) scalars: Vec<Series>,
    /// Per unit: the transition window series and its unsent values
    /// ([`WINDOW_LEVEL`] while a transition acts on the unit, else NaN: no line).
    windows: Vec<(EntityPath, Vec<f64>)>,
    /// The network as a graph (none beyond [`MAX_GRAPH_NEURONS`]).
    pub(crate) graph: Option<NetworkGraph>,
    robot: Option<RobotRecorder>,
}

/// `s ∈ [0, 1]` along dark blue → teal → yellow (a viridis-like ramp).
pub(crate) fn ramp(s: f64) -> rerun::Color {
    const STOPS: [[f64; 3]; 3] = [[45.0, 50.0, 140.0], [30.0, 160.0, 140.0], [245.0, 215.0, 50.0]];
    let s = s.clamp(0.0, 1.0) * 2.0;
    let (i, f) = if s >= 2.0 { (1, 1.0) } else { (s as usize, s.fract()) };
    let mix = |c: usize| (STOPS[i][c] + f * (STOPS[i + 1][c] - STOPS[i][c])).round() as u8;
    rerun::Color::from_rgb(mix(0), mix(1), mix(2))
}

/// Networks with more neurons than this are not drawn as a graph (a viewer
/// lays out a few thousand nodes; beyond, the graph is unreadable anyway).
pub const MAX_GRAPH_NEURONS: usize = 2000;

/// Where the transition window bar is drawn (just above `ψ = 1`).
const WINDOW_LEVEL: f64 = 1.15;

impl Telemetry {
    /// Record to `recording`, sampling `sample_hz` times per simulated second,
    /// sending every `flush_seconds` simulated seconds.
    pub fn new(recording: Recording, sample_hz: f64, flush_seconds: f64) -> Self {
        Self {
            recording,
            sampler: Sampler::new(sample_hz),
            flush_every: ((sample_hz * flush_seconds).round() as usize).clamp(1, 100_000),
            blueprint_sent: false,
            send_blueprint: true,
            sample_hz,
            contacts: false,
            networks: Vec::new(),
            ground: None,
            flat_ground: true,
            running: HashMap::new(),
            error: None,
            samples: 0,
            roots: None,
            scheduled: None,
        }
    }

    /// Whether to record contact points and forces (see [`crate::TelemetryPlugin::with_contacts`]).
    pub fn with_contacts(mut self, contacts: bool) -> Self {
        self.contacts = contacts;
        self
    }

    /// Whether to send the default blueprint (3D view beside the time series).
    pub fn with_blueprint(mut self, send: bool) -> Self {
        self.send_blueprint = send;
        self
    }

    /// The recording (its file, its viewer, its warnings).
    pub fn recording_mut(&mut self) -> &mut Recording {
        &mut self.recording
    }

    /// Samples taken so far.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// The first error sending the recording hit, if any (the run goes on).
    pub fn error(&self) -> Option<&TelemetryError> {
        self.error.as_ref()
    }

    fn note<E: std::fmt::Display>(&mut self, result: Result<(), E>) {
        if let Err(e) = result
            && self.error.is_none()
        {
            self.error = Some(TelemetryError(format!("telemetry: {e}")));
        }
    }

    /// Send every buffered column now.
    pub fn flush(&mut self) {
        let stream = self.recording.stream().clone();
        let mut results = Vec::new();
        for network in &mut self.networks {
            results.push(network.flush(&stream));
        }
        for r in results {
            self.note(r);
        }
    }

    /// Log the transitions whose nominal start `t1` or end `t1 + D` falls in
    /// the step ending at `t` (the sigmoid moves its parameter, by less than
    /// 1e-15 of the change, somewhat before and after: the scene's times are
    /// the ones a reader looks for).
    fn log_transitions(&mut self, world: &mut World, t: f64, dt: f64) {
        let query = self.scheduled.get_or_insert_with(|| world.query::<(Entity, &ParameterTransition)>());
        for (entity, transition) in query.iter(world) {
            if self.running.contains_key(&entity) {
                continue;
            }
            let Some(network) = self.networks.iter().find(|n| n.names.contains_key(&transition.target))
            else {
                continue;
            };
            let (unit, neuron) = network.names[&transition.target].clone();
            let tr = &transition.transition;
            let instant = matches!(tr.shape, serpens_model::transition::TransitionShape::Step);
            let label = TransitionLabel {
                prefix: network.prefix.clone(),
                unit,
                neuron,
                parameter: parameter_name(transition.parameter, &network.names),
                to: tr.to,
                duration: if instant { 0.0 } else { tr.duration },
                start: tr.start,
            };
            self.running.insert(entity, label);
        }
        let crossed = |instant: f64| t - dt < instant - 1e-9 * dt && instant <= t + 1e-9 * dt;
        if !self.running.values().any(|l| crossed(l.start) || crossed(l.start + l.duration)) {
            return;
        }
        let started: Vec<&TransitionLabel> = self.running.values().filter(|l| crossed(l.start)).collect();
        let ended: Vec<&TransitionLabel> =
            self.running.values().filter(|l| crossed(l.start + l.duration)).collect();
        let lines: Vec<(Vec<String>, String, rerun::TextLogLevel)> = group_lines(&started, "starts")
            .into_iter()
            .map(|(p, l)| (p, l, rerun::TextLogLevel::INFO.into()))
            .chain(
                group_lines(&ended, "ends")
                    .into_iter()
                    .map(|(p, l)| (p, l, rerun::TextLogLevel::INFO.into())),
            )
            .collect();
        if lines.is_empty() {
            return;
        }
        let stream = self.recording.stream().clone();
        stream.set_duration_secs(TIMELINE, t);
        for (prefix, line, level) in lines {
            let r = stream.log(paths::transitions(&prefix), &rerun::TextLog::new(line).with_level(level));
            self.note(r);
        }
    }
}

impl Drop for Telemetry {
    /// Columns still buffered when the world goes away are sent, not lost.
    fn drop(&mut self) {
        self.flush();
    }
}

/// `"amplitude"`, `"coupling weight from pgl.yaw.2"`, …
fn parameter_name(parameter: NeuronParameter, names: &HashMap<Entity, (String, String)>) -> String {
    let source = |e: &Entity| names.get(e).map_or_else(|| format!("{e}"), |(_, n)| n.clone());
    match parameter {
        NeuronParameter::Frequency => "frequency".into(),
        NeuronParameter::CouplingWeight { source: s } => format!("coupling weight from {}", source(&s)),
        NeuronParameter::CouplingPhaseBias { source: s } => format!("phase bias from {}", source(&s)),
        NeuronParameter::Amplitude => "amplitude".into(),
        NeuronParameter::Offset => "offset".into(),
        NeuronParameter::TimeConstant => "time constant".into(),
        NeuronParameter::Gain => "gain".into(),
        NeuronParameter::HarmonicSin { order } => format!("harmonic {order} sine coefficient"),
        NeuronParameter::HarmonicCos { order } => format!("harmonic {order} cosine coefficient"),
        NeuronParameter::MaskSteepness => "mask steepness".into(),
        NeuronParameter::MaskMidpoint => "mask midpoint".into(),
    }
}

/// One line per (unit, parameter, target, duration): the neurons it moves
/// counted, not listed one by one.
fn group_lines(labels: &[&TransitionLabel], verb: &str) -> Vec<(Vec<String>, String)> {
    let mut groups: Vec<(&TransitionLabel, Vec<&str>)> = Vec::new();
    for l in labels {
        let same = |g: &&TransitionLabel| {
            g.prefix == l.prefix
                && g.unit == l.unit
                && g.parameter == l.parameter
                && g.to.to_bits() == l.to.to_bits()
                && g.duration.to_bits() == l.duration.to_bits()
        };
        match groups.iter_mut().find(|(g, _)| same(g)) {
            Some((_, neurons)) => neurons.push(&l.neuron),
            None => groups.push((l, vec![&l.neuron])),
        }
    }
    let mut lines: Vec<(Vec<String>, String)> = groups
        .into_iter()
        .map(|(l, mut neurons)| {
            neurons.sort_unstable();
            let who = match neurons.as_slice() {
                [one] => one.to_string(),
                many => format!(
                    "{} neurons of unit {} ({} … {})",
                    many.len(),
                    l.unit,
                    many[0],
                    many[many.len() - 1]
                ),
            };
            (
                l.prefix.clone(),
                format!("transition {verb}: {} of {who} → {} over {} s", l.parameter, l.to, l.duration),
            )
        })
        .collect();
    lines.sort();
    lines
}

impl NetworkRecorder {
    /// Series for the network at `root` (and the robot it drives, if any).
    fn new(
        world: &mut World,
        root: Entity,
        prefix: Vec<String>,
        sample_hz: f64,
        contacts: bool,
    ) -> Option<Self> {
        let layout = world.get::<NetworkLayout>(root)?.clone();
        let neurons: usize = layout.units.iter().map(|u| 1 + 2 * u.pattern.len()).sum();
        let graph =
            (neurons <= MAX_GRAPH_NEURONS).then(|| NetworkGraph::new(world, &layout, &prefix, sample_hz));
        let units: Vec<String> = layout.units.iter().map(|u| u.name.clone()).collect();
        let joint_counts = layout.units.iter().map(|u| u.pattern.len()).collect();
        let windows = units.iter().map(|u| (paths::transition_window(&prefix, u), vec![])).collect();
        let mut names = HashMap::new();
        let mut scalars = Vec::new();
        let mut series =
            |path: EntityPath, source: Source| scalars.push(Series { path, source, values: vec![] });
        for u in &layout.units {
            names.insert(u.rhythm, (u.name.clone(), format!("rgl.{}", u.name)));
            series(paths::rgl_theta(&prefix, &u.name), Source::Phase(u.rhythm));
            series(paths::rgl_output(&prefix, &u.name), Source::PhaseSine(u.rhythm));
        }
        for u in &layout.units {
            for (k, (&p, &m)) in u.pattern.iter().zip(&u.motoneurons).enumerate() {
                names.insert(p, (u.name.clone(), format!("pgl.{}.{k}", u.name)));
                names.insert(m, (u.name.clone(), format!("mnl.{}.{k}", u.name)));
                series(paths::pgl_output(&prefix, &u.name, k), Source::PhaseSine(p));
                series(paths::mnl_y(&prefix, &u.name, k), Source::Output(m));
                series(paths::command(&prefix, &u.name, k), Source::Command(m));
            }
        }
        let mut robots = world.query::<(Entity, &Robot)>();
        let robot = robots.iter(world).find(|(_, r)| r.network == root).map(|(e, r)| (e, r.clone()));
        let robot = robot.map(|(entity, robot)| {
            for u in &layout.units {
                for (k, &m) in u.motoneurons.iter().enumerate() {
                    let Some(joint) = world.get::<serpens_physics::Actuates>(m).map(|a| a.0) else {
                        continue;
                    };
                    series(paths::joint_angle(&prefix, &u.name, k), Source::JointAngle(joint));
                    series(paths::joint_torque(&prefix, &u.name, k), Source::JointTorque(joint));
                    if world.get::<serpens_physics::SeriesElasticDrive>(joint).is_some() {
                        series(paths::joint_motor(&prefix, &u.name, k), Source::MotorAngle(joint));
                    }
                }
            }
            series(paths::metric(&prefix, "heading"), Source::HeadingDegrees(entity));
            series(paths::metric(&prefix, "energy"), Source::Energy(entity));
            if world.get::<BodySensors>(entity).is_some() {
                series(paths::sensor(&prefix, "mean_heading"), Source::MeanHeadingDegrees(entity));
                series(paths::sensor(&prefix, "course"), Source::CourseDegrees(entity));
            }
            RobotRecorder {
                entity,
                links: robot
                    .links
                    .iter()
                    .enumerate()
                    .map(|(i, &e)| LinkSeries {
                        path: paths::link(&prefix, i),
                        entity: e,
                        translations: vec![],
                        rotations: vec![],
                    })
                    .collect(),
                com_path: paths::com(&prefix),
                com: vec![],
                trail: Default::default(),
                speed_path: paths::metric(&prefix, "speed"),
                speed: vec![],
                last_com: None,
                contacts: contacts.then(|| ContactSeries {
                    path: paths::contacts(&prefix),
                    origins: vec![],
                    forces: vec![],
                    counts: vec![],
                }),
            }
        });
        let mut controllers = world.query::<(Entity, &FeedbackController, &InNetwork)>();
        for (entity, controller, _) in controllers.iter(world).filter(|(_, _, n)| n.0 == root) {
            let name = &controller.spec.name;
            scalars.push(Series {
                path: paths::feedback(&prefix, name, "error"),
                source: Source::FeedbackErrorDegrees(entity),
                values: vec![],
            });
            scalars.push(Series {
                path: paths::feedback(&prefix, name, "correction"),
                source: Source::FeedbackCorrection(entity),
                values: vec![],
            });
        }
        let mut phase = world.query::<(Entity, &PhaseFeedback, &InNetwork)>();
        for (entity, feedback, _) in phase.iter(world).filter(|(_, _, n)| n.0 == root) {
            let (u, k) = feedback.joint;
            let Some(unit) = layout.units.get(u) else { continue };
            scalars.push(Series {
                path: paths::phase_feedback_input(&prefix, &feedback.name, &unit.name, k),
                source: Source::PhaseFeedbackInput(entity),
                values: vec![],
            });
        }
        Some(Self { root, prefix, units, joint_counts, names, times: vec![], scalars, windows, graph, robot })
    }

    /// Static data: series names and colours, link boxes, COM style, the graph.
    fn log_static(&self, world: &World, stream: &RecordingStream) -> rerun::RecordingStreamResult<()> {
        for s in &self.scalars {
            let parts: Vec<&str> = s.path.iter().map(|p| p.unescaped_str()).collect();
            let mut style = rerun::SeriesLines::new().with_names([parts.join(" ")]);
            // A unit's joints, head to tail, dark to light: readable without a legend.
            if let Some(shade) = self.joint_shade(&parts) {
                style = style.with_colors([shade]);
            }
            stream.log_static(s.path.clone(), &style)?;
        }
        for (path, _) in &self.windows {
            stream.log_static(
                path.clone(),
                &rerun::SeriesLines::new()
                    .with_names(["transition"])
                    .with_colors([rerun::Color::from_rgb(255, 140, 0)])
                    .with_widths([6.0]),
            )?;
        }
        if let Some(graph) = &self.graph {
            graph.log_static(stream)?;
        }
        if let Some(robot) = &self.robot {
            let speed = self.prefix.first().map_or_else(String::new, |p| format!("{p} ")) + "COM speed (m/s)";
            stream.log_static(robot.speed_path.clone(), &rerun::SeriesLines::new().with_names([speed]))?;
            if let Some(contacts) = &robot.contacts {
                stream.log_static(
                    contacts.path.clone(),
                    &rerun::Arrows3D::update_fields()
                        .with_colors([rerun::Color::from_rgb(230, 60, 60)])
                        .with_radii([0.002]),
                )?;
            }
            stream.log_static(
                robot.com_path.clone(),
                &rerun::Points3D::update_fields()
                    .with_radii([0.02])
                    .with_colors([rerun::Color::from_rgb(240, 200, 60)]),
            )?;
            if let Some(r) = world.get::<Robot>(robot.entity) {
                let l = &r.body.link;
                let half = [l.length as f32 / 2.0, l.width as f32 / 2.0, l.height as f32 / 2.0];
                for (i, link) in robot.links.iter().enumerate() {
                    let shade = if i == 0 { [230, 120, 40] } else { [70, 140, 200] };
                    let mut boxes = rerun::Boxes3D::from_half_sizes([half])
                        .with_colors([rerun::Color::from_rgb(shade[0], shade[1], shade[2])])
                        .with_fill_mode(rerun::FillMode::Solid);
                    if i == 0 {
                        boxes = boxes.with_labels([format!(
                            "head{}",
                            self.prefix.first().map_or(String::new(), |n| format!(" ({n})"))
                        )]);
                    }
                    stream.log_static(link.path.clone(), &boxes)?;
                }
            }
        }
        Ok(())
    }

    /// What the 3D eye follows: the robot's links.
    pub(crate) fn tracked_entity(&self) -> Option<EntityPath> {
        self.robot.as_ref().map(|_| paths::path::<&str>(&self.prefix, &["robot", "links"]))
    }

    /// Where the tracked link is now.
    fn tracked_position(&self, world: &World) -> Option<[f32; 3]> {
        let links = &self.robot.as_ref()?.links;
        let pose = world.get::<LinkPose>(links.get(links.len() / 2)?.entity)?;
        Some(pose.translation.map(|x| x as f32))
    }

    /// Whether it drives a robot.
    pub(crate) fn has_robot(&self) -> bool {
        self.robot.is_some()
    }

    /// Whether it has feedback series.
    pub(crate) fn has_feedback(&self) -> bool {
        self.scalars.iter().any(|s| s.path.iter().any(|p| p.unescaped_str() == "feedback"))
    }

    /// The ground-plane box `[x0, y0, x1, y1]` of its robot's links now.
    fn footprint(&self, world: &World) -> Option<[f32; 4]> {
        let robot = self.robot.as_ref()?;
        robot.links.iter().filter_map(|l| world.get::<LinkPose>(l.entity)).fold(None, |b, p| {
            let (x, y) = (p.translation[0] as f32, p.translation[1] as f32);
            if !(x.is_finite() && y.is_finite()) {
                return b;
            }
            let [x0, y0, x1, y1] = b.unwrap_or([x, y, x, y]);
            Some([x0.min(x), y0.min(y), x1.max(x), y1.max(y)])
        })
    }

    /// The colour of a per-joint series (`…/pgl|mnl|out|joints/U/k/…`): along
    /// a ramp from dark blue (the unit's first joint) to yellow (its last).
    fn joint_shade(&self, parts: &[&str]) -> Option<rerun::Color> {
        let at = parts.iter().position(|p| matches!(*p, "pgl" | "mnl" | "out" | "joints"))?;
        let unit = self.units.iter().position(|u| Some(&u.as_str()) == parts.get(at + 1))?;
        let k: usize = parts.get(at + 2)?.parse().ok()?;
        let last = self.joint_counts[unit].saturating_sub(1).max(1);
        Some(ramp(k as f64 / last as f64))
    }

    /// Append one sample at `t`; `acting` lists `(network prefix, unit)` of
    /// the transitions that act now.
    fn sample(&mut self, world: &World, t: f64, acting: &[(&[String], &str)]) {
        self.times.push(t);
        for s in &mut self.scalars {
            s.values.push(s.source.read(world));
        }
        for (unit, (_, values)) in self.units.iter().zip(&mut self.windows) {
            let on = acting.iter().any(|(p, u)| *p == self.prefix.as_slice() && u == unit);
            values.push(if on { WINDOW_LEVEL } else { f64::NAN });
        }
        if let Some(graph) = &mut self.graph {
            graph.sample(world, t);
        }
        let Some(robot) = &mut self.robot else { return };
        for link in &mut robot.links {
            let pose = world.get::<LinkPose>(link.entity).copied().unwrap_or_default();
            link.translations.push(pose.translation.map(|x| x as f32));
            link.rotations.push(rerun::Quaternion::from_xyzw(pose.rotation.map(|x| x as f32)));
        }
        let com = world.get::<RobotMetrics>(robot.entity).map_or([f64::NAN; 3], |m| m.com);
        let speed = robot.last_com.map_or(0.0, |(t0, c0)| {
            let dt = t - t0;
            if dt > 0.0 { (com[0] - c0[0]).hypot(com[1] - c0[1]) / dt } else { 0.0 }
        });
        robot.last_com = Some((t, com));
        robot.speed.push(speed);
        let point = com.map(|x| x as f32);
        robot.com.push(point);
        if (self.times.len() - 1).is_multiple_of(TRAIL_STRIDE) {
            if robot.trail.len() == TRAIL_POINTS {
                robot.trail.pop_front();
            }
            robot.trail.push_back(point);
        }
        if let Some(contacts) = &mut robot.contacts {
            let dt = world.get_resource::<SimClock>().map_or(1.0, |c| c.dt());
            contacts.sample(world, &robot.links, dt);
        }
    }

    /// Send the buffered columns as one chunk per path.
    fn flush(&mut self, stream: &RecordingStream) -> rerun::RecordingStreamResult<()> {
        if self.times.is_empty() {
            return Ok(());
        }
        let times = std::mem::take(&mut self.times);
        let time = || TimeColumn::new_duration_secs(TIMELINE, times.iter().copied());
        let columns = self.scalars.iter_mut().map(|s| (&s.path, &mut s.values));
        for (path, values) in columns.chain(self.windows.iter_mut().map(|(p, v)| (&*p, v))) {
            let values = std::mem::take(values);
            stream.send_columns(
                path.clone(),
                [time()],
                rerun::Scalars::new(values).columns_of_unit_batches()?,
            )?;
        }
        if let Some(graph) = &mut self.graph {
            graph.flush(stream)?;
        }
        let Some(robot) = &mut self.robot else { return Ok(()) };
        for link in &mut robot.links {
            let translations = std::mem::take(&mut link.translations);
            let rotations = std::mem::take(&mut link.rotations);
            stream.send_columns(
                link.path.clone(),
                [time()],
                rerun::Transform3D::update_fields()
                    .with_many_translation(translations)
                    .with_many_quaternion(rotations)
                    .columns_of_unit_batches()?,
            )?;
        }
        let com = std::mem::take(&mut robot.com);
        stream.send_columns(
            robot.com_path.clone(),
            [time()],
            rerun::Points3D::new(com).columns_of_unit_batches()?,
        )?;
        stream.send_columns(
            robot.speed_path.clone(),
            [time()],
            rerun::Scalars::new(std::mem::take(&mut robot.speed)).columns_of_unit_batches()?,
        )?;
        if let Some(contacts) = &mut robot.contacts {
            let counts = std::mem::take(&mut contacts.counts);
            stream.send_columns(
                contacts.path.clone(),
                [time()],
                rerun::Arrows3D::from_vectors(std::mem::take(&mut contacts.forces))
                    .with_origins(std::mem::take(&mut contacts.origins))
                    .columns(counts)?,
            )?;
        }
        // The trail so far, as of the last sample of this batch.
        if let Some(&last) = times.last() {
            stream.set_duration_secs(TIMELINE, last);
            stream.log(
                robot.com_path.clone(),
                &rerun::LineStrips3D::new([robot.trail.iter().copied().collect::<Vec<_>>()]),
            )?;
        }
        Ok(())
    }
}

/// How far the ground grid reaches beyond the robots (m).
const GROUND_MARGIN: f32 = 1.0;

/// The ground `[x0, y0, x1, y1]`: a dark plane just below `z = 0` and a grid
/// on it, 0.1 m apart (0.5 m on grounds wider than 6 m), a line every metre brighter.
fn log_ground(stream: &RecordingStream, [x0, y0, x1, y1]: [f32; 4]) -> rerun::RecordingStreamResult<()> {
    let spacing: f32 = if (x1 - x0).max(y1 - y0) > 6.0 { 0.5 } else { 0.1 };
    let mut fine = Vec::new();
    let mut metres = Vec::new();
    let mut line = |k: i64, strip: [[f32; 3]; 2]| {
        if k % (1.0 / spacing).round() as i64 == 0 { metres.push(strip) } else { fine.push(strip) }
    };
    let (i0, i1) = ((x0 / spacing).round() as i64, (x1 / spacing).round() as i64);
    for i in i0..=i1 {
        let x = i as f32 * spacing;
        line(i, [[x, y0, 0.0], [x, y1, 0.0]]);
    }
    let (j0, j1) = ((y0 / spacing).round() as i64, (y1 / spacing).round() as i64);
    for j in j0..=j1 {
        let y = j as f32 * spacing;
        line(j, [[x0, y, 0.0], [x1, y, 0.0]]);
    }
    let ground = paths::ground();
    stream.log(
        ground.clone(),
        &rerun::Boxes3D::from_centers_and_half_sizes(
            [[(x0 + x1) / 2.0, (y0 + y1) / 2.0, -0.003]],
            [[(x1 - x0) / 2.0, (y1 - y0) / 2.0, 0.002]],
        )
        .with_colors([rerun::Color::from_rgb(70, 72, 76)])
        .with_fill_mode(rerun::FillMode::Solid),
    )?;
    let lines = [("grid", fine, [105, 108, 114], 0.0015), ("metres", metres, [160, 165, 172], 0.003)];
    for (name, strips, [r, g, b], radius) in lines {
        stream.log(
            ground.join(&EntityPath::from_single_string(name)),
            &rerun::LineStrips3D::new(strips)
                .with_colors([rerun::Color::from_rgb(r, g, b)])
                .with_radii([radius]),
        )?;
    }
    Ok(())
}

/// Sample every network into the columns (when the sampler says so), log
/// transition starts and ends, and send full columns. Runs in
/// [`crate::TelemetrySet::Record`]; call it once before the first step to
/// record `t = 0` as well.
pub fn record_telemetry(world: &mut World) {
    if world.contains_resource::<Telemetry>() {
        world.resource_scope(|world, mut telemetry: Mut<Telemetry>| telemetry.record(world));
    }
}

impl Telemetry {
    /// One step's work (see [`record_telemetry`]).
    fn record(&mut self, world: &mut World) {
        let (t, dt) = world.get_resource::<SimClock>().map_or((0.0, 1.0), |c| (c.time(), c.dt()));
        let sample = self.sampler.take(t, dt);
        if sample || self.networks.is_empty() {
            self.discover_networks(world);
        }
        self.log_transitions(world, t, dt);
        if !sample {
            return;
        }
        // Transitions that are gone (over, superseded, despawned) are forgotten.
        self.running.retain(|&e, _| world.get_entity(e).is_ok());
        self.samples += 1;
        // A step (D = 0) shows for one sample interval.
        let shortest = 1.0 / self.sample_hz;
        let acting: Vec<(&[String], &str)> = self
            .running
            .values()
            .filter(|l| l.start <= t && t < l.start + l.duration.max(shortest))
            .map(|l| (l.prefix.as_slice(), l.unit.as_str()))
            .collect();
        let mut full = false;
        for n in &mut self.networks {
            n.sample(world, t, &acting);
            full |= n.times.len() >= self.flush_every;
        }
        self.update_ground(world, t);
        if full {
            self.flush();
        }
    }

    /// Start recording networks spawned since the last look; forget despawned ones.
    fn discover_networks(&mut self, world: &mut World) {
        let query = self.roots.get_or_insert_with(|| world.query_filtered());
        let roots: Vec<Entity> = query.iter(world).collect();
        self.networks.retain(|n| roots.contains(&n.root));
        let several = roots.len() > 1;
        let stream = self.recording.stream().clone();
        let mut added = false;
        for root in roots {
            if self.networks.iter().any(|n| n.root == root) {
                continue;
            }
            let prefix = if several {
                vec![world.get::<CpgNetwork>(root).map_or_else(|| format!("{root}"), |n| n.name.clone())]
            } else {
                vec![]
            };
            let Some(recorder) = NetworkRecorder::new(world, root, prefix, self.sample_hz, self.contacts)
            else {
                continue;
            };
            let r = recorder.log_static(world, &stream);
            self.note(r);
            self.networks.push(recorder);
            added = true;
        }
        if added && !self.blueprint_sent {
            let send_blueprint = self.send_blueprint;
            let start = self.networks.iter().find_map(|n| n.tracked_position(world));
            let terrain = world.get_resource::<serpens_physics::Physics>().map(|p| p.terrain().clone());
            let flat_ground = &mut self.flat_ground;
            let r = (|| -> rerun::RecordingStreamResult<()> {
                stream.log_static("/", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
                if let Some(terrain) = &terrain {
                    *flat_ground = crate::terrain::log_terrain(&stream, terrain)?;
                }
                if send_blueprint {
                    let layout = crate::layout::default_layout(&self.networks, start);
                    crate::blueprint::send(&stream, &layout, TIMELINE)?;
                }
                Ok(())
            })();
            self.note(r);
            self.blueprint_sent = true;
        }
    }

    /// Grow the ground grid when a robot comes within [`GROUND_MARGIN`] of its edge.
    fn update_ground(&mut self, world: &World, t: f64) {
        if !self.flat_ground {
            return;
        }
        let Some([x0, y0, x1, y1]) = self
            .networks
            .iter()
            .filter_map(|n| n.footprint(world))
            .reduce(|a, b| [a[0].min(b[0]), a[1].min(b[1]), a[2].max(b[2]), a[3].max(b[3])])
        else {
            return;
        };
        if let Some([g0, h0, g1, h1]) = self.ground
            && x0 >= g0 + GROUND_MARGIN / 2.0
            && y0 >= h0 + GROUND_MARGIN / 2.0
            && x1 <= g1 - GROUND_MARGIN / 2.0
            && y1 <= h1 - GROUND_MARGIN / 2.0
        {
            return;
        }
        let (down, up) = (|v: f32| (v / 0.5).floor() * 0.5, |v: f32| (v / 0.5).ceil() * 0.5);
        let old = self.ground.unwrap_or([f32::MAX, f32::MAX, f32::MIN, f32::MIN]);
        let grown = [
            down(x0 - GROUND_MARGIN).min(old[0]),
            down(y0 - GROUND_MARGIN).min(old[1]),
            up(x1 + GROUND_MARGIN).max(old[2]),
            up(y1 + GROUND_MARGIN).max(old[3]),
        ];
        self.ground = Some(grown);
        let stream = self.recording.stream().clone();
        stream.set_duration_secs(TIMELINE, t);
        let r = log_ground(&stream, grown);
        self.note(r);
    }
}

/// Send what is buffered, close the recording (footer, file moved into
/// place) and say what it left. Call at the end of a run.
pub fn finish_telemetry(world: &mut World) -> Result<FinishedRecording, TelemetryError> {
    let Some(mut telemetry) = world.remove_resource::<Telemetry>() else {
        return Ok(FinishedRecording::default());
    };
    telemetry.flush();
    let error = telemetry.error.take();
    let placeholder = Recording::from_stream(RecordingStream::disabled());
    let recording = std::mem::replace(&mut telemetry.recording, placeholder);
    drop(telemetry);
    let written = recording.finish()?;
    match error {
        Some(e) => Err(e),
        None => Ok(written),
    }
}
