//! One full simulation step of the 12-joint sidewinding scene (CPG +
//! physics, no telemetry) for the joint models and solver settings of the
//! README's joint-model table, against the CPG alone on the same scene: the
//! ratio is the CPG's share of a step.
//!
//! ```text
//! cargo bench -p serpens_benches --bench robot_step
//! ```
//!
//! Real-time factor = simulated seconds per wall second = (steps/s) · dt.
//! (`serpens run SCENE --timing` measures the same loop from the command
//! line; `benches/mujoco_compare.py timing` sets it against MuJoCo.)

use std::path::Path;

use divan::Bencher;
use serpens::scene::Scene;
use serpens::sim::{Simulation, SimulationOptions};

fn main() {
    divan::main();
}

/// The sidewinding preset with these fields added to its body.
fn sidewinding(body_fields: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/sidewinding.ron");
    let text = std::fs::read_to_string(path).expect("preset exists");
    let text = text.replace("    body: (\n", &format!("    body: ({body_fields}\n"));
    Scene::parse(&text, "sidewinding.ron").expect("valid preset")
}

/// A simulation warmed up past the start-up mask, so the gait is running.
fn warmed(scene: &Scene, physics: bool) -> Simulation {
    let mut sim =
        Simulation::with_options(scene, SimulationOptions::default().physics(physics)).expect("valid scene");
    for _ in 0..480 {
        sim.step().expect("runs");
    }
    sim
}

#[divan::bench(args = [
    "",                                              // the default: multibody, 1 substep, 4 sweeps
    "solver_iterations: 2,",                         // twice the substeps
    "pgs_iterations: 1,",                            // one sweep (not converged)
    "joints: Impulse, solver_iterations: 4,",        // impulse joints (not converged)
])]
fn full_step(bencher: Bencher, body_fields: &str) {
    let mut sim = warmed(&sidewinding(body_fields), true);
    bencher.bench_local(|| sim.step().expect("runs"));
}

#[divan::bench]
fn cpg_only_step(bencher: Bencher) {
    let mut sim = warmed(&sidewinding(""), false);
    bencher.bench_local(|| sim.step().expect("runs"));
}
