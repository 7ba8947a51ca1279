//! The learning environment's core, in Rust so that one world or a batch of
//! them steps without Python in the loop: [`EnvSpec`] (scene, action
//! space, observation, reward) and [`Episode`] (one world stepped by
//! control steps). The Python classes of `serpens.gym` wrap them.
//!
//! Per control step of `control_dt` (default 0.1 s):
//!
//! - **action** (`"cpg"`): the CPG's high-level parameters, each clipped to
//!   its bounds and moved there over the control step on the paper's
//!   sigmoid (a scene transition: `p(t) = p0 + (p1 − p0)·σ(12/D·(t − t1 − D/2))`);
//!   (`"joints"`): every joint's target angle directly (rad, within the
//!   joint limit), the CPG's commands overridden;
//! - **observation**: joint angles `q` and velocities `q̇`, the head's
//!   orientation `(qw, qx, qy, qz)`, the COM velocity over the last control
//!   step `Δc/Δt` (m/s), and optionally `sin θ, cos θ` of every rhythm and
//!   pattern neuron;
//! - **reward**: `w_f·Δs/Δt − w_e·ΔE/Δt`, with `Δs` the COM's progress
//!   along the target heading (default: away from where the episode
//!   started, `|c − c₀|` growing) and `ΔE = Σ|τ·q̇|·dt` the joints'
//!   mechanical work over the step (J), as Swimmer rewards forward speed
//!   minus a control cost;
//! - **termination** when the physics or the CPG fails (its message in
//!   `info`), **truncation** at `episode_seconds`.

use bevy_ecs::prelude::*;
use serpens_core::{MotorCommand, SimSystems};
use serpens_model::random::SplitMix64;
use serpens_model::transition::TransitionShape;
use serpens_scene::Scene;

use crate::session::{Session, Target, joint_names};

/// One action dimension of the CPG mode: a parameter and its bounds.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ActionParameter {
    /// As written (`Unit("yaw", Amplitude)`, `Every(Frequency)`).
    pub(crate) name: String,
    pub(crate) target: Target,
    pub(crate) low: f64,
    pub(crate) high: f64,
    /// Its value in the scene: the action that keeps the scene's gait.
    pub(crate) scene_value: f64,
}

/// What the agent acts on.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum ActionMode {
    /// The CPG's parameters.
    Cpg(Vec<ActionParameter>),
    /// Every joint's target angle, within `±limit` (rad).
    Joints { limit: f64, joints: usize },
}

/// The reward's weights and direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Reward {
    /// `w_f` (per m/s).
    pub(crate) forward_weight: f64,
    /// `w_e` (per W).
    pub(crate) energy_weight: f64,
    /// The direction progress is measured along (rad from +x); `None`: away from the start.
    pub(crate) target_heading: Option<f64>,
}

/// An environment's definition: everything but the world.
#[derive(Clone, Debug)]
pub(crate) struct EnvSpec {
    pub(crate) scene: Scene,
    /// Physics steps per control step: `round(control_dt / dt)`, at least 1.
    pub(crate) steps_per_control: u64,
    pub(crate) action: ActionMode,
    pub(crate) observe_phases: bool,
    pub(crate) reward: Reward,
    /// The rhythm neurons' initial phases are the scene's plus a uniform
    /// draw in `±reset_noise` (rad).
    pub(crate) reset_noise: f64,
    /// Control steps before truncation.
    pub(crate) episode_steps: u64,
}

