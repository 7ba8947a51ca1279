//! `serpens.Simulation`: a scene stepped from Python, its state as NumPy
//! arrays.

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::SimulationError;
use crate::session::{Session, Target, joint_names, load_scene, shape};

/// A scene (a file or a preset's name) in its simulation: the CPG and, with
/// physics, the robot on its terrain. Stepping releases the GIL.
///
/// >>> sim = serpens.Simulation("sidewinding")
/// >>> sim.run(2.0)
/// >>> sim.com            # numpy array (3,), metres, z up
#[pyclass(name = "Simulation", module = "serpens")]
pub(crate) struct PySimulation {
    session: Session,
}

/// A bad input's message as Python's `ValueError`.
pub(crate) fn bad_input(message: String) -> PyErr {
    PyValueError::new_err(message)
}

/// A fault of the run (the CPG or the physics diverged) as `serpens.SimulationError`.
pub(crate) fn fault(e: serpens_sim::SimulationError) -> PyErr {
    SimulationError::new_err(e.to_string())
}

/// `values` as a one-dimensional array.
fn array1<'py>(py: Python<'py>, values: Vec<f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_vec(py, values)
}

/// `rows` of `width` values each as a two-dimensional array.
fn array2<'py>(py: Python<'py>, values: Vec<f64>, width: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let rows = values.len() / width.max(1);
    PyArray1::from_vec(py, values).reshape([rows, width])
}

impl PySimulation {
    /// The CPG's state now, unit by unit through `values`, as one array.
    fn of_units<'py, I: IntoIterator<Item = f64>>(
        &mut self,
        py: Python<'py>,
        values: impl Fn(serpens_cpg::UnitSnapshot) -> I,
    ) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.session.snapshot().units.into_iter().flat_map(values).collect())
    }
}

#[pymethods]
impl PySimulation {
    /// `scene`: a scene file or a preset's name (`serpens list`); `physics`:
    /// `None` as the scene says, `False` the CPG alone; `sample_hz`: the
    /// rate of the rows `to_csv` writes (`None`: no rows kept).
    #[new]
    #[pyo3(signature = (scene, *, physics = None, sample_hz = Some(100.0)))]
    fn new(scene: &str, physics: Option<bool>, sample_hz: Option<f64>) -> PyResult<Self> {
        let scene = load_scene(scene).map_err(bad_input)?;
        Ok(Self { session: Session::new(scene, physics, sample_hz).map_err(bad_input)? })
    }

    /// `n` steps of `dt`, without the GIL. A fault raises
    /// `serpens.SimulationError` with the command line's message.
    #[pyo3(signature = (n = 1))]
    fn step(&mut self, py: Python<'_>, n: u64) -> PyResult<()> {
        let session = &mut self.session;
        py.detach(|| session.steps(n)).map_err(fault)
    }

    /// Run for `seconds` (`⌈seconds/dt⌉` steps), without the GIL.
    fn run(&mut self, py: Python<'_>, seconds: f64) -> PyResult<()> {
        if !(seconds >= 0.0 && seconds.is_finite()) {
            return Err(bad_input(format!("run({seconds}): a duration is ≥ 0 s and finite")));
        }
        let n = if seconds == 0.0 { 0 } else { serpens_sim::step_count(seconds, self.session.dt()) };
        self.step(py, n)
    }

    /// Move a network parameter to `to` over `duration` s, as a scene's
    /// transition does. `parameter` is written as in a scene file
    /// (`'Unit("yaw", Amplitude)'`, `'Joint("yaw", 3, Offset)'`,
    /// `'Coupling("pitch", "yaw", PhaseBias)'`, `'Mask(Midpoint)'`) or
    /// `'Every(Frequency)'`; `shape`: `"sigmoid"` (steepness `12/D` unless
    /// given), `"smootherstep"` or `"step"`; `start`: the time it starts (s, default now).
    #[pyo3(signature = (parameter, to, duration = 1.0, *, shape = "sigmoid", steepness = None, start = None))]
    fn set_parameter(
        &mut self,
        parameter: &str,
        to: f64,
        duration: f64,
        shape: &str,
        steepness: Option<f64>,
        start: Option<f64>,
    ) -> PyResult<()> {
        let target = Target::parse(parameter).map_err(bad_input)?;
        let shape = self::shape(shape, steepness).map_err(bad_input)?;
        self.session.change(&target, to, duration, shape, start).map_err(bad_input)
    }

    /// The value a parameter has in the scene (before any change).
    fn scene_parameter(&self, parameter: &str) -> PyResult<f64> {
        let target = Target::parse(parameter).map_err(bad_input)?;
        target.value_in(&self.session.scene).map_err(bad_input)
    }

