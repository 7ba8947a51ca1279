//! What is recorded of one network and its robot: scalar series (one entity
//! per layer and unit holding a value per joint, as Rerun recommends for
//! many series; metrics one each), link poses, the COM trail, contacts, the
//! network graph's colours, and the ground under the robots.

use std::collections::HashMap;
use std::sync::Arc;

use bevy_ecs::prelude::*;
use rerun::{EntityPath, RecordingStream, TimeColumn};
use serpens_cpg::prelude::*;
use serpens_feedback::{BodySensors, FeedbackController, FeedbackState, PhaseFeedback, PhaseFeedbackState};
use serpens_physics::{Controls, JointState, LinkPose, Robot, RobotLinks, RobotMetrics};

use crate::graph::NetworkGraph;
use crate::paths;

use crate::colour::ramp;
use crate::sender::{ColumnSend, TIMELINE, take_column};

/// COM trail: at most this many points (the most recent), so that a long
/// run's trail costs the same per batch as a short one's.
const TRAIL_POINTS: usize = 2000;

/// COM trail: one point every this many samples.
const TRAIL_STRIDE: usize = 5;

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

/// One entity of scalars: a value per source at every sample, each series
/// named (and, for a unit's joints, coloured head to tail) once, statically.
pub(crate) struct Series {
    pub(crate) path: EntityPath,
    sources: Vec<Source>,
    names: Vec<String>,
    /// Empty: the viewer's colours.
    colours: Vec<rerun::Color>,
    /// Unsent values, a row of `sources.len()` per sample.
    values: Vec<f64>,
}

impl Series {
    /// One series at `path`, named after its path's parts.
    fn single(path: EntityPath, source: Source) -> Self {
        let name = path.iter().map(|p| p.unescaped_str()).collect::<Vec<_>>().join(" ");
        Self { path, sources: vec![source], names: vec![name], colours: vec![], values: vec![] }
    }

    /// One series per joint of unit `unit` at `path`, named `U.k`, shaded
    /// along the unit from dark blue (its first joint) to yellow (its last
    /// of `joints`); `members` are `(k, source)`.
    fn joints(path: EntityPath, unit: &str, joints: usize, members: Vec<(usize, Source)>) -> Self {
        let last = joints.saturating_sub(1).max(1);
        Self {
            path,
            names: members.iter().map(|(k, _)| format!("{unit}.{k}")).collect(),
            colours: members.iter().map(|(k, _)| ramp(*k as f64 / last as f64)).collect(),
            sources: members.into_iter().map(|(_, s)| s).collect(),
            values: vec![],
        }
    }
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
    /// link there (`n·λ/dt`, `n` pushing the link away); and where water or
    /// mud acts on a link, their force at its centre.
    pub(crate) fn sample(&mut self, world: &World, links: &[LinkSeries], dt: f64) {
        let Some(physics) = world.get_resource::<serpens_physics::Physics>() else {
            self.counts.push(0);
            return;
        };
        let before = self.origins.len();
        for link in links {
            let Some(collider) = world.get::<serpens_physics::Link>(link.entity).map(|l| l.collider) else {
                continue;
            };
            serpens_physics::for_each_pressing_contact(physics, collider, |contact| {
                let (p, f) = (contact.point, contact.normal * (contact.impulse / dt as f32 * FORCE_SCALE));
                self.origins.push([p.x, p.y, p.z]);
                self.forces.push([f.x, f.y, f.z]);
            });
            // Water's or mud's force on the link, at its centre.
            let medium = world.get::<serpens_physics::MediumForce>(link.entity).map(|m| m.0.force);
            if let (Some(f), Some(pose)) = (medium, world.get::<serpens_physics::LinkPose>(link.entity))
                && f != [0.0; 3]
            {
                self.origins.push(pose.translation.map(|c| c as f32));
                self.forces.push(f.map(|c| c as f32 * FORCE_SCALE));
            }
        }
        self.counts.push(self.origins.len() - before);
    }
}

/// Everything recorded of one network.
pub(crate) struct NetworkRecorder {
    pub(crate) root: Entity,
    pub(crate) prefix: Vec<String>,
    /// Its units' names, in layout order.
    pub(crate) units: Vec<String>,
    /// Neuron or motoneuron → (unit name, its name for log lines).
    pub(crate) names: HashMap<Entity, (String, String)>,
    pub(crate) times: Vec<f64>,
    pub(crate) scalars: Vec<Series>,
    /// Per unit: the transition window series and its unsent values
    /// ([`WINDOW_LEVEL`] while a transition acts on the unit, else NaN: no line).
    windows: Vec<(EntityPath, Vec<f64>)>,
    /// The network as a graph (none beyond [`MAX_GRAPH_NEURONS`]).
    pub(crate) graph: Option<NetworkGraph>,
    robot: Option<RobotRecorder>,
}