/// The default CPG action of `scene`: the frequency of every unit together
/// in `[f/2, 2f]`; per unit its amplitude in `[0, max(2A, 0.2)]` (within the
/// joint limit), its offset in `[−0.3, 0.3]` rad and, with two joints or
/// more, its lag in `[−π, π]`; per rhythm coupling its phase bias in `[−π, π]`.
/// Each range is widened to hold the scene's value.
pub(crate) fn default_cpg_action(scene: &Scene) -> Result<Vec<(String, f64, f64)>, String> {
    use std::f64::consts::PI;
    let network = scene.network();
    let limit = scene.body().joint_limit;
    // How each axis is bounded: fixed, or around the scene's value `v`.
    enum Bounds {
        Fixed(f64, f64),
        /// `[v/2, 2v]`.
        Frequency,
        /// `[0, max(2|v|, 0.2)]`, within the joint limit.
        Amplitude,
    }
    let mut axes = vec![("Every(Frequency)".to_string(), Bounds::Frequency)];
    for unit in &network.units {
        let name = |p: &str| format!("Unit({:?}, {p})", unit.name);
        axes.push((name("Amplitude"), Bounds::Amplitude));
        axes.push((name("Offset"), Bounds::Fixed(-0.3, 0.3)));
        if unit.joints.len() > 1 {
            axes.push((name("Lag"), Bounds::Fixed(-PI, PI)));
        }
    }
    for c in &network.rhythm_couplings {
        let (a, b) = (&network.units[c.a].name, &network.units[c.b].name);
        axes.push((format!("Coupling({a:?}, {b:?}, PhaseBias)"), Bounds::Fixed(-PI, PI)));
    }
    axes.into_iter()
        .map(|(name, bounds)| {
            let value = Target::parse(&name)?.value_in(scene)?;
            let (low, high) = match bounds {
                Bounds::Fixed(low, high) => (low, high),
                Bounds::Frequency => (value / 2.0, 2.0 * value),
                Bounds::Amplitude => (0.0, (2.0 * value.abs()).max(0.2).min(limit)),
            };
            Ok((name, low.min(value), high.max(value)))
        })
        .collect()
}

impl EnvSpec {
    /// The CPG mode's axes `(parameter, low, high)` checked against the
    /// scene: each must name a parameter of it and have `low < high`.
    pub(crate) fn cpg_action(scene: &Scene, axes: &[(String, f64, f64)]) -> Result<ActionMode, String> {
        if axes.is_empty() {
            return Err("the CPG action needs at least one parameter".into());
        }
        let parameters = axes
            .iter()
            .map(|(name, low, high)| {
                let target = Target::parse(name)?;
                let scene_value = target.value_in(scene).map_err(|e| format!("parameter `{name}`: {e}"))?;
                if !(low < high && low.is_finite() && high.is_finite()) {
                    return Err(format!(
                        "parameter `{name}`: bounds ({low}, {high}) need low < high, both finite"
                    ));
                }
                Ok(ActionParameter { name: name.clone(), target, low: *low, high: *high, scene_value })
            })
            .collect::<Result<_, String>>()?;
        Ok(ActionMode::Cpg(parameters))
    }

    /// The action's names and bounds.
    pub(crate) fn action_bounds(&self) -> (Vec<String>, Vec<f64>, Vec<f64>) {
        match &self.action {
            ActionMode::Cpg(parameters) => (
                parameters.iter().map(|p| p.name.clone()).collect(),
                parameters.iter().map(|p| p.low).collect(),
                parameters.iter().map(|p| p.high).collect(),
            ),
            ActionMode::Joints { limit, joints } => {
                let names =
                    joint_names(&self.scene).into_iter().map(|j| format!("joint.{j}.target")).collect();
                (names, vec![-limit; *joints], vec![*limit; *joints])
            }
        }
    }

    /// The observation's names, in order.
    pub(crate) fn observation_names(&self) -> Vec<String> {
        let joints = joint_names(&self.scene);
        let mut names: Vec<String> = joints.iter().map(|j| format!("joint.{j}.angle")).collect();
        names.extend(joints.iter().map(|j| format!("joint.{j}.velocity")));
        names.extend(
            ["head.qw", "head.qx", "head.qy", "head.qz", "com.vx", "com.vy", "com.vz"].map(String::from),
        );
        if self.observe_phases {
            for u in &self.scene.network().units {
                names.extend([format!("sin rgl.{}", u.name), format!("cos rgl.{}", u.name)]);
            }
            for j in &joints {
                names.extend([format!("sin pgl.{j}"), format!("cos pgl.{j}")]);
            }
        }
        names
    }

