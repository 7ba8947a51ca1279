#![doc = include_str!("../README.md")]
//!
//! # In the code
//!
//! A scene is a RON file: simulation settings, functional units, RGL
//! couplings, the robot body and a schedule of transitions. [`Scene::load`]
//! parses it strictly (unknown fields are errors), checks every value, and
//! reports *all* problems at once — syntax errors with file, line and column,
//! semantic errors with the path of the field (`units[1].overrides[3].amplitude`).
//! A valid scene maps onto [`serpens_model::network::NetworkBuilder`]
//! ([`Scene::network`]) and a resolved body ([`Scene::body`]).
//!
//! ```
//! let scene = serpens_scene::Scene::parse(r#"(
//!     units: [
//!         (name: "pitch", axis: Pitch, joints: 6, amplitude: 0.3, lag: 1.047),
//!         (name: "yaw",   axis: Yaw,   joints: 6, amplitude: 0.6, lag: 1.047),
//!     ],
//!     couplings: [(between: ("pitch", "yaw"), phase_bias: 0.785)],
//! )"#, "inline.ron").unwrap();
//! assert_eq!(scene.network().joint_count(), 12);
//! assert_eq!(scene.body().joints[1].unit, 1); // pitch, yaw, pitch, …
//! ```

pub mod optimize;
pub mod presets;
pub mod schema;
pub mod sweep;
mod validate;

use std::fmt;
use std::path::Path;

use serpens_model::body::{BodyJoint, BodySpec, SeriesElastic};
use serpens_model::dmp::{DesiredFunction, Harmonic};
use serpens_model::feedback::{FeedbackSignal, FeedbackSpec, MediumTrigger, PhaseFeedbackSpec, PiLaw};
pub use serpens_model::network::SpecError;
use serpens_model::network::{NetworkBuilder, NetworkSpec, TransitionTarget, UnitBuilder};
use serpens_model::random::SplitMix64;
use serpens_model::serpenoid::SerpenoidShape;
use serpens_model::terrain::{Course, Heightfield, Obstacle, Surface, Terrain};
use serpens_model::transition::{Transition, TransitionShape};

pub use schema::*;

mod build;
mod heightfield;
mod input;
mod load;
use build::*;
use heightfield::*;
pub use input::*;
use load::*;

/// A parsed, validated scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Scene name (the `name` field, else the file stem).
    pub name: String,
    /// Where it came from (for messages).
    pub origin: String,
    /// The file as written, with defaults filled in.
    pub file: SceneFile,
    robots: Vec<SceneRobot>,
    terrain: Terrain,
}

/// One robot of a scene, resolved: where it starts, its network and its body.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneRobot {
    /// Its name (the scene's for a scene of one robot); also its network's name.
    pub name: String,
    /// Head position `(x, y)` at the start (m).
    pub origin: [f64; 2],
    /// Direction the head points at the start (rad from +x).
    pub heading: f64,
    /// Its CPG network.
    pub network: NetworkSpec,
    /// Its body.
    pub body: BodySpec,
}

/// One problem with a scene.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SceneError {
    /// The file could not be read.
    Io {
        /// What went wrong.
        message: String,
    },
    /// RON syntax, or a field of the wrong type, missing or unknown.
    Syntax {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What was expected.
        message: String,
    },
    /// A value that parses but makes no sense, at a field path such as
    /// `units[1].overrides[3].amplitude` (the same field-path error as a
    /// network spec's, [`SpecError`]).
    Semantic(SpecError),
}

/// Every problem found in one scene.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneErrors {
    /// The file (or name) the scene came from.
    pub origin: String,
    /// The problems, in the order found.
    pub errors: Vec<SceneError>,
}

impl fmt::Display for SceneErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, e) in self.errors.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            // Control characters (a hostile name, a path) are shown escaped, never raw.
            let line = match e {
                SceneError::Io { message } => format!("{}: {message}", self.origin),
                SceneError::Syntax { line, column, message } => {
                    format!("{}:{line}:{column}: {message}", self.origin)
                }
                SceneError::Semantic(SpecError { path, message }) => {
                    format!("{}: {path}: {message}", self.origin)
                }
            };
            for c in line.chars() {
                match c {
                    c if c.is_control() => write!(f, "{}", c.escape_debug())?,
                    c => write!(f, "{c}")?,
                }
            }
        }
        Ok(())
    }
}

impl std::error::Error for SceneErrors {}

impl Scene {
    /// The ground every robot of the scene moves on (this file's `ground`;
    /// a referenced scene's is not used).
    pub fn terrain(&self) -> &Terrain {
        &self.terrain
    }

    /// The course the terrain metrics measure (this file's `course`).
    pub fn course(&self) -> Option<Course> {
        self.file.course.map(|c| Course { direction: c.direction, goal: c.goal })
    }

