//! [`Session`]: one scene being simulated, what both the Python
//! `Simulation` and the environments step, with the CSV rows sampled so
//! far and an optional Rerun recording.

use std::path::Path;

use bevy_ecs::prelude::Entity;
use serpens_core::Sampler;
use serpens_cpg::{ChangeEveryUnit, ChangeParameter, NetworkSnapshot};
use serpens_model::parameter::{NamedParameter, UnitParameter};
use serpens_model::transition::TransitionShape;
use serpens_physics::{LinkPose, RobotMetrics};
use serpens_scene::Scene;
use serpens_scene::presets::{PresetKind, Source};
use serpens_sim::{Simulation, SimulationError, SimulationOptions};
use serpens_telemetry::{Recording, RecordingOptions, TelemetryPlugin};

/// A scene file's path or a preset's name, loaded as the command line does
/// (a file of that name wins); the error is the command line's message.
pub(crate) fn load_scene(scene: &str) -> Result<Scene, String> {
    let source = Source::existing(Path::new(scene), PresetKind::Scene)?;
    Scene::from_source(source).map_err(|e| e.to_string())
}

/// A parameter a change moves: one named as in a scene file, or one
/// parameter of every unit together (`Every(Frequency)`: coupled units lock
/// to a common frequency, so it moves with them all).
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Target {
    /// `Unit("yaw", Amplitude)`, `Joint("yaw", 3, Offset)`, `Coupling("pitch", "yaw", PhaseBias)`, `Mask(Midpoint)`.
    Named(NamedParameter),
    /// `Every(Frequency)`.
    EveryUnit(UnitParameter),
}

impl Target {
    /// Parse the scene files' notation, or `Every(<unit parameter>)`.
    pub(crate) fn parse(text: &str) -> Result<Target, String> {
        let text = text.trim();
        let every = text.strip_prefix("Every(").and_then(|rest| rest.strip_suffix(')'));
        let parsed = match every {
            Some(inner) => ron::from_str(inner).map(Target::EveryUnit),
            None => ron::from_str(text).map(Target::Named),
        };
        parsed.map_err(|e| {
            format!(
                "parameter `{text}`: {e} (write it as in a scene file: `Unit(\"yaw\", Amplitude)`, \
                 `Joint(\"yaw\", 3, Offset)`, `Coupling(\"pitch\", \"yaw\", PhaseBias)`, `Mask(Midpoint)`, \
                 or `Every(Frequency)` for every unit)"
            )
        })
    }

    /// The parameter's value in `scene` (a unit's: its first joint's; every
    /// unit's: the first unit's), or why it names nothing there.
    pub(crate) fn value_in(&self, scene: &Scene) -> Result<f64, String> {
        let named = match self {
            Target::Named(named) => named.clone(),
            Target::EveryUnit(parameter) => {
                let first = scene.network().units.first().ok_or("the network has no units")?;
                NamedParameter::Unit(first.name.clone(), *parameter)
            }
        };
        let target = scene.resolve(&named)?;
        scene.network().parameter(target).ok_or_else(|| format!("{named:?} names nothing in this scene"))
    }
}

/// `U.k` for every joint, in unit order then body order.
pub(crate) fn joint_names(scene: &Scene) -> Vec<String> {
    let units = &scene.network().units;
    units.iter().flat_map(|u| (0..u.joints.len()).map(move |k| format!("{}.{k}", u.name))).collect()
}

/// The curve of a change, by name: `sigmoid` (the paper's, steepness
/// `12/D` unless given), `smootherstep` or `step`.
pub(crate) fn shape(name: &str, steepness: Option<f64>) -> Result<TransitionShape, String> {
    match name {
        "sigmoid" => Ok(TransitionShape::Sigmoid { steepness }),
        "smootherstep" | "step" if steepness.is_some() => {
            Err(format!("shape `{name}`: only a sigmoid has a steepness"))
        }
        "smootherstep" => Ok(TransitionShape::Smootherstep),
        "step" => Ok(TransitionShape::Step),
        other => Err(format!("shape `{other}`: expected `sigmoid`, `smootherstep` or `step`")),
    }
}

/// The CSV rows of a run, as `serpens run --csv` writes them.
struct CsvRows {
    sampler: Sampler,
    columns: Vec<String>,
    rows: Vec<Vec<f64>>,
}

/// One scene in its simulation.
pub(crate) struct Session {
    pub(crate) scene: Scene,
    pub(crate) sim: Simulation,
    csv: Option<CsvRows>,
    recording: bool,
}

/// The robot's state at one instant, joint by joint (unit order, then body
/// order) and link by link (head first).
#[derive(Clone, Debug, Default)]
pub(crate) struct RobotState {
    pub(crate) joint_angles: Vec<f64>,
    pub(crate) joint_velocities: Vec<f64>,
    pub(crate) links: Vec<LinkPose>,
    pub(crate) com: [f64; 3],
    pub(crate) heading: f64,
    /// Mechanical work so far, `Σ |τ·q̇|·dt` (J).
    pub(crate) energy: f64,
}

impl Session {
    /// `scene` simulated (`physics`: as the scene says when `None`), its
    /// CSV rows sampled at `sample_hz` (none when `None`).
    pub(crate) fn new(scene: Scene, physics: Option<bool>, sample_hz: Option<f64>) -> Result<Self, String> {
        if let Some(hz) = sample_hz
            && !(hz > 0.0 && hz.is_finite())
        {
            return Err(format!("sample_hz = {hz}: a sampling rate is > 0 and finite"));
        }
        let sim =
            Simulation::with_options(&scene, SimulationOptions { physics }).map_err(|e| e.to_string())?;
        let csv = sample_hz.map(|hz| CsvRows {
            sampler: Sampler::new(hz),
            columns: sim.columns(),
            rows: Vec::new(),
        });
        let mut session = Self { scene, sim, csv, recording: false };
        session.sample();
        Ok(session)
    }

