//! Parameter sweeps: a base scene and axes of network parameters, run as
//! many independent simulations.
//!
//! ```ron
//! (
//!     scene: "sidewinding.ron",            // relative to the sweep file
//!     duration: 10.0,                      // s per run; default: the scene's
//!     axes: [
//!         (target: Unit("yaw", Amplitude), values: [0.4, 0.5, 0.6]),
//!         (target: Coupling("pitch", "yaw", PhaseBias), values: [0.5, 0.8]),
//!     ],
//! )
//! ```
//!
//! A grid runs every combination (the first axis varies slowest). With
//! `samples: N`, every axis gives `range: (lo, hi)` instead and `N` runs draw
//! uniform values from `seed`. Run `i` always gets the same values, whatever
//! runs in parallel or in which shard.

use std::path::Path;

use serde::Deserialize;
use serpens_model::network::SpecError;
use serpens_model::network::TransitionTarget;

use serpens_model::random::SplitMix64;

use crate::{NamedParameter, Scene, SceneError, SceneErrors, parse_ron};

/// Most runs a sweep may have (grid or samples).
pub const MAX_RUNS: usize = 1_000_000;

/// A sweep file.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    /// The base scene, relative to the sweep file.
    pub scene: String,
    /// Simulated seconds per run (default: the scene's duration).
    #[serde(default)]
    pub duration: Option<f64>,
    /// Simulate the robot (default: the scene's setting).
    #[serde(default)]
    pub physics: Option<bool>,
    /// The parameters swept.
    pub axes: Vec<AxisSettings>,
    /// Random sampling: this many runs instead of a grid.
    #[serde(default)]
    pub samples: Option<usize>,
    /// Seed of the random samples.
    #[serde(default)]
    pub seed: u64,
}

/// One swept parameter.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct AxisSettings {
    /// The parameter, as in a transition's `target`.
    pub target: NamedParameter,
    /// Grid values.
    #[serde(default)]
    pub values: Vec<f64>,
    /// Sampling range `(lo, hi)`.
    #[serde(default)]
    pub range: Option<(f64, f64)>,
}

/// A loaded sweep: the base scene and the values of every run.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The base scene.
    pub base: Scene,
    /// Column label and parameter of each axis.
    pub axes: Vec<(String, TransitionTarget)>,
    /// Per run, one value per axis.
    pub runs: Vec<Vec<f64>>,
    /// Simulated seconds per run.
    pub duration: f64,
    /// Whether runs simulate the robot.
    pub physics: bool,
}

/// A target's column label: `yaw.Amplitude`, `yaw.2.Offset`, `pitch-yaw.PhaseBias`, `mask.Midpoint`.
pub(crate) fn label(target: &NamedParameter) -> String {
    match target {
        NamedParameter::Unit(u, p) => format!("{u}.{p:?}"),
        NamedParameter::Joint(u, k, p) => format!("{u}.{k}.{p:?}"),
        NamedParameter::Coupling(a, b, p) => format!("{a}-{b}.{p:?}"),
        NamedParameter::Mask(p) => format!("mask.{p:?}"),
    }
}

impl Sweep {
    /// Read a sweep file and its base scene; every problem is reported.
    pub fn load(path: impl AsRef<Path>) -> Result<Sweep, SceneErrors> {
        let path = path.as_ref();
        let origin = path.display().to_string();
        let fail = |errors| SceneErrors { origin: origin.clone(), errors };
        let text = crate::read_input(path).map_err(|message| fail(vec![SceneError::Io { message }]))?;
        let file: SweepFile = parse_ron(&text).map_err(|e| fail(vec![e]))?;
        let scene_path = path.parent().unwrap_or(Path::new(".")).join(&file.scene);
        if scene_path.extension().is_none_or(|e| e != "ron") {
            return Err(fail(vec![SceneError::Semantic(SpecError {
                path: "scene".into(),
                message: format!("{}: must name a `.ron` scene file", scene_path.display()),
            })]));
        }
        Self::from_file(file, Scene::load(scene_path)?, &origin)
    }

    /// A sweep preset compiled into serpens (see [`crate::presets`]); its
    /// `scene` is the preset of that file name.
    pub fn from_preset(preset: &crate::presets::Preset) -> Result<Sweep, SceneErrors> {
        let origin = preset.origin();
        let fail = |errors| SceneErrors { origin: origin.clone(), errors };
        let file: SweepFile = parse_ron(preset.text).map_err(|e| fail(vec![e]))?;
        let Some(scene) = crate::presets::referenced(&file.scene) else {
            return Err(fail(vec![SceneError::Semantic(SpecError {
                path: "scene".into(),
                message: format!("{}: names no preset scene", file.scene),
            })]));
        };
        Self::from_file(file, Scene::from_preset(scene)?, &origin)
    }