    /// Write the rows sampled so far as `serpens run --csv` writes them
    /// (same columns, same numbers), atomically.
    fn to_csv(&self, path: std::path::PathBuf) -> PyResult<()> {
        self.session.write_csv(&path).map_err(bad_input)
    }

    /// Record Rerun telemetry from now on, to an `.rrd` file and/or a viewer
    /// (`connect`: its URL, e.g. `"rerun+http://127.0.0.1:9876/proxy"`).
    /// `close()` (or the end of the simulation) finishes the recording.
    #[pyo3(signature = (path = None, *, connect = None, sample_hz = 100.0))]
    fn record(
        &mut self,
        path: Option<std::path::PathBuf>,
        connect: Option<String>,
        sample_hz: f64,
    ) -> PyResult<()> {
        self.session.record(path, connect, sample_hz).map_err(bad_input)
    }

    /// Finish the recording, if any; returns the `.rrd` written (or `None`).
    fn close(&mut self) -> PyResult<Option<std::path::PathBuf>> {
        self.session.finish_recording().map_err(bad_input)
    }

    /// Simulated time (s).
    #[getter]
    fn time(&self) -> f64 {
        self.session.sim.time()
    }

    /// The step (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.session.dt()
    }

    /// The scene's name.
    #[getter]
    fn name(&self) -> String {
        self.session.scene.name.clone()
    }

    /// The CSV's columns (`t`, `rgl.U.theta`, …), as `to_csv` writes them.
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.session.columns()
    }

    /// The rows sampled so far, `(rows, columns)`.
    #[getter]
    fn rows<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let width = self.session.columns().len();
        array2(py, self.session.rows().concat(), width)
    }

    /// The joints' names, `U.k` (unit, index in the unit), in the order of every joint array.
    #[getter]
    fn joints(&self) -> Vec<String> {
        joint_names(&self.session.scene)
    }

    /// Joint angles `q` (rad).
    #[getter]
    fn joint_angles<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.session.sim.joint_states().iter().map(|j| j.angle).collect())
    }

    /// Joint velocities `q̇` (rad/s), at the end of the step.
    #[getter]
    fn joint_velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.session.sim.joint_states().iter().map(|j| j.velocity).collect())
    }

    /// Joint motor torques (N·m).
    #[getter]
    fn joint_torques<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.session.sim.joint_states().iter().map(|j| j.torque).collect())
    }

    /// The CPG's masked joint commands `u` (rad).
    #[getter]
    fn commands<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.of_units(py, |u| u.commands)
    }

    /// The motoneurons' outputs `y` (rad).
    #[getter]
    fn outputs<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.of_units(py, |u| u.outputs)
    }

    /// The rhythm neurons' phases `θ_R` (rad, unwrapped), one per unit.
    #[getter]
    fn rhythm_phases<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.of_units(py, |u| [u.rhythm_phase])
    }

    /// The pattern neurons' phases `θ_P` (rad, unwrapped), one per joint.
    #[getter]
    fn pattern_phases<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.of_units(py, |u| u.pattern_phases)
    }

    /// Link poses, head first, `(links, 7)`: `x y z` (m), `qw qx qy qz`.
    #[getter]
    fn link_poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let links = self.session.robot_state().links;
        let values = links.iter().flat_map(|l| {
            let [qx, qy, qz, qw] = l.rotation;
            l.translation.into_iter().chain([qw, qx, qy, qz])
        });
        array2(py, values.collect(), 7)
    }

    /// Link velocities, head first, `(links, 6)`: `vx vy vz` (m/s), `wx wy wz` (rad/s).
    #[getter]
    fn link_velocities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let links = self.session.robot_state().links;
        let values = links.iter().flat_map(|l| l.linear_velocity.into_iter().chain(l.angular_velocity));
        array2(py, values.collect(), 6)
    }

    /// The centre of mass (m, z up).
    #[getter]
    fn com<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.session.robot_state().com.to_vec())
    }

    /// The heading (rad, unwrapped): of the vector from the last link to the first.
    #[getter]
    fn heading(&self) -> f64 {
        self.session.robot_state().heading
    }

    /// Mechanical work of the joints so far, `Σ |τ·q̇|·dt` (J).
    #[getter]
    fn energy(&self) -> f64 {
        self.session.robot_state().energy
    }

    fn __repr__(&self) -> String {
        format!("Simulation({:?}, t = {} s)", self.session.scene.name, self.session.sim.time())
    }
}
