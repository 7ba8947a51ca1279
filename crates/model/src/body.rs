//! The robot's body as plain data: a chain of `J + 1` identical
//! box links joined by `J` revolute joints, each joint belonging to a
//! functional unit whose axis it turns about. The physics plugin builds it.
//!
//! Frames: the world is z-up (gravity `−9.81 ẑ`), the ground is `z = 0`; a
//! link's frame has x along the body (towards the head), y lateral, z up.
//! A pitch joint turns about the link's y axis, a yaw joint about its z axis.

/// One link's box and mass.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(deny_unknown_fields, default)
)]
pub struct LinkSpec {
    /// Along the body (m).
    pub length: f64,
    /// Lateral (m).
    pub width: f64,
    /// Vertical (m).
    pub height: f64,
    /// kg.
    pub mass: f64,
}

impl Default for LinkSpec {
    /// CMU/Gómez-class modules: 0.07 × 0.05 × 0.05 m, 0.15 kg.
    fn default() -> Self {
        Self { length: 0.07, width: 0.05, height: 0.05, mass: 0.15 }
    }
}

/// A position motor `τ = clamp(k·(u − q) + d·(u̇ − q̇), ±max_torque)`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(deny_unknown_fields, default)
)]
pub struct MotorSpec {
    /// `k` (N·m/rad).
    pub stiffness: f64,
    /// `d` (N·m·s/rad).
    pub damping: f64,
    /// Torque limit (N·m).
    pub max_torque: f64,
}

impl Default for MotorSpec {
    fn default() -> Self {
        Self { stiffness: 30.0, damping: 1.0, max_torque: 3.0 }
    }
}

impl MotorSpec {
    /// The motor law: `clamp(k·(u − q) + d·(u̇ − q̇), ±max_torque)`.
    #[inline]
    pub fn torque(&self, target: f64, target_rate: f64, angle: f64, rate: f64) -> f64 {
        (self.stiffness * (target - angle) + self.damping * (target_rate - rate))
            .clamp(-self.max_torque, self.max_torque)
    }
}

/// Directional friction of each link with the ground: coefficients across
/// (normal to) and along (tangential to) the link.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize), serde(deny_unknown_fields))]
pub struct AnisotropicFriction {
    /// Across the link.
    pub normal: f64,
    /// Along the link.
    pub tangential: f64,
}

/// Ground contact.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(deny_unknown_fields, default)
)]
pub struct FrictionSpec {
    /// Isotropic Coulomb coefficient with the ground.
    pub coefficient: f64,
    /// Directional friction instead (the isotropic contact friction is then off).
    pub anisotropic: Option<AnisotropicFriction>,
}

impl Default for FrictionSpec {
    fn default() -> Self {
        Self { coefficient: 0.8, anisotropic: None }
    }
}

/// How the physics engine models the joint chain.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
pub enum JointModel {
    /// Maximal coordinates: every link a free body, each joint a set of impulse
    /// constraints solved iteratively. Its gait metrics keep moving with the
    /// solver's iteration count (not converged at any practical count).
    Impulse,
    /// Reduced coordinates (the default): the chain is one articulated body
    /// whose joints cannot drift apart; one solver substep per step is
    /// converged.
    #[default]
    Multibody,
}

impl JointModel {
    /// Solver iterations (substeps) per step when the scene sets none: 1 for a
    /// multibody, 4 for impulse joints.
    pub fn default_solver_iterations(self) -> usize {
        match self {
            JointModel::Impulse => 4,
            JointModel::Multibody => 1,
        }
    }

    /// Gauss–Seidel sweeps over the constraints (contacts, motors, limits) per
    /// substep when the scene sets none: 4 for a multibody (one sweep leaves
    /// the motors and the contacts, coupled through the whole chain, far from
    /// their joint solution; from 4 on, doubling the sweeps or the substeps
    /// moves the gait metrics by < 3 %), 1 for impulse joints.
    pub fn default_pgs_iterations(self) -> usize {
        match self {
            JointModel::Impulse => 1,
            JointModel::Multibody => 4,
        }
    }
}

/// A spring and damper between a joint's motor and its link: the link
/// feels `τ_s = k_s·(φ − q) + d_s·(φ̇ − q̇)`, `φ` the motor's output angle.
///
/// The motor side is massless, so the motor law and the spring carry the
/// same torque: `clamp(k·(u − φ) + d·(u̇ − φ̇), ±max) = τ_s` fixes `φ̇`
/// ([`SeriesElastic::step`] integrates it implicitly).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize), serde(deny_unknown_fields))]
pub struct SeriesElastic {
    /// Spring `k_s` (N·m/rad).
    pub stiffness: f64,
    /// Damper `d_s` (N·m·s/rad).
    #[cfg_attr(feature = "serde", serde(default))]
    pub damping: f64,
}