/// lays out a few thousand nodes; beyond, the graph is unreadable anyway).
pub const MAX_GRAPH_NEURONS: usize = 2000;

const WINDOW_LEVEL: f64 = 1.15;

impl NetworkRecorder {
    /// Series for the network at `root` (and the robot it drives, if any).
    pub(crate) fn new(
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
        let windows = units.iter().map(|u| (paths::transition_window(&prefix, u), vec![])).collect();
        let mut names = HashMap::new();
        let rhythm = |path: EntityPath, source: fn(Entity) -> Source| Series {
            path,
            sources: layout.units.iter().map(|u| source(u.rhythm)).collect(),
            names: units.clone(),
            colours: vec![],
            values: vec![],
        };
        let mut scalars = vec![
            rhythm(paths::rgl_theta(&prefix), Source::Phase),
            rhythm(paths::rgl_output(&prefix), Source::PhaseSine),
        ];
        for u in &layout.units {
            names.insert(u.rhythm, (u.name.clone(), format!("rgl.{}", u.name)));
            for (k, (&p, &m)) in u.pattern.iter().zip(&u.motoneurons).enumerate() {
                names.insert(p, (u.name.clone(), format!("pgl.{}.{k}", u.name)));
                names.insert(m, (u.name.clone(), format!("mnl.{}.{k}", u.name)));
            }
            let joints = u.pattern.len();
            let per_joint = |source: &dyn Fn(usize) -> Source| (0..joints).map(|k| (k, source(k))).collect();
            scalars.extend([
                Series::joints(
                    paths::pgl_output(&prefix, &u.name),
                    &u.name,
                    joints,
                    per_joint(&|k| Source::PhaseSine(u.pattern[k])),
                ),
                Series::joints(
                    paths::mnl_y(&prefix, &u.name),
                    &u.name,
                    joints,
                    per_joint(&|k| Source::Output(u.motoneurons[k])),
                ),
                Series::joints(
                    paths::command(&prefix, &u.name),
                    &u.name,
                    joints,
                    per_joint(&|k| Source::Command(u.motoneurons[k])),
                ),
            ]);
        }
        let robot = world
            .get::<Controls>(root)
            .map(|c| c.0)
            .and_then(|robot| Some((robot, world.get::<RobotLinks>(robot)?.entities().to_vec())));
        let robot = robot.map(|(entity, links)| {
            for u in &layout.units {
                let joints: Vec<(usize, Entity)> = (u.motoneurons.iter().enumerate())
                    .filter_map(|(k, &m)| Some((k, world.get::<serpens_physics::Actuates>(m)?.0)))
                    .collect();
                let elastic: Vec<(usize, Entity)> = (joints.iter().copied())
                    .filter(|&(_, j)| world.get::<serpens_physics::SeriesElasticDrive>(j).is_some())
                    .collect();
                let group = |path, of: &[(usize, Entity)], source: fn(Entity) -> Source| {
                    let members = of.iter().map(|&(k, j)| (k, source(j))).collect();
                    Series::joints(path, &u.name, u.motoneurons.len(), members)
                };
                let groups = [
                    (
                        paths::joint_angles(&prefix, &u.name),
                        &joints,
                        Source::JointAngle as fn(Entity) -> Source,
                    ),
                    (paths::joint_torques(&prefix, &u.name), &joints, Source::JointTorque),
                    (paths::joint_motors(&prefix, &u.name), &elastic, Source::MotorAngle),
                ];
                for (path, of, source) in groups {
                    if !of.is_empty() {
                        scalars.push(group(path, of, source));
                    }
                }
            }
            scalars.push(Series::single(paths::metric(&prefix, "heading"), Source::HeadingDegrees(entity)));
            scalars.push(Series::single(paths::metric(&prefix, "energy"), Source::Energy(entity)));
            if world.get::<BodySensors>(entity).is_some() {
                let sensor = |name, source| Series::single(paths::sensor(&prefix, name), source);
                scalars.push(sensor("mean_heading", Source::MeanHeadingDegrees(entity)));
                scalars.push(sensor("course", Source::CourseDegrees(entity)));
            }
            RobotRecorder {
                entity,
                links: links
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
            scalars.push(Series::single(
                paths::feedback(&prefix, name, "error"),
                Source::FeedbackErrorDegrees(entity),
            ));
            scalars.push(Series::single(
                paths::feedback(&prefix, name, "correction"),
                Source::FeedbackCorrection(entity),
            ));
        }
        let mut phase = world.query::<(Entity, &PhaseFeedback, &InNetwork)>();
        for (entity, feedback, _) in phase.iter(world).filter(|(_, _, n)| n.0 == root) {
            let (u, k) = feedback.joint;
            let Some(unit) = layout.units.get(u) else { continue };
            scalars.push(Series::single(
                paths::phase_feedback_input(&prefix, &feedback.name, &unit.name, k),
                Source::PhaseFeedbackInput(entity),
            ));
        }
        Some(Self { root, prefix, units, names, times: vec![], scalars, windows, graph, robot })
    }

    /// Static data: series names and colours, link boxes, COM style, the graph.
    pub(crate) fn log_static(
        &self,
        world: &World,
        stream: &RecordingStream,
    ) -> rerun::RecordingStreamResult<()> {
        for s in &self.scalars {
            let mut style = rerun::SeriesLines::new().with_names(s.names.iter().map(String::as_str));
            // A unit's joints, head to tail, dark to light: readable without a legend.
            if !s.colours.is_empty() {
                style = style.with_colors(s.colours.iter().copied());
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
    pub(crate) fn tracked_position(&self, world: &World) -> Option<[f32; 3]> {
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
    pub(crate) fn footprint(&self, world: &World) -> Option<[f32; 4]> {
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

    /// Append one sample at `t`; `acting` lists `(network prefix, unit)` of
    /// the transitions that act now.
    pub(crate) fn sample(&mut self, world: &World, t: f64, acting: &[(&[String], &str)]) {
        self.times.push(t);
        for s in &mut self.scalars {
            s.values.extend(s.sources.iter().map(|source| source.read(world)));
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

    /// Move the buffered columns into `sends`, one chunk per path (built and
    /// sent by the sender thread).
    pub(crate) fn take_sends(&mut self, sends: &mut Vec<ColumnSend>) {
        if self.times.is_empty() {
            return;
        }
        let times: Arc<[f64]> = take_column(&mut self.times).into();
        let time = {
            let times = times.clone();
            move || TimeColumn::new_duration_secs(TIMELINE, times.iter().copied())
        };
        let columns = self.scalars.iter_mut().map(|s| (&s.path, s.sources.len(), &mut s.values));
        for (path, width, values) in columns.chain(self.windows.iter_mut().map(|(p, v)| (&*p, 1, v))) {
            let (path, values, time, rows) = (path.clone(), take_column(values), time.clone(), times.len());
            sends.push(Box::new(move |stream| {
                let scalars = rerun::Scalars::new(values).columns(std::iter::repeat_n(width, rows))?;
                stream.send_columns(path, [time()], scalars)
            }));
        }
        if let Some(graph) = &mut self.graph {
            graph.take_sends(sends);
        }
        let Some(robot) = &mut self.robot else { return };
        for link in &mut robot.links {
            let (path, time) = (link.path.clone(), time.clone());
            let translations = take_column(&mut link.translations);
            let rotations = take_column(&mut link.rotations);
            sends.push(Box::new(move |stream| {
                stream.send_columns(
                    path,
                    [time()],
                    rerun::Transform3D::update_fields()
                        .with_many_translation(translations)
                        .with_many_quaternion(rotations)
                        .columns_of_unit_batches()?,
                )
            }));
        }
        let (com_path, com, t) = (robot.com_path.clone(), take_column(&mut robot.com), time.clone());
        sends.push(Box::new(move |stream| {
            stream.send_columns(com_path, [t()], rerun::Points3D::new(com).columns_of_unit_batches()?)
        }));
        let (speed_path, speed, t) = (robot.speed_path.clone(), take_column(&mut robot.speed), time.clone());
        sends.push(Box::new(move |stream| {
            stream.send_columns(speed_path, [t()], rerun::Scalars::new(speed).columns_of_unit_batches()?)
        }));
        if let Some(contacts) = &mut robot.contacts {
            let (path, t) = (contacts.path.clone(), time.clone());
            let counts = take_column(&mut contacts.counts);
            let (forces, origins) = (take_column(&mut contacts.forces), take_column(&mut contacts.origins));
            sends.push(Box::new(move |stream| {
                stream.send_columns(
                    path,
                    [t()],
                    rerun::Arrows3D::from_vectors(forces).with_origins(origins).columns(counts)?,
                )
            }));
        }
        // The trail so far, as of the last sample of this batch.
        if let Some(&last) = times.last() {
            let (path, trail) = (robot.com_path.clone(), robot.trail.iter().copied().collect::<Vec<_>>());
            sends.push(Box::new(move |stream| {
                stream.set_duration_secs(TIMELINE, last);
                stream.log(path, &rerun::LineStrips3D::new([trail]))
            }));
        }
    }
}

/// How far the ground grid reaches beyond the robots (m).
pub(crate) const GROUND_MARGIN: f32 = 1.0;

/// The ground `[x0, y0, x1, y1]`: a dark plane just below `z = 0` and a grid
/// on it, 0.1 m apart (0.5 m on grounds wider than 6 m), a line every metre brighter.
pub(crate) fn log_ground(
    stream: &RecordingStream,
    [x0, y0, x1, y1]: [f32; 4],
) -> rerun::RecordingStreamResult<()> {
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
