//! The environments' Python classes: `EnvSpec` (the definition),
//! `Environment` (one world) and `EnvironmentBatch` (N worlds stepped
//! across threads in one call, with Gymnasium's next-step autoreset). The
//! Gymnasium classes of `serpens.gym` are thin wrappers over these.

use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use rayon::prelude::*;
use serpens_model::random::{SplitMix64, mix};

use crate::environment::{ActionMode, EnvSpec, Episode, Reward, Transition, default_cpg_action};
use crate::session::load_scene;
use crate::simulation::bad_input;

/// An environment's definition: a scene with physics, its action,
/// observation and reward (see `serpens.gym` for each).
#[pyclass(name = "EnvSpec", module = "serpens", frozen)]
pub(crate) struct PyEnvSpec {
    pub(crate) spec: EnvSpec,
}

#[pymethods]
impl PyEnvSpec {
    #[new]
    #[pyo3(signature = (
        scene, *, control_dt = 0.1, action = "cpg", parameters = None, observe_phases = false,
        target_heading = None, forward_weight = 1.0, energy_weight = 0.01, reset_noise = 0.1,
        episode_seconds = 20.0
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        scene: &str,
        control_dt: f64,
        action: &str,
        parameters: Option<Vec<(String, f64, f64)>>,
        observe_phases: bool,
        target_heading: Option<f64>,
        forward_weight: f64,
        energy_weight: f64,
        reset_noise: f64,
        episode_seconds: f64,
    ) -> PyResult<Self> {
        let scene = load_scene(scene).map_err(bad_input)?;
        let origin = scene.origin.clone();
        if !scene.simulation().physics {
            return Err(bad_input(format!(
                "{origin}: an environment needs a scene with physics (simulation.physics: true)"
            )));
        }
        if scene.robots().len() != 1 {
            return Err(bad_input(format!(
                "{origin}: an environment drives one robot; this scene has {}",
                scene.robots().len()
            )));
        }
        let positive = |name: &str, v: f64| {
            if v > 0.0 && v.is_finite() {
                Ok(v)
            } else {
                Err(bad_input(format!("{name} = {v}: must be > 0 and finite")))
            }
        };
        let dt = scene.simulation().dt;
        let steps_per_control = (positive("control_dt", control_dt)? / dt).round().max(1.0) as u64;
        let episode_steps =
            (positive("episode_seconds", episode_seconds)? / control_dt).round().max(1.0) as u64;
        for (name, v) in [
            ("forward_weight", forward_weight),
            ("energy_weight", energy_weight),
            ("reset_noise", reset_noise),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(bad_input(format!("{name} = {v}: must be ≥ 0 and finite")));
            }
        }
        if target_heading.is_some_and(|h| !h.is_finite()) {
            return Err(bad_input("target_heading must be finite (rad from +x) or None".into()));
        }
        let action = match action {
            "cpg" => {
                let axes = match parameters {
                    Some(axes) => axes,
                    None => default_cpg_action(&scene).map_err(bad_input)?,
                };
                EnvSpec::cpg_action(&scene, &axes).map_err(|e| bad_input(format!("{origin}: {e}")))?
            }
            "joints" if parameters.is_some() => {
                return Err(bad_input(
                    "parameters choose the CPG action's axes; action = \"joints\" has none".into(),
                ));
            }
            "joints" => {
                ActionMode::Joints { limit: scene.body().joint_limit, joints: scene.network().joint_count() }
            }
            other => return Err(bad_input(format!("action = {other:?}: expected \"cpg\" or \"joints\""))),
        };
        let reward = Reward { forward_weight, energy_weight, target_heading };
        let spec =
            EnvSpec { scene, steps_per_control, action, observe_phases, reward, reset_noise, episode_steps };
        Ok(Self { spec })
    }

    /// The action's names (`Unit("yaw", Amplitude)`, … or `joint.U.k.target`).
    #[getter]
    fn action_names(&self) -> Vec<String> {
        self.spec.action_bounds().0
    }

    /// The action's lower bounds.
    #[getter]
    fn action_low<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.spec.action_bounds().1)
    }

    /// The action's upper bounds.
    #[getter]
    fn action_high<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.spec.action_bounds().2)
    }

    /// The action that keeps the scene's own gait.
    #[getter]
    fn scene_action<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.spec.scene_action())
    }

    /// The observation's names, in order.
    #[getter]
    fn observation_names(&self) -> Vec<String> {
        self.spec.observation_names()
    }

    /// The control step (s): a whole number of physics steps.
    #[getter]
    fn control_dt(&self) -> f64 {
        self.spec.steps_per_control as f64 * self.spec.scene.simulation().dt
    }

    /// The physics step (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.spec.scene.simulation().dt
    }

    /// Control steps per episode.
    #[getter]
    fn episode_steps(&self) -> u64 {
        self.spec.episode_steps
    }

    /// The scene's name.
    #[getter]
    fn scene_name(&self) -> String {
        self.spec.scene.name.clone()
    }
}

