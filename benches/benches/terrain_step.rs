//! The cost of a step on terrain against the same gait on flat ground, side
//! by side in one run: sidewinding on flat ground (`sidewinding`) and on the
//! rough heightfield (`terrain_rough`), lateral undulation on flat ground
//! (`lateral_undulation`) and among 120 pegs (`terrain_pegs`). Each pair's
//! ratio is what the terrain costs.
//!
//! ```text
//! cargo bench -p serpens_benches --bench terrain_step
//! ```

use divan::Bencher;
use serpens::sim::Simulation;

fn main() {
    divan::main();
}

/// The preset's simulation, warmed up past the start-up mask (the gait is running).
fn warmed(preset: &str) -> Simulation {
    let scene = serpens::scene::presets::find(preset).expect("a preset").scene().expect("valid preset");
    let mut sim = Simulation::new(&scene).expect("valid scene");
    for _ in 0..960 {
        sim.step().expect("runs");
    }
    sim
}

// 100 × 20 steps (8.3 s simulated) after 4 s of warm-up: the robots stay on
// the 8 × 8 m heightfield and among the pegs.
#[divan::bench(args = ["sidewinding", "terrain_rough", "lateral_undulation", "terrain_pegs"], sample_count = 100, sample_size = 20)]
fn step(bencher: Bencher, preset: &str) {
    let mut sim = warmed(preset);
    bencher.bench_local(|| sim.step().expect("runs"));
}