    /// The step `dt` (s).
    pub(crate) fn dt(&self) -> f64 {
        self.scene.simulation().dt
    }

    /// A CSV row now, if the sampler is due.
    fn sample(&mut self) {
        let (t, dt) = (self.sim.time(), self.dt());
        let Some(csv) = self.csv.as_mut() else { return };
        if csv.sampler.take(t, dt) {
            let snapshots = self.sim.snapshots();
            csv.rows.push(self.sim.row(&snapshots));
        }
    }

    /// `n` steps, sampled; the first fault ends them with its message.
    pub(crate) fn steps(&mut self, n: u64) -> Result<(), SimulationError> {
        for _ in 0..n {
            self.sim.step()?;
            self.sample();
        }
        Ok(())
    }

    /// Move `target` to `to` over `duration` s on `shape`, starting at
    /// `start` (s; `None`: now).
    pub(crate) fn change(
        &mut self,
        target: &Target,
        to: f64,
        duration: f64,
        shape: TransitionShape,
        start: Option<f64>,
    ) -> Result<(), String> {
        if !to.is_finite() {
            return Err(format!("to = {to}: a parameter's new value is finite"));
        }
        let start = start.map_or(serpens_cpg::Start::Now, serpens_cpg::Start::At);
        let root = self.sim.network(0);
        let world = self.sim.world_mut();
        let result = match target {
            Target::Named(named) => ChangeParameter::new(named.clone(), to, duration)
                .shape(shape)
                .start(start)
                .apply_to(world, root),
            Target::EveryUnit(parameter) => {
                ChangeEveryUnit::new(*parameter, to, duration).shape(shape).start(start).apply_to(world, root)
            }
        };
        result.map(|_| ()).map_err(|e| e.to_string())
    }

    /// The (first) robot's CPG state.
    pub(crate) fn snapshot(&mut self) -> NetworkSnapshot {
        self.sim.snapshot()
    }

    /// The (first) robot's body (empty without physics).
    pub(crate) fn robot_state(&self) -> RobotState {
        let joints = self.sim.joint_states();
        let metrics = self.sim.robot().and_then(|r| self.sim.world().get::<RobotMetrics>(r));
        RobotState {
            joint_angles: joints.iter().map(|j| j.angle).collect(),
            joint_velocities: joints.iter().map(|j| j.velocity).collect(),
            links: self.sim.link_poses(),
            com: metrics.map_or([f64::NAN; 3], |m| m.com),
            heading: metrics.map_or(f64::NAN, |m| m.heading),
            energy: metrics.map_or(0.0, |m| m.energy),
        }
    }

    /// The motoneurons of the (first) robot, unit by unit, head first.
    pub(crate) fn motoneurons(&self) -> Vec<Entity> {
        self.sim.layout().units.iter().flat_map(|u| u.motoneurons.iter().copied()).collect()
    }

    /// The CSV's columns (none without sampling).
    pub(crate) fn columns(&self) -> Vec<String> {
        self.csv.as_ref().map_or_else(Vec::new, |c| c.columns.clone())
    }

    /// The rows sampled so far, `t` first.
    pub(crate) fn rows(&self) -> &[Vec<f64>] {
        self.csv.as_ref().map_or(&[], |c| &c.rows)
    }

    /// Write the header and the rows sampled so far to `path` (moved into
    /// place when complete, as the command line writes its CSV).
    pub(crate) fn write_csv(&self, path: &Path) -> Result<(), String> {
        let Some(csv) = &self.csv else {
            return Err("this simulation samples no rows: create it with a sample_hz".into());
        };
        let mut file = serpens_files::OutputFile::create(path).map_err(|e| e.to_string())?;
        file.row(&csv.columns).map_err(|e| e.to_string())?;
        for row in &csv.rows {
            file.row(row).map_err(|e| e.to_string())?;
        }
        file.finish().map_err(|e| e.to_string())
    }

    /// Record Rerun telemetry from now on: to an `.rrd` `file`, to a viewer
    /// at `connect`, or both; `sample_hz` samples a second.
    pub(crate) fn record(
        &mut self,
        file: Option<std::path::PathBuf>,
        connect: Option<String>,
        sample_hz: f64,
    ) -> Result<(), String> {
        if self.recording {
            return Err("this simulation is already recording".into());
        }
        if file.is_none() && connect.is_none() {
            return Err("record needs a file, a viewer to connect to, or both".into());
        }
        if !(sample_hz > 0.0 && sample_hz.is_finite()) {
            return Err(format!("sample_hz = {sample_hz}: a sampling rate is > 0 and finite"));
        }
        let options = RecordingOptions {
            name: self.scene.name.clone(),
            file,
            connect,
            spawn: false,
            fallback_file: None,
            create_dirs: false,
            no_footer: false,
        };
        let recording = Recording::open(&options).map_err(|e| e.to_string())?;
        self.sim.record_to(TelemetryPlugin::new(recording).sample_hz(sample_hz));
        self.recording = true;
        Ok(())
    }

    /// Finish the recording (if any): the `.rrd` complete, its path.
    pub(crate) fn finish_recording(&mut self) -> Result<Option<std::path::PathBuf>, String> {
        if !std::mem::take(&mut self.recording) {
            return Ok(None);
        }
        self.sim.finish_recording().map(|f| f.file).map_err(|e| e.to_string())
    }
}

impl Drop for Session {
    /// A recording still open is finished, so its `.rrd` is whole.
    fn drop(&mut self) {
        let _ = self.finish_recording();
    }
}