/// What a step returns to Python: `(observation, reward, terminated, truncated, fault)`.
type Step<'py> = (Bound<'py, PyArray1<f64>>, f64, bool, bool, Option<String>);

/// One world of an [`PyEnvSpec`].
#[pyclass(name = "Environment", module = "serpens")]
pub(crate) struct PyEnvironment {
    spec: Py<PyEnvSpec>,
    episode: Option<Episode>,
}

impl PyEnvironment {
    fn episode(&mut self) -> PyResult<&mut Episode> {
        self.episode.as_mut().ok_or_else(|| pyo3::exceptions::PyRuntimeError::new_err("reset() first"))
    }
}

#[pymethods]
impl PyEnvironment {
    #[new]
    fn new(spec: Py<PyEnvSpec>) -> Self {
        Self { spec, episode: None }
    }

    /// A new episode, its start drawn from `seed`; its first observation.
    fn reset<'py>(&mut self, py: Python<'py>, seed: u64) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let spec = &self.spec.get().spec;
        // The old world first: its recording finishes before a new one opens.
        self.episode = None;
        let episode = Episode::new(spec, seed).map_err(bad_input)?;
        let observation = PyArray1::from_slice(py, episode.observation());
        self.episode = Some(episode);
        Ok(observation)
    }

    /// One control step with `action`, without the GIL.
    fn step<'py>(&mut self, py: Python<'py>, action: PyReadonlyArray1<'py, f64>) -> PyResult<Step<'py>> {
        let action = action.as_slice()?.to_vec();
        self.spec.get().spec.check_action(&action).map_err(bad_input)?;
        let spec = self.spec.clone_ref(py);
        let episode = self.episode()?;
        let t = py.detach(|| episode.step(&spec.get().spec, &action));
        Ok((PyArray1::from_vec(py, t.observation), t.reward, t.terminated, t.truncated, t.fault))
    }

    /// The links drawn on the CPU, a top and a side view: `(height, width, 3)` uint8.
    #[pyo3(signature = (width = 640, height = 320))]
    fn render_rgb<'py>(
        &mut self,
        py: Python<'py>,
        width: u32,
        height: u32,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        if !(16..=8192).contains(&width) || !(16..=8192).contains(&height) {
            return Err(bad_input(format!(
                "a frame of {width} × {height}: each side from 16 to 8192 pixels"
            )));
        }
        let boxes = self.episode()?.link_boxes();
        let pixels = serpens_plot::body_view_rgb(&boxes, 0, width, height);
        PyArray1::from_vec(py, pixels).reshape([height as usize, width as usize, 3])
    }

    /// Record this episode's telemetry (see `Simulation.record`).
    #[pyo3(signature = (path = None, *, connect = None, sample_hz = 30.0))]
    fn record(
        &mut self,
        path: Option<std::path::PathBuf>,
        connect: Option<String>,
        sample_hz: f64,
    ) -> PyResult<()> {
        self.episode()?.session.record(path, connect, sample_hz).map_err(bad_input)
    }

    /// Finish the episode's recording, if any.
    fn close(&mut self) -> PyResult<Option<std::path::PathBuf>> {
        match self.episode.as_mut() {
            Some(e) => e.session.finish_recording().map_err(bad_input),
            None => Ok(None),
        }
    }

    /// The episode's simulated time (s).
    #[getter]
    fn time(&self) -> f64 {
        self.episode.as_ref().map_or(0.0, |e| e.session.sim.time())
    }
}

/// N worlds of one [`PyEnvSpec`], stepped across `threads` threads.
#[pyclass(name = "EnvironmentBatch", module = "serpens")]
pub(crate) struct PyEnvironmentBatch {
    spec: Py<PyEnvSpec>,
    worlds: Vec<World>,
    threads: usize,
    pool: rayon::ThreadPool,
}

/// One world of a batch: its episode and the stream of its next episodes' seeds.
struct World {
    episode: Option<Episode>,
    seeds: SplitMix64,
}

/// What a batch step returns: observations, rewards, terminated, truncated, faults.
type BatchStep<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
    Vec<Option<String>>,
);

impl World {
    /// A new episode from `seed`; later autoresets draw from a stream it seeds.
    fn reset(&mut self, spec: &EnvSpec, seed: u64) -> Result<(), String> {
        self.episode = None;
        self.seeds = SplitMix64(mix(seed));
        self.episode = Some(Episode::new(spec, seed)?);
        Ok(())
    }

    /// One step; an episode that ended the step before starts anew instead
    /// (Gymnasium's next-step autoreset: reward 0, neither flag set).
    fn step(&mut self, spec: &EnvSpec, action: &[f64]) -> Result<Transition, String> {
        let episode = self.episode.as_mut().ok_or("reset() first")?;
        if episode.ended {
            let seed = self.seeds.next_u64();
            self.episode = None;
            let episode = Episode::new(spec, seed)?;
            let observation = episode.observation().to_vec();
            self.episode = Some(episode);
            return Ok(Transition {
                observation,
                reward: 0.0,
                terminated: false,
                truncated: false,
                fault: None,
            });
        }
        Ok(episode.step(spec, action))
    }
}

