//! Optimization files: which network parameters to search, within which
//! ranges, for which objective, over which scenes (`serpens optimize`).
//!
//! ```ron
//! (
//!     scenes: ["sidewinding.ron", "terrain_rough.ron"], // relative to this file
//!     duration: 12.0,                                   // s per evaluation; default: the first scene's
//!     axes: [
//!         (target: Unit("yaw", Amplitude), range: (0.3, 1.0)),
//!         (target: Coupling("pitch", "yaw", PhaseBias), range: (0.0, 1.6)),
//!     ],
//!     // Maximised: Σ weight · term, averaged over the scenes.
//!     objective: [(SpeedAlong(1.5708), 1.0), (CostOfTransport, -0.01)],
//!     generations: 20,
//!     population: 8,     // default 4 + ⌊3 ln n⌋ for n axes
//!     sigma: 0.25,       // initial step, as a fraction of each range
//!     seed: 1,
//! )
//! ```
//!
//! The search starts from the first scene's own value of each parameter
//! (clamped into its range) and moves in range-normalised coordinates, so
//! that every axis counts alike whatever its unit.

use std::path::Path;

use serde::Deserialize;
use serpens_model::network::SpecError;
use serpens_model::network::TransitionTarget;

use crate::sweep::label;
use crate::{NamedParameter, ParameterSettings, Scene, SceneError, SceneErrors, parse_ron};

/// Most evaluations (generations × population × scenes) an optimization may ask for.
pub const MAX_EVALUATIONS: usize = 1_000_000;

/// An optimization file.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct OptimizationFile {
    /// The scenes every candidate runs in (each of one robot), relative to this file.
    pub scenes: Vec<String>,
    /// Simulated seconds per evaluation (default: the first scene's duration).
    #[serde(default)]
    pub duration: Option<f64>,
    /// The parameters searched.
    pub axes: Vec<SearchAxisSettings>,
    /// The objective, maximised: a weighted sum of terms.
    pub objective: Vec<(ObjectiveTerm, f64)>,
    /// Generations of the search (default 20).
    #[serde(default = "default_generations")]
    pub generations: usize,
    /// Candidates per generation (default `4 + ⌊3 ln n⌋`).
    #[serde(default)]
    pub population: Option<usize>,
    /// Initial step size as a fraction of each axis' range (default 0.25).
    #[serde(default = "default_sigma")]
    pub sigma: f64,
    /// Seed of the candidates.
    #[serde(default)]
    pub seed: u64,
}

fn default_generations() -> usize {
    20
}

fn default_sigma() -> f64 {
    0.25
}

/// `(target: Unit("yaw", Amplitude), range: (0.3, 1.0))`: one searched parameter.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SearchAxisSettings {
    /// The parameter, as in a transition's `target`.
    pub target: NamedParameter,
    /// The values it may take, `(lo, hi)`.
    pub range: (f64, f64),
}

/// A term of the objective, measured over a run's steady window.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
pub enum ObjectiveTerm {
    /// Speed of the centre of mass, `‖Δx‖ / Δt` (m/s), in any direction.
    Speed,
    /// Velocity of the centre of mass along the direction at this angle
    /// from +x (rad): `v · (cos a, sin a)` (m/s).
    SpeedAlong(f64),
    /// Mechanical energy per weight and distance, `E / (m g ‖Δx‖)`
    /// (dimensionless; give it a negative weight to seek efficiency).
    CostOfTransport,
    /// Rate of change of the heading (rad/s, counter-clockwise positive).
    TurnRate,
}

impl ObjectiveTerm {
    /// Its column name in the log.
    pub fn label(&self) -> String {
        match self {
            ObjectiveTerm::Speed => "speed".into(),
            ObjectiveTerm::SpeedAlong(a) => format!("speed_along({a})"),
            ObjectiveTerm::CostOfTransport => "cost_of_transport".into(),
            ObjectiveTerm::TurnRate => "turn_rate".into(),
        }
    }
}

/// One searched parameter, resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct SearchAxis {
    /// Column label (`yaw.Amplitude`).
    pub label: String,
    /// As written in the file.
    pub target: NamedParameter,
    /// The parameter in each scene, in the order of [`Optimization::scenes`].
    pub targets: Vec<TransitionTarget>,
    /// `(lo, hi)`, `lo < hi`.
    pub range: (f64, f64),
}

