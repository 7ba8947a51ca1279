//! Cost of closing the loop: one step of sidewinding open loop, and of the
//! same robot holding its heading (body sensors every step, a PI update and
//! twelve transitions once a second, ground contact on every link). The
//! ratio of the medians is the feedback's share (target ≤ 1.10). Likewise
//! lateral undulation open loop against the same gait with torque phase
//! feedback on its six yaw joints (a filter and a `PhaseInput` per joint per
//! step, and the kernel's stability bound recomputed as the inputs move).
//!
//! ```text
//! cargo bench -p serpens_benches --bench feedback_step
//! ```

use std::path::Path;

use divan::Bencher;
use serpens::feedback::GroundContact;
use serpens::scene::Scene;
use serpens::sim::Simulation;

fn main() {
    divan::main();
}

fn warmed(name: &str, contacts: bool) -> Simulation {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../scenes/{name}.ron"));
    let scene = Scene::load(&path).expect("preset loads");
    let mut sim = Simulation::new(&scene).expect("valid scene");
    if contacts {
        let links = sim
            .world()
            .get::<serpens::physics::RobotLinks>(sim.robot().expect("robot"))
            .expect("robot")
            .entities()
            .to_vec();
        for link in links {
            sim.world_mut().entity_mut(link).insert(GroundContact::default());
        }
    }
    // Past the start-up mask and the controller's first updates.
    for _ in 0..(6 * 240) {
        sim.step().expect("runs");
    }
    sim
}

#[divan::bench(sample_count = 200)]
fn open_loop(bencher: Bencher) {
    let mut sim = warmed("sidewinding", false);
    bencher.bench_local(|| sim.step().expect("runs"));
}

#[divan::bench(sample_count = 200)]
fn heading_hold_with_contacts(bencher: Bencher) {
    let mut sim = warmed("sidewinding_heading_hold", true);
    bencher.bench_local(|| sim.step().expect("runs"));
}

#[divan::bench(sample_count = 200)]
fn undulation_open_loop(bencher: Bencher) {
    let mut sim = warmed("lateral_undulation", false);
    bencher.bench_local(|| sim.step().expect("runs"));
}

#[divan::bench(sample_count = 200)]
fn undulation_torque_phase_feedback(bencher: Bencher) {
    let mut sim = warmed("lateral_undulation_torque_feedback", false);
    bencher.bench_local(|| sim.step().expect("runs"));
}