impl SeriesElastic {
    /// The spring law `k_s·(φ − q) + d_s·(φ̇ − q̇)`.
    #[inline]
    pub fn torque(&self, motor: f64, motor_rate: f64, angle: f64, rate: f64) -> f64 {
        self.stiffness * (motor - angle) + self.damping * (motor_rate - rate)
    }

    /// The motor angle `φ` after a step of `dt` from `φ₀`, towards the
    /// command `(u, u̇)` against the link at `(q, q̇)`, by implicit Euler
    /// (`φ̇ = (φ − φ₀)/dt`) on the torque balance of the massless motor.
    /// Unclamped, `(d + d_s)·φ̇ = k·u + d·u̇ + k_s·q + d_s·q̇ − (k + k_s)·φ`;
    /// where the motor law saturates at `T = ±max`, the spring alone:
    /// `k_s·(φ − q) + d_s·(φ̇ − q̇) = T`. Returns `(φ, φ̇)`.
    pub fn step(
        &self,
        motor: &MotorSpec,
        previous: f64,
        command: [f64; 2],
        link: [f64; 2],
        dt: f64,
    ) -> [f64; 2] {
        let ([u, u_rate], [q, q_rate]) = (command, link);
        let (k, d, ks, ds) = (motor.stiffness, motor.damping, self.stiffness, self.damping);
        let c = (d + ds) / dt;
        let phi = (c * previous + k * u + d * u_rate + ks * q + ds * q_rate) / (c + k + ks);
        let rate = (phi - previous) / dt;
        let drive = k * (u - phi) + d * (u_rate - rate);
        if drive.abs() <= motor.max_torque {
            return [phi, rate];
        }
        let limit = motor.max_torque.copysign(drive);
        let phi = (limit + ks * q + ds * q_rate + ds * previous / dt) / (ks + ds / dt);
        [phi, (phi - previous) / dt]
    }
}

/// One joint of the chain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyJoint {
    /// Index of its functional unit.
    pub unit: usize,
    /// Its index within the unit (body order).
    pub index: usize,
    /// Unit rotation axis in the link frame.
    pub axis: [f64; 3],
    /// A spring and damper between its motor and its link; `None`: the
    /// motor drives the link directly.
    pub series_elastic: Option<SeriesElastic>,
}

/// The whole body.
#[derive(Clone, Debug, PartialEq)]
pub struct BodySpec {
    /// Joints from head to tail (link `i` and `i + 1` meet at joint `i`).
    pub joints: Vec<BodyJoint>,
    /// Every link alike.
    pub link: LinkSpec,
    /// Every joint's motor.
    pub motor: MotorSpec,
    /// Joint range `±limit` (rad).
    pub joint_limit: f64,
    /// Ground contact.
    pub friction: FrictionSpec,
    /// Impulse joints or a multibody.
    pub joint_model: JointModel,
    /// Solver iterations (substeps) of the physics engine per step.
    pub solver_iterations: usize,
    /// Gauss–Seidel sweeps over the constraints per substep.
    pub pgs_iterations: usize,
}

/// A pitch joint's axis in the link frame: the lateral `y`.
pub const PITCH_AXIS: [f64; 3] = [0.0, 1.0, 0.0];
/// A yaw joint's axis: the vertical `z`.
pub const YAW_AXIS: [f64; 3] = [0.0, 0.0, 1.0];

/// The units of `joint_counts[u]` joints each, interleaved head to tail:
/// joint 0 of every unit in unit order, then every joint 1, … (a unit
/// with fewer joints drops out when it has none left).
pub fn interleaved_units(joint_counts: &[usize]) -> Vec<usize> {
    let most = joint_counts.iter().copied().max().unwrap_or(0);
    (0..most).flat_map(|round| (0..joint_counts.len()).filter(move |&u| round < joint_counts[u])).collect()
}

impl BodySpec {
    /// The standard robot with these joints: [`LinkSpec::default`] links,
    /// [`MotorSpec::default`] motors, [`FrictionSpec::default`] friction,
    /// a `±π/2` range, and a multibody chain with its converged solver settings.
    ///
    /// ```
    /// use serpens_model::body::{BodySpec, JointModel, PITCH_AXIS, YAW_AXIS};
    ///
    /// // Unit 0 pitches, unit 1 yaws; their joints alternate along the body.
    /// let body = BodySpec::interleaved(&[4, 4], &[PITCH_AXIS, YAW_AXIS]).with_joint_model(JointModel::Impulse);
    /// assert_eq!(body.link_count(), 9);
    /// assert_eq!((body.joints[1].unit, body.joints[1].index, body.joints[1].axis), (1, 0, YAW_AXIS));
    /// assert_eq!(body.solver_iterations, JointModel::Impulse.default_solver_iterations());
    /// ```
    pub fn new(joints: Vec<BodyJoint>) -> Self {
        let joint_model = JointModel::default();
        Self {
            joints,
            link: LinkSpec::default(),
            motor: MotorSpec::default(),
            joint_limit: std::f64::consts::FRAC_PI_2,
            friction: FrictionSpec::default(),
            joint_model,
            solver_iterations: joint_model.default_solver_iterations(),
            pgs_iterations: joint_model.default_pgs_iterations(),
        }
    }