/// A loaded optimization: its scenes and the search.
#[derive(Clone, Debug)]
pub struct Optimization {
    /// The scenes every candidate runs in.
    pub scenes: Vec<Scene>,
    /// The parameters searched.
    pub axes: Vec<SearchAxis>,
    /// `(term, weight)`: the score is `Σ weight · term`, averaged over the scenes.
    pub objective: Vec<(ObjectiveTerm, f64)>,
    /// Simulated seconds per evaluation.
    pub duration: f64,
    /// Generations of the search.
    pub generations: usize,
    /// Candidates per generation.
    pub population: usize,
    /// Initial step size in range-normalised coordinates.
    pub sigma: f64,
    /// Seed of the candidates.
    pub seed: u64,
    /// Where the search starts: the first scene's value of each parameter,
    /// clamped into its range.
    pub start_values: Vec<f64>,
    /// The same in range-normalised coordinates (the search's first mean).
    pub start: Vec<f64>,
}

impl Optimization {
    /// Read an optimization file and its scenes; every problem is reported.
    pub fn load(path: impl AsRef<Path>) -> Result<Optimization, SceneErrors> {
        let path = path.as_ref();
        let origin = path.display().to_string();
        let fail = |errors| SceneErrors { origin: origin.clone(), errors };
        let text = crate::read_input(path).map_err(|message| fail(vec![SceneError::Io { message }]))?;
        let file: OptimizationFile = parse_ron(&text).map_err(|e| fail(vec![e]))?;
        let beside = path.parent().unwrap_or(Path::new("."));
        let mut scenes = Vec::new();
        for (i, name) in file.scenes.iter().enumerate() {
            let scene_path = beside.join(name);
            if scene_path.extension().is_none_or(|e| e != "ron") {
                return Err(fail(vec![SceneError::Semantic(SpecError {
                    path: format!("scenes[{i}]"),
                    message: format!("{}: must name a `.ron` scene file", scene_path.display()),
                })]));
            }
            scenes.push(Scene::load(scene_path)?);
        }
        Self::from_file(file, scenes, &origin)
    }

    /// An optimization preset compiled into serpens (see [`crate::presets`]);
    /// its `scenes` are the presets of those file names.
    pub fn from_preset(preset: &crate::presets::Preset) -> Result<Optimization, SceneErrors> {
        let origin = preset.origin();
        let fail = |errors| SceneErrors { origin: origin.clone(), errors };
        let file: OptimizationFile = parse_ron(preset.text).map_err(|e| fail(vec![e]))?;
        let mut scenes = Vec::new();
        for (i, name) in file.scenes.iter().enumerate() {
            let Some(scene) = crate::presets::referenced(name) else {
                return Err(fail(vec![SceneError::Semantic(SpecError {
                    path: format!("scenes[{i}]"),
                    message: format!("{name}: names no preset scene"),
                })]));
            };
            scenes.push(Scene::from_preset(scene)?);
        }
        Self::from_file(file, scenes, &origin)
    }

    /// The optimization a command names: a file, or a preset.
    pub fn from_source(source: crate::presets::Source<'_>) -> Result<Optimization, SceneErrors> {
        match source {
            crate::presets::Source::File(path) => Self::load(path),
            crate::presets::Source::Preset(preset) => Self::from_preset(preset),
        }
    }