    /// This scene as a RON scene file with `parameters` added to its own
    /// (every field written out); loading it gives this scene with those
    /// parameters set. Files it names relative to itself (a heights file,
    /// robots' scenes) are named by their absolute paths, so the text may
    /// be saved anywhere.
    pub fn to_ron_with(&self, parameters: &[ParameterSettings]) -> Result<String, String> {
        let mut file = self.file.clone();
        file.parameters.extend_from_slice(parameters);
        let beside = Path::new(&self.origin).parent().unwrap_or(Path::new("."));
        let absolute = |name: &mut String| -> Result<(), String> {
            if Path::new(name.as_str()).is_relative() {
                let resolved = std::fs::canonicalize(beside.join(&*name))
                    .map_err(|e| format!("{}: cannot resolve {name}: {e}", self.origin))?;
                *name = resolved.display().to_string();
            }
            Ok(())
        };
        if let SurfaceSettings::Heights { file: heights, .. } = &mut file.ground.surface {
            absolute(heights)?;
        }
        for robot in file.robots.iter_mut().flatten() {
            if let Some(scene) = &mut robot.scene {
                absolute(scene)?;
            }
        }
        let config = ron::ser::PrettyConfig::new()
            .extensions(ron::extensions::Extensions::IMPLICIT_SOME)
            .struct_names(false);
        ron::ser::to_string_pretty(&file, config).map_err(|e| format!("cannot write the scene: {e}"))
    }

    /// The robots of the scene: one, unless it lists `robots`.
    pub fn robots(&self) -> &[SceneRobot] {
        &self.robots
    }

    /// The CPG network of the (first) robot.
    pub fn network(&self) -> &NetworkSpec {
        &self.robots[0].network
    }

    /// The parameter `named` names in the (first) robot's network, or why it
    /// names nothing or cannot move (an unknown unit, joint or coupling, a
    /// pair parameter of joint 0, a harmonic a joint lacks): the one check
    /// behind `parameters`, sweep axes and optimization axes, the rules the
    /// network's own transitions follow ([`NetworkSpec::resolve`]).
    pub fn resolve(&self, named: &NamedParameter) -> Result<TransitionTarget, String> {
        self.network().resolve(named)
    }

    /// The (first) robot's body, resolved: joint order, axes, links, motors, friction.
    pub fn body(&self) -> &BodySpec {
        &self.robots[0].body
    }

    /// Simulation settings.
    pub fn simulation(&self) -> &SimulationSettings {
        &self.file.simulation
    }

    /// This scene with one network parameter set for the whole run (see
    /// [`NetworkSpec::set_parameter`]), checked like a scene file.
    /// Scenes of several robots are refused: which robot a parameter
    /// belongs to would be ambiguous.
    pub fn with_parameter(&self, target: TransitionTarget, value: f64) -> Result<Scene, String> {
        let mut scene = self.clone();
        scene.set_parameter(target, value)?;
        Ok(scene)
    }

    /// This scene with the (first) robot's rhythm neurons starting at
    /// `phases` (rad, one per unit, in order) instead of the scene's
    /// `initial_phase`s: a perturbed start, as a learning environment's
    /// reset draws it.
    pub fn with_initial_phases(&self, phases: &[f64]) -> Result<Scene, String> {
        let units = &self.robots[0].network.units;
        if phases.len() != units.len() || phases.iter().any(|p| !p.is_finite()) {
            return Err(format!(
                "{}: initial phases {phases:?}: one finite phase per unit ({}) is needed",
                self.origin,
                units.len()
            ));
        }
        let mut scene = self.clone();
        for (unit, &phase) in scene.robots[0].network.units.iter_mut().zip(phases) {
            unit.initial_phase = phase;
        }
        Ok(scene)
    }

    /// [`Self::with_parameter`] in place: a scene's `parameters` are applied
    /// one after the other without a copy of the scene each (linear in their
    /// number).
    fn set_parameter(&mut self, target: TransitionTarget, value: f64) -> Result<(), String> {
        if self.robots.len() != 1 {
            return Err(self.several_robots("a parameter is set only in a scene of one robot"));
        }
        let dt = self.simulation().dt;
        let network = &mut self.robots[0].network;
        if !network.set_parameter(target, value) {
            return Err(format!("{target:?} names nothing in this scene"));
        }
        network.validate().map_err(|e| e.to_string())?;
        let max_dt = network.max_stable_dt();
        if dt > max_dt {
            let (value, dt, max_dt) = (
                serpens_model::readable(value),
                serpens_model::readable(dt),
                serpens_model::readable(max_dt),
            );
            return Err(format!("with {value}, dt = {dt} s is unstable (RK4 needs dt ≤ {max_dt} s)"));
        }
        Ok(())
    }

    /// "`origin` places N robots; `why`": why a command that varies one
    /// robot's parameters refuses this scene.
    pub(crate) fn several_robots(&self, why: &str) -> String {
        format!("{} places {} robots; {why}", self.origin, self.robots.len())
    }

    /// Settings that are valid but probably not what was meant: a joint whose
    /// desired motion `|γ| + |A| + Σ(|a_m| + |b_m|)` reaches beyond the joint
    /// limit (the motor will push it against its stop). The run goes on; the
    /// command is not clamped, so the CPG's output stays as specified.
    pub fn warnings(&self) -> Vec<String> {
        let several = self.robots.len() > 1;
        self.robots
            .iter()
            .flat_map(|r| {
                let prefix = if several { format!("robot `{}`: ", r.name) } else { String::new() };
                reach_warnings(&r.network, &r.body).into_iter().map(move |w| format!("{prefix}{w}"))
            })
            .collect()
    }
}
