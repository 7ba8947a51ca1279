//! The names of a run's CSV columns, written by the stepping loop and read
//! back by the plots: one place for both.
//!
//! A row holds `t`, then per robot (prefixed `<robot>.` when a scene has
//! several): the RGL phases `rgl.U.theta`; per joint `k` of unit `U` the PGL
//! phase `pgl.U.k.theta`, the motoneuron output `mnl.U.k.y` and the masked
//! command `out.U.k`; with physics, the joint angle `joint.U.k.angle`,
//! velocity `joint.U.k.velocity`, torque `joint.U.k.torque` (and a series-elastic joint's motor angle
//! `joint.U.k.motor`), then `com.x`, `com.y`, `com.z` and `heading`. On
//! request (`serpens run --csv-links`), each link `i`'s state follows, head
//! first: [`LINK_QUANTITIES`] as `link.i.x` … `link.i.wz`; with
//! `--csv-media`, the force of water and mud on each link, `link.i.medium.fx` … `fz`.
//!
//! ```
//! use serpens_model::columns::{JointColumn, rhythm_phase, rhythm_unit};
//!
//! assert_eq!(JointColumn::Torque.name("yaw", 3), "joint.yaw.3.torque");
//! assert_eq!(JointColumn::Torque.joint_of("joint.yaw.3.torque", "yaw"), Some(3));
//! assert_eq!(rhythm_unit(&rhythm_phase("yaw")), Some("yaw"));
//! ```

/// Simulation time (s), the first column.
pub const TIME: &str = "t";
/// The robot's centre of mass (m), world frame.
pub const COM: [&str; 3] = ["com.x", "com.y", "com.z"];
/// The robot's heading (rad, unwrapped).
pub const HEADING: &str = "heading";

/// A link's state, world frame: centre `x y z` (m), orientation quaternion
/// `qw qx qy qz`, linear velocity `vx vy vz` (m/s) and angular velocity
/// `wx wy wz` (rad/s), all at the step's end.
pub const LINK_QUANTITIES: [&str; 13] =
    ["x", "y", "z", "qw", "qx", "qy", "qz", "vx", "vy", "vz", "wx", "wy", "wz"];

/// The columns of link `i` (0 the head): `link.i.x` … `link.i.wz`.
pub fn link(i: usize) -> [String; 13] {
    LINK_QUANTITIES.map(|q| format!("link.{i}.{q}"))
}

/// The media's force on link `i` (N, world frame): `link.i.medium.fx` … `fz`.
pub fn link_medium_force(i: usize) -> [String; 3] {
    ["fx", "fy", "fz"].map(|q| format!("link.{i}.medium.{q}"))
}

/// The RGL phase of unit `unit` (rad): `rgl.U.theta`.
pub fn rhythm_phase(unit: &str) -> String {
    format!("rgl.{unit}.theta")
}

/// The unit of an RGL phase column.
pub fn rhythm_unit(column: &str) -> Option<&str> {
    column.strip_prefix("rgl.")?.strip_suffix(".theta")
}

/// Column `column` of robot `robot` in a scene of several robots.
pub fn of_robot(robot: &str, column: &str) -> String {
    format!("{robot}.{column}")
}

/// The robot of a column of a scene of several robots, found by its RGL
/// phase columns (`<robot>.rgl.U.theta`).
pub fn robot_of_rhythm_phase(column: &str) -> Option<&str> {
    let (robot, rest) = column.split_once(".rgl.")?;
    (!robot.is_empty() && rest.ends_with(".theta")).then_some(robot)
}

/// The per-joint columns `FAMILY.U.k[.QUANTITY]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum JointColumn {
    /// PGL phase `pgl.U.k.theta` (rad).
    PatternPhase,
    /// Motoneuron output `mnl.U.k.y` (rad).
    Output,
    /// Masked joint command `out.U.k` (rad).
    Command,
    /// Measured joint angle `joint.U.k.angle` (rad).
    Angle,
    /// Measured joint velocity `joint.U.k.velocity` (rad/s), at the step's end.
    Velocity,
    /// Motor torque `joint.U.k.torque` (N·m).
    Torque,
    /// A series-elastic joint's motor angle `joint.U.k.motor` (rad).
    MotorAngle,
}

impl JointColumn {
    /// `(family, quantity)`: the name's first and last parts.
    fn parts(self) -> (&'static str, Option<&'static str>) {
        match self {
            JointColumn::PatternPhase => ("pgl", Some("theta")),
            JointColumn::Output => ("mnl", Some("y")),
            JointColumn::Command => ("out", None),
            JointColumn::Angle => ("joint", Some("angle")),
            JointColumn::Velocity => ("joint", Some("velocity")),
            JointColumn::Torque => ("joint", Some("torque")),
            JointColumn::MotorAngle => ("joint", Some("motor")),
        }
    }

    /// The column of joint `k` of unit `unit`.
    pub fn name(self, unit: &str, k: usize) -> String {
        match self.parts() {
            (family, Some(quantity)) => format!("{family}.{unit}.{k}.{quantity}"),
            (family, None) => format!("{family}.{unit}.{k}"),
        }
    }

    /// The joint index `k` if `column` is this quantity of a joint of `unit`.
    pub fn joint_of(self, column: &str, unit: &str) -> Option<usize> {
        let (family, quantity) = self.parts();
        let rest = column.strip_prefix(family)?.strip_prefix('.')?.strip_prefix(unit)?.strip_prefix('.')?;
        let k = match quantity {
            Some(quantity) => rest.strip_suffix(quantity)?.strip_suffix('.')?,
            None => rest,
        };
        k.parse().ok()
    }

    /// How the plots label the lines of every joint of a unit: `mnl.U.*`.
    pub fn unit_label(self, unit: &str) -> String {
        format!("{}.{unit}.*", self.parts().0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_joint_column_reads_back_its_index_and_no_other_quantity() {
        use JointColumn::*;
        let all = [PatternPhase, Output, Command, Angle, Velocity, Torque, MotorAngle];
        for a in all {
            let name = a.name("yaw", 11);
            for b in all {
                assert_eq!(b.joint_of(&name, "yaw"), (a == b).then_some(11), "{a:?} → {name} read as {b:?}");
            }
            assert_eq!(a.joint_of(&name, "ya"), None, "another unit");
        }
        assert_eq!(Command.joint_of("out.yaw.3.x", "yaw"), None);
    }
}