    fn from_file(
        file: OptimizationFile,
        scenes: Vec<Scene>,
        origin: &str,
    ) -> Result<Optimization, SceneErrors> {
        let mut errors = Vec::new();
        let mut err =
            |path: String, message: String| errors.push(SceneError::Semantic(SpecError { path, message }));
        if scenes.is_empty() {
            err("scenes".into(), "an optimization needs at least one scene".into());
        }
        for (i, scene) in scenes.iter().enumerate() {
            if scene.robots().len() > 1 {
                err(
                    format!("scenes[{i}]"),
                    scene.several_robots("an optimization varies scenes of one robot"),
                );
            }
        }
        if file.axes.is_empty() {
            err("axes".into(), "an optimization needs at least one axis".into());
        }
        let mut axes = Vec::new();
        for (i, axis) in file.axes.iter().enumerate() {
            let targets: Vec<Option<TransitionTarget>> = scenes
                .iter()
                .map(|scene| match scene.resolve(&axis.target) {
                    Ok(target) => Some(target),
                    Err(problem) => {
                        err(format!("axes[{i}].target"), format!("{problem} (in {})", scene.origin));
                        None
                    }
                })
                .collect();
            let (lo, hi) = axis.range;
            for (field, v) in [("range.0", lo), ("range.1", hi)] {
                if let Some(problem) = crate::validate::value_problem(&axis.target, v) {
                    err(format!("axes[{i}].{field}"), problem);
                }
            }
            if !(lo < hi) {
                err(format!("axes[{i}].range"), format!("must have lo < hi, got ({lo}, {hi})"));
            }
            axes.push(SearchAxis {
                label: label(&axis.target),
                target: axis.target.clone(),
                targets: targets.into_iter().flatten().collect(),
                range: axis.range,
            });
        }
        if file.objective.is_empty() {
            err("objective".into(), "name at least one term, e.g. [(Speed, 1.0)]".into());
        }
        for (i, (term, weight)) in file.objective.iter().enumerate() {
            if !weight.is_finite() || *weight == 0.0 {
                err(
                    format!("objective[{i}].1"),
                    format!("a weight must be a finite number ≠ 0, got {weight}"),
                );
            }
            if let ObjectiveTerm::SpeedAlong(a) = term
                && !a.is_finite()
            {
                err(format!("objective[{i}].0"), format!("the direction must be a finite angle, got {a}"));
            }
        }
        let duration = file.duration.or(scenes.first().map(|s| s.simulation().duration)).unwrap_or(0.0);
        if !(duration > 0.0 && duration.is_finite()) {
            err("duration".into(), format!("must be a number of seconds > 0, got {duration}"));
        }
        if !(1..=10_000).contains(&file.generations) {
            err("generations".into(), format!("must be 1 … 10000, got {}", file.generations));
        }
        if let Some(p) = file.population
            && !(2..=10_000).contains(&p)
        {
            err("population".into(), format!("must be 2 … 10000, got {p}"));
        }
        if !(file.sigma > 0.0 && file.sigma <= 1.0) {
            err(
                "sigma".into(),
                format!("must be > 0 and ≤ 1 (a fraction of each range), got {}", file.sigma),
            );
        }
        let population = file.population.unwrap_or(serpens_optimize::default_population(file.axes.len()));
        let evaluations = file.generations.saturating_mul(population).saturating_mul(scenes.len());
        if evaluations > MAX_EVALUATIONS {
            err(
                "generations".into(),
                format!(
                    "{evaluations} evaluations (generations × population × scenes); at most {MAX_EVALUATIONS}"
                ),
            );
        }
        if !errors.is_empty() {
            return Err(SceneErrors { origin: origin.to_string(), errors });
        }
        let start_values: Vec<f64> = axes
            .iter()
            .map(|a| {
                let (lo, hi) = a.range;
                scenes[0].network().parameter(a.targets[0]).unwrap_or((lo + hi) / 2.0).clamp(lo, hi)
            })
            .collect();
        // Mapped back, these need not give the same bits (on rough ground one
        // ulp of a lag moves the speed by tenths of a percent): the start is
        // evaluated at `start_values` themselves.
        let start =
            axes.iter().zip(&start_values).map(|(a, v)| (v - a.range.0) / (a.range.1 - a.range.0)).collect();
        Ok(Optimization {
            scenes,
            axes,
            objective: file.objective,
            duration,
            generations: file.generations,
            population,
            sigma: file.sigma,
            seed: file.seed,
            start_values,
            start,
        })
    }

    /// The parameter values at range-normalised coordinates `unit` (each in `[0, 1]`).
    pub fn values(&self, unit: &[f64]) -> Vec<f64> {
        self.axes.iter().zip(unit).map(|(a, u)| a.range.0 + (a.range.1 - a.range.0) * u).collect()
    }

    /// Scene `k` with the parameters set to `values`.
    pub fn scene(&self, k: usize, values: &[f64]) -> Result<Scene, String> {
        self.axes.iter().zip(values).try_fold(self.scenes[k].clone(), |scene, (axis, &value)| {
            scene.with_parameter(axis.targets[k], value)
        })
    }

    /// `values` as a scene's `parameters` field.
    pub fn parameters(&self, values: &[f64]) -> Vec<ParameterSettings> {
        self.axes
            .iter()
            .zip(values)
            .map(|(a, &value)| ParameterSettings { target: a.target.clone(), value })
            .collect()
    }
}