    /// Why `action` is not one of this environment's: a wrong length, or a
    /// value that is not finite (out-of-bounds values are clipped).
    pub(crate) fn check_action(&self, action: &[f64]) -> Result<(), String> {
        let (names, _, _) = self.action_bounds();
        if action.len() != names.len() {
            return Err(format!(
                "an action of {} values; this environment's has {}",
                action.len(),
                names.len()
            ));
        }
        match action.iter().position(|a| !a.is_finite()) {
            Some(bad) => {
                Err(format!("action[{bad}] ({}) is {}: actions are finite", names[bad], action[bad]))
            }
            None => Ok(()),
        }
    }

    /// The action that keeps the scene's own gait (the CPG mode's scene
    /// values; the joint mode's zero targets).
    pub(crate) fn scene_action(&self) -> Vec<f64> {
        match &self.action {
            ActionMode::Cpg(parameters) => parameters.iter().map(|p| p.scene_value).collect(),
            ActionMode::Joints { joints, .. } => vec![0.0; *joints],
        }
    }
}

/// The joint mode's targets, written over the CPG's commands.
#[derive(Resource, Clone, Debug, Default)]
struct JointTargets {
    motoneurons: Vec<Entity>,
    targets: Vec<f64>,
}

/// The joint targets replace the CPG's commands (position `u`, rate 0)
/// after the CPG wrote them and before the motors read them.
fn override_commands(targets: Res<JointTargets>, mut commands: Query<&mut MotorCommand>) {
    for (&motoneuron, &target) in targets.motoneurons.iter().zip(&targets.targets) {
        if let Ok(mut command) = commands.get_mut(motoneuron) {
            *command = MotorCommand { position: target, velocity: 0.0 };
        }
    }
}

/// What one control step returns.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Transition {
    pub(crate) observation: Vec<f64>,
    pub(crate) reward: f64,
    pub(crate) terminated: bool,
    pub(crate) truncated: bool,
    /// Why the episode was terminated (the fault's message).
    pub(crate) fault: Option<String>,
}

/// One episode's world.
pub(crate) struct Episode {
    pub(crate) session: Session,
    /// The CPG mode's last commanded values.
    commanded: Vec<f64>,
    start: [f64; 2],
    com: [f64; 3],
    energy: f64,
    steps: u64,
    observation: Vec<f64>,
    /// The episode ended (terminated or truncated): the next step resets.
    pub(crate) ended: bool,
}

impl Episode {
    /// A new episode of `spec`, its start drawn from `seed`.
    pub(crate) fn new(spec: &EnvSpec, seed: u64) -> Result<Episode, String> {
        let mut rng = SplitMix64(seed);
        let phases: Vec<f64> = spec
            .scene
            .network()
            .units
            .iter()
            .map(|u| u.initial_phase + spec.reset_noise * (2.0 * rng.next_unit() - 1.0))
            .collect();
        let scene = spec.scene.with_initial_phases(&phases)?;
        let mut session = Session::new(scene, Some(true), None)?;
        if let ActionMode::Joints { .. } = spec.action {
            let motoneurons = session.motoneurons();
            let targets = vec![0.0; motoneurons.len()];
            session.sim.world_mut().insert_resource(JointTargets { motoneurons, targets });
            session.sim.schedule_mut().add_systems(
                override_commands.in_set(SimSystems::Actuate).before(serpens_physics::drive_joint_motors),
            );
        }
        let state = session.robot_state();
        let mut episode = Episode {
            commanded: spec.scene_action(),
            start: [state.com[0], state.com[1]],
            com: state.com,
            energy: state.energy,
            steps: 0,
            observation: Vec::new(),
            ended: false,
            session,
        };
        episode.observation = episode.observe(spec, [0.0; 3]);
        Ok(episode)
    }

    /// The observation now, with the COM velocity `velocity`.
    fn observe(&mut self, spec: &EnvSpec, velocity: [f64; 3]) -> Vec<f64> {
        let state = self.session.robot_state();
        let mut observation = state.joint_angles;
        observation.extend(state.joint_velocities);
        let head = state.links.first().map_or([0.0, 0.0, 0.0, 1.0], |l| l.rotation);
        observation.extend([head[3], head[0], head[1], head[2]]);
        observation.extend(velocity);
        if spec.observe_phases {
            let snapshot = self.session.snapshot();
            let rhythm = snapshot.units.iter().map(|u| u.rhythm_phase);
            let pattern = snapshot.units.iter().flat_map(|u| u.pattern_phases.iter().copied());
            for phase in rhythm.chain(pattern) {
                observation.extend([phase.sin(), phase.cos()]);
            }
        }
        observation
    }