    /// The sweep a command names: a file, or a preset (see [`crate::presets::Source`]).
    pub fn from_source(source: crate::presets::Source<'_>) -> Result<Sweep, SceneErrors> {
        match source {
            crate::presets::Source::File(path) => Self::load(path),
            crate::presets::Source::Preset(preset) => Self::from_preset(preset),
        }
    }

    /// A parsed sweep file over its loaded base scene; `origin` names the sweep in messages.
    fn from_file(file: SweepFile, base: Scene, origin: &str) -> Result<Sweep, SceneErrors> {
        let fail = |errors| SceneErrors { origin: origin.to_string(), errors };
        let mut errors = Vec::new();
        let mut err =
            |path: String, message: String| errors.push(SceneError::Semantic(SpecError { path, message }));
        if base.robots().len() > 1 {
            err("scene".into(), base.several_robots("a sweep varies a scene of one robot"));
        }
        if file.axes.is_empty() {
            err("axes".into(), "a sweep needs at least one axis".into());
        }
        let mut axes = Vec::new();
        for (i, axis) in file.axes.iter().enumerate() {
            match base.resolve(&axis.target) {
                Ok(t) => axes.push((label(&axis.target), t)),
                Err(problem) => err(format!("axes[{i}].target"), format!("{problem} (in {})", base.origin)),
            }
            // Each value as the scene's own field would be checked.
            let range = axis.range.map(|(lo, hi)| [("range.0", lo), ("range.1", hi)]);
            let values = axis.values.iter().enumerate().map(|(j, &v)| (format!("values[{j}]"), v));
            let ends = range.into_iter().flatten().map(|(f, v)| (f.to_string(), v));
            for (field, v) in values.chain(ends) {
                if let Some(problem) = crate::validate::value_problem(&axis.target, v) {
                    err(format!("axes[{i}].{field}"), problem);
                }
            }
            match (file.samples, &axis.range) {
                (None, _) if axis.values.is_empty() => {
                    err(format!("axes[{i}].values"), "a grid axis needs values".into())
                }
                (Some(_), None) => err(
                    format!("axes[{i}].range"),
                    "with `samples`, every axis needs a range (lo, hi)".into(),
                ),
                (_, Some((lo, hi))) if !(lo.is_finite() && hi.is_finite() && lo <= hi) => {
                    err(format!("axes[{i}].range"), format!("must be finite with lo ≤ hi, got ({lo}, {hi})"))
                }
                _ => {}
            }
        }
        let duration = file.duration.unwrap_or(base.simulation().duration);
        if !(duration > 0.0 && duration.is_finite()) {
            err("duration".into(), format!("must be a number of seconds > 0, got {duration}"));
        }
        if file.samples == Some(0) {
            err("samples".into(), "must be ≥ 1".into());
        }
        // Count the runs before making them: a grid's size is the product of its axes.
        let count = match file.samples {
            Some(n) => Some(n),
            None => file.axes.iter().try_fold(1usize, |n, a| n.checked_mul(a.values.len())),
        };
        match count {
            Some(n) if n <= MAX_RUNS => {}
            Some(n) => err(
                if file.samples.is_some() { "samples" } else { "axes" }.into(),
                format!("{n} runs; a sweep may have at most {MAX_RUNS} (split it, or use `samples`)"),
            ),
            None => {
                err("axes".into(), format!("the grid has more runs than can be counted; at most {MAX_RUNS}"))
            }
        }
        if !errors.is_empty() {
            return Err(fail(errors));
        }
        let runs = match file.samples {
            Some(n) => {
                let mut rng = SplitMix64(file.seed);
                (0..n)
                    .map(|_| {
                        file.axes
                            .iter()
                            .map(|a| {
                                let (lo, hi) = a.range.expect("checked above");
                                lo + (hi - lo) * rng.next_unit()
                            })
                            .collect()
                    })
                    .collect()
            }
            None => file.axes.iter().fold(vec![Vec::new()], |runs: Vec<Vec<f64>>, axis| {
                runs.iter()
                    .flat_map(|run| axis.values.iter().map(move |&v| [run.as_slice(), &[v]].concat()))
                    .collect()
            }),
        };
        let physics = file.physics.unwrap_or(base.simulation().physics);
        Ok(Sweep { base, axes, runs, duration, physics })
    }

    /// The scene of run `i`.
    pub fn scene(&self, run: usize) -> Result<Scene, String> {
        self.axes
            .iter()
            .zip(&self.runs[run])
            .try_fold(self.base.clone(), |scene, ((_, target), &value)| scene.with_parameter(*target, value))
    }
}
