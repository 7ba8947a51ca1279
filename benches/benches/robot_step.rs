//! One full simulation step of the 12-joint sidewinding scene (CPG +
//! physics, no telemetry), for both joint models, against the CPG alone on
//! the same scene: the ratio is the CPG's share of a step.
//!
//! ```text
//! cargo bench -p serpens_benches --bench robot_step
//! ```
//!
//! Real-time factor = simulated seconds per wall second = (steps/s) · dt.

use std::path::Path;

use divan::Bencher;
use serpens::cli::Simulation;
use serpens::scene::Scene;

fn main() {
    divan::main();
}

/// The sidewinding preset with a joint model and solver iterations.
fn sidewinding((joints, iterations): (&str, usize)) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/sidewinding.ron");
    let text = std::fs::read_to_string(path).expect("preset exists");
    let text = text.replace(
        "joint_limit: 1.5707963267948966,",
        &format!("joint_limit: 1.5707963267948966, joints: {joints}, solver_iterations: {iterations},"),
    );
    Scene::parse(&text, "sidewinding.ron").expect("valid preset")
}

/// A simulation warmed up past the start-up mask, so the gait is running.
fn warmed(scene: &Scene, physics: bool) -> Simulation {
    let mut sim = Simulation::new(scene, physics).expect("valid scene");
    for _ in 0..480 {
        sim.step().expect("runs");
    }
    sim
}

#[divan::bench(args = [("Impulse", 4), ("Multibody", 4), ("Multibody", 1)])]
fn full_step(bencher: Bencher, model: (&str, usize)) {
    let mut sim = warmed(&sidewinding(model), true);
    bencher.bench_local(|| sim.step().expect("runs"));
}

#[divan::bench]
fn cpg_only_step(bencher: Bencher) {
    let mut sim = warmed(&sidewinding(("Impulse", 4)), false);
    bencher.bench_local(|| sim.step().expect("runs"));
}