    /// The observation of the last control step.
    pub(crate) fn observation(&self) -> &[f64] {
        &self.observation
    }

    /// Apply `action` and run one control step.
    pub(crate) fn step(&mut self, spec: &EnvSpec, action: &[f64]) -> Transition {
        let applied = self.apply(spec, action);
        let fault = match applied {
            Ok(()) => self.session.steps(spec.steps_per_control).err().map(|e| e.to_string()),
            Err(e) => Some(e),
        };
        self.steps += 1;
        let state = self.session.robot_state();
        let elapsed = spec.steps_per_control as f64 * self.session.dt();
        let velocity: [f64; 3] = std::array::from_fn(|k| (state.com[k] - self.com[k]) / elapsed);
        let progress = match spec.reward.target_heading {
            Some(h) => (state.com[0] - self.com[0]) * h.cos() + (state.com[1] - self.com[1]) * h.sin(),
            None => {
                let away = |c: [f64; 3]| (c[0] - self.start[0]).hypot(c[1] - self.start[1]);
                away(state.com) - away(self.com)
            }
        };
        let power = (state.energy - self.energy) / elapsed;
        let reward = spec.reward.forward_weight * progress / elapsed - spec.reward.energy_weight * power;
        let observation = self.observe(spec, velocity);
        let finite = fault.is_none() && reward.is_finite() && observation.iter().all(|v| v.is_finite());
        let fault = if finite { None } else { Some(fault.unwrap_or_else(|| self.diverged())) };
        let terminated = fault.is_some();
        let truncated = !terminated && self.steps >= spec.episode_steps;
        self.ended = terminated || truncated;
        if terminated {
            // The last finite observation stands; the failed step earns nothing.
            return Transition {
                observation: self.observation.clone(),
                reward: 0.0,
                terminated,
                truncated,
                fault,
            };
        }
        (self.com, self.energy, self.observation) = (state.com, state.energy, observation);
        Transition { observation: self.observation.clone(), reward, terminated, truncated, fault }
    }

    /// The message of a step whose state stopped being finite without a fault.
    fn diverged(&self) -> String {
        format!("at t = {:.6} s: the robot's state is no longer finite", self.session.sim.time())
    }

    /// The action's values moved to (CPG mode) or set (joint mode); the
    /// action was checked ([`EnvSpec::check_action`]).
    fn apply(&mut self, spec: &EnvSpec, action: &[f64]) -> Result<(), String> {
        match &spec.action {
            ActionMode::Cpg(parameters) => {
                let duration = spec.steps_per_control as f64 * self.session.dt();
                for (i, p) in parameters.iter().enumerate() {
                    let value = action[i].clamp(p.low, p.high);
                    if value != self.commanded[i] {
                        let shape = TransitionShape::Sigmoid { steepness: None };
                        self.session.change(&p.target, value, duration, shape, None)?;
                        self.commanded[i] = value;
                    }
                }
            }
            ActionMode::Joints { limit, .. } => {
                let mut targets = self.session.sim.world_mut().resource_mut::<JointTargets>();
                for (target, a) in targets.targets.iter_mut().zip(action) {
                    *target = a.clamp(-limit, *limit);
                }
            }
        }
        Ok(())
    }

    /// The links' boxes now, for a picture.
    pub(crate) fn link_boxes(&self) -> Vec<serpens_plot::LinkBox> {
        let link = self.session.scene.body().link;
        let half_extents = [link.length / 2.0, link.width / 2.0, link.height / 2.0];
        let links = self.session.robot_state().links;
        links
            .iter()
            .map(|l| serpens_plot::LinkBox { centre: l.translation, rotation: l.rotation, half_extents })
            .collect()
    }
}