    /// The standard robot whose units have `joint_counts[u]` joints turning
    /// about `axes[u]` (unit vectors), interleaved ([`interleaved_units`]).
    ///
    /// # Panics
    /// If `axes` is shorter than `joint_counts`.
    pub fn interleaved(joint_counts: &[usize], axes: &[[f64; 3]]) -> Self {
        let mut seen = vec![0; joint_counts.len()];
        let joints = interleaved_units(joint_counts)
            .into_iter()
            .map(|unit| {
                seen[unit] += 1;
                BodyJoint { unit, index: seen[unit] - 1, axis: axes[unit], series_elastic: None }
            })
            .collect();
        Self::new(joints)
    }

    /// [`Self::interleaved`] for the units of `network`: even units pitch,
    /// odd units yaw (the paper's pitch–yaw snake).
    pub fn alternating(network: &crate::network::NetworkSpec) -> Self {
        let counts: Vec<usize> = network.units.iter().map(|u| u.joints.len()).collect();
        let axes: Vec<[f64; 3]> = (0..counts.len()).map(|u| [PITCH_AXIS, YAW_AXIS][u % 2]).collect();
        Self::interleaved(&counts, &axes)
    }

    /// Other links.
    pub fn with_link(mut self, link: LinkSpec) -> Self {
        self.link = link;
        self
    }

    /// Other motors.
    pub fn with_motor(mut self, motor: MotorSpec) -> Self {
        self.motor = motor;
        self
    }

    /// Other ground contact.
    pub fn with_friction(mut self, friction: FrictionSpec) -> Self {
        self.friction = friction;
        self
    }

    /// Another joint range `±limit` (rad).
    pub fn with_joint_limit(mut self, limit: f64) -> Self {
        self.joint_limit = limit;
        self
    }

    /// Another joint model, with its default solver settings.
    pub fn with_joint_model(mut self, joint_model: JointModel) -> Self {
        self.joint_model = joint_model;
        self.solver_iterations = joint_model.default_solver_iterations();
        self.pgs_iterations = joint_model.default_pgs_iterations();
        self
    }

    /// Number of links, `J + 1`.
    pub fn link_count(&self) -> usize {
        self.joints.len() + 1
    }

    /// Body length (m).
    pub fn length(&self) -> f64 {
        self.link_count() as f64 * self.link.length
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MOTOR: MotorSpec = MotorSpec { stiffness: 30.0, damping: 1.0, max_torque: 3.0 };
    const SPRING: SeriesElastic = SeriesElastic { stiffness: 4.0, damping: 0.1 };

    #[test]
    fn the_massless_motor_and_the_spring_carry_one_torque() {
        let dt = 1.0 / 240.0;
        let [phi, rate] = SPRING.step(&MOTOR, 0.1, [0.4, 0.5], [0.05, -0.2], dt);
        let motor = MOTOR.torque(0.4, 0.5, phi, rate);
        let spring = SPRING.torque(phi, rate, 0.05, -0.2);
        assert!((motor - spring).abs() < 1e-12, "motor {motor} vs spring {spring}");
        assert!((rate - (phi - 0.1) / dt).abs() < 1e-12);
        // At rest the angles divide as the compliances: k·(u − φ) = k_s·(φ − q).
        let mut phi = 0.0;
        for _ in 0..2000 {
            phi = SPRING.step(&MOTOR, phi, [0.3, 0.0], [0.0, 0.0], dt)[0];
        }
        assert!((phi - 0.3 * 30.0 / 34.0).abs() < 1e-9, "φ = {phi}");
    }

    #[test]
    fn a_saturated_motor_leaves_the_spring_at_the_torque_limit() {
        let dt = 1.0 / 240.0;
        // A command far from the link: the motor law would exceed 3 N·m.
        let [phi, rate] = SPRING.step(&MOTOR, 0.0, [1.5, 0.0], [0.0, 0.0], dt);
        assert!((SPRING.torque(phi, rate, 0.0, 0.0) - 3.0).abs() < 1e-12);
        assert!(
            MOTOR.stiffness * (1.5 - phi) - MOTOR.damping * rate > 3.0,
            "the law itself is beyond the limit"
        );
    }
}
