//! The robot's body as plain data: a chain of `J + 1` identical
//! box links joined by `J` revolute joints, each joint belonging to a
//! functional unit whose axis it turns about. The physics plugin builds it.
//!
//! Frames: the world is z-up (gravity `−9.81 ẑ`), the ground is `z = 0`; a
//! link's frame has x along the body (towards the head), y lateral, z up.
//! A pitch joint turns about the link's y axis, a yaw joint about its z axis.

/// One link's box and mass.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize), serde(deny_unknown_fields, default))]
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
#[cfg_attr(feature = "serde", derive(serde::Deserialize), serde(deny_unknown_fields, default))]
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
#[cfg_attr(feature = "serde", derive(serde::Deserialize), serde(deny_unknown_fields))]
pub struct AnisotropicFriction {
    /// Across the link.
    pub normal: f64,
    /// Along the link.
    pub tangential: f64,
}

/// Ground contact.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize), serde(deny_unknown_fields, default))]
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
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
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

/// One joint of the chain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyJoint {
    /// Index of its functional unit.
    pub unit: usize,
    /// Its index within the unit (body order).
    pub index: usize,
    /// Unit rotation axis in the link frame.
    pub axis: [f64; 3],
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

impl BodySpec {
    /// Number of links, `J + 1`.
    pub fn link_count(&self) -> usize {
        self.joints.len() + 1
    }

    /// Body length (m).
    pub fn length(&self) -> f64 {
        self.link_count() as f64 * self.link.length
    }
}
