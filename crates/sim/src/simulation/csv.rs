//! The CSV layout of a run: its columns (`t`, then per robot the CPG's
//! phases, outputs and commands, with physics the joints' angle, velocity
//! and torque, a series-elastic joint's motor angle, the COM and the
//! heading; with several robots each robot's columns prefixed `<robot>.`)
//! and one row of values in the same order.

use bevy_ecs::prelude::*;
use serpens_cpg::NetworkSnapshot;
use serpens_model::columns::{self, JointColumn};
use serpens_physics::{JointState, LinkPose, MediumForce, RobotLinks, RobotMetrics, SeriesElasticDrive};

use super::{Member, Simulation};

impl Simulation {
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

    /// The optional link-state columns (`run --csv-links`), to follow
    /// [`Self::columns`]: per robot with physics, per link head first,
    /// `link.i.x` … `link.i.wz` (see [`columns::LINK_QUANTITIES`]), prefixed
    /// `<robot>.` with several robots.
    pub fn link_columns(&self) -> Vec<String> {
        self.per_link_columns(|i| columns::link(i).to_vec())
    }

    /// The links' states now, in [`Self::link_columns`] order.
    pub fn link_row(&self) -> Vec<f64> {
        self.per_link_row(|world, link, row| {
            let p = world.get::<LinkPose>(link).copied().unwrap_or_default();
            let [qx, qy, qz, qw] = p.rotation;
            row.extend(p.translation);
            row.extend([qw, qx, qy, qz]);
            row.extend(p.linear_velocity);
            row.extend(p.angular_velocity);
        })
    }

    /// The optional media-force columns (`run --csv-media`): per robot with
    /// physics, per link head first, the force of water and mud on it
    /// `link.i.medium.fx` … `fz` (N, world frame), prefixed `<robot>.` with
    /// several robots.
    pub fn medium_columns(&self) -> Vec<String> {
        self.per_link_columns(|i| columns::link_medium_force(i).to_vec())
    }

    /// The media's force on each link in the last step, in [`Self::medium_columns`] order.
    pub fn medium_row(&self) -> Vec<f64> {
        self.per_link_row(|world, link, row| {
            row.extend(world.get::<MediumForce>(link).map_or([0.0; 3], |f| f.0.force));
        })
    }

    /// Columns of every link of every robot, `of(i)` for link `i`.
    fn per_link_columns(&self, of: impl Fn(usize) -> Vec<String>) -> Vec<String> {
        let several = self.robots.len() > 1;
        let mut cols = Vec::new();
        for m in &self.robots {
            let named = |c: String| if several { columns::of_robot(&m.name, &c) } else { c };
            cols.extend((0..m.links(&self.world).len()).flat_map(&of).map(named));
        }
        cols
    }

    /// Values of every link of every robot, `push` writing link `link`'s.
    fn per_link_row(&self, mut push: impl FnMut(&World, Entity, &mut Vec<f64>)) -> Vec<f64> {
        let mut row = Vec::new();
        for m in &self.robots {
            for &link in m.links(&self.world) {
                push(&self.world, link, &mut row);
            }
        }
        row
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
}

impl Member {
    /// This robot's link entities, head first (none without physics).
    pub(super) fn links<'w>(&self, world: &'w World) -> &'w [Entity] {
        self.robot
            .as_ref()
            .and_then(|(robot, _)| world.get::<RobotLinks>(*robot))
            .map_or(&[], |links| links.entities())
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
}