impl PyEnvironmentBatch {
    /// `work` on every world with its index, in the batch's worker pool
    /// (threads that outlive a call, so that the scheduler has spread them
    /// over the cores when the next call comes: threads spawned per call
    /// often started on the caller's core and ran a 5 ms step side by side
    /// with it, 1.0× to 1.8× from one call to the next).
    /// One thread steps the worlds on the calling thread, without the hand-off.
    fn each<T: Send>(&mut self, work: impl Fn(usize, &mut World) -> T + Sync) -> Vec<T> {
        let (pool, worlds) = (&self.pool, &mut self.worlds);
        if self.threads == 1 {
            return worlds.iter_mut().enumerate().map(|(i, w)| work(i, w)).collect();
        }
        pool.install(|| worlds.par_iter_mut().enumerate().map(|(i, w)| work(i, w)).collect())
    }

    /// The observations of every world, `(N, observation)`.
    fn observations<'py>(&self, py: Python<'py>, rows: Vec<Vec<f64>>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let width = rows.first().map_or(0, Vec::len);
        PyArray1::from_vec(py, rows.concat()).reshape([self.worlds.len(), width])
    }
}

#[pymethods]
impl PyEnvironmentBatch {
    /// `num_envs` worlds; `threads`: how many step them (default: the
    /// machine's parallelism, at most `num_envs`).
    #[new]
    #[pyo3(signature = (spec, num_envs, threads = None))]
    fn new(spec: Py<PyEnvSpec>, num_envs: usize, threads: Option<usize>) -> PyResult<Self> {
        if num_envs == 0 {
            return Err(bad_input("num_envs = 0: a batch has at least one world".into()));
        }
        if threads == Some(0) {
            return Err(bad_input("threads = 0: at least one thread steps the worlds".into()));
        }
        let threads = threads
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
            .min(num_envs);
        let worlds = (0..num_envs).map(|_| World { episode: None, seeds: SplitMix64(0) }).collect();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("serpens-batch-{i}"))
            .build()
            .map_err(|e| {
                pyo3::exceptions::PyRuntimeError::new_err(format!("the batch's {threads} threads: {e}"))
            })?;
        Ok(Self { spec, worlds, threads, pool })
    }

    /// Every world anew, world `i` from `seeds[i]`; the observations `(N, observation)`.
    fn reset<'py>(&mut self, py: Python<'py>, seeds: Vec<u64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        if seeds.len() != self.worlds.len() {
            return Err(bad_input(format!("{} seeds for {} worlds", seeds.len(), self.worlds.len())));
        }
        let spec = self.spec.clone_ref(py);
        let spec = &spec.get().spec;
        let results = py.detach(|| {
            self.each(|i, world| {
                world.reset(spec, seeds[i]).map(|()| world.episode.as_ref().map(|e| e.observation().to_vec()))
            })
        });
        let rows =
            results.into_iter().map(|r| r.map(Option::unwrap_or_default)).collect::<Result<Vec<_>, _>>();
        self.observations(py, rows.map_err(bad_input)?)
    }

    /// One control step of every world with its row of `actions` `(N, action)`, without the GIL.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<BatchStep<'py>> {
        let actions = actions.as_array();
        if actions.nrows() != self.worlds.len() {
            return Err(bad_input(format!(
                "{} rows of actions for {} worlds",
                actions.nrows(),
                self.worlds.len()
            )));
        }
        let rows: Vec<Vec<f64>> = actions.rows().into_iter().map(|r| r.to_vec()).collect();
        for (i, row) in rows.iter().enumerate() {
            self.spec.get().spec.check_action(row).map_err(|e| bad_input(format!("world {i}: {e}")))?;
        }
        let spec = self.spec.clone_ref(py);
        let spec = &spec.get().spec;
        let results = py.detach(|| self.each(|i, world| world.step(spec, &rows[i])));
        let steps = results.into_iter().collect::<Result<Vec<_>, _>>().map_err(bad_input)?;
        let rewards = PyArray1::from_vec(py, steps.iter().map(|s| s.reward).collect());
        let terminated = PyArray1::from_vec(py, steps.iter().map(|s| s.terminated).collect());
        let truncated = PyArray1::from_vec(py, steps.iter().map(|s| s.truncated).collect());
        let faults = steps.iter().map(|s| s.fault.clone()).collect();
        let observations = self.observations(py, steps.into_iter().map(|s| s.observation).collect())?;
        Ok((observations, rewards, terminated, truncated, faults))
    }

    /// How many worlds.
    #[getter]
    fn num_envs(&self) -> usize {
        self.worlds.len()
    }

    /// How many threads step them.
    #[getter]
    fn threads(&self) -> usize {
        self.threads
    }
}
