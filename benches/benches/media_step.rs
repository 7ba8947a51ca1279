//! The cost of a step in water, mud and on a friction patch against the
//! same gait on dry ground, side by side in one run: sidewinding dry
//! (`dry`), wholly under water (`deep_water`: every link in one region,
//! immersed without clipping), in water 3 cm deep (`shallow_water`: every
//! link cut at the surface, 6 × 6 columns each), in 2 cm of mud (`mud`), and
//! on ground that is one friction patch (`friction_patch`: rapier's contact
//! hook on every ground contact). Each ratio to `dry` is what the medium costs.
//!
//! ```text
//! cargo bench -p serpens_benches --bench media_step
//! ```

use divan::Bencher;
use serpens::sim::Simulation;

fn main() {
    divan::main();
}

/// The sidewinding preset in `media`, warmed up past the start-up mask.
fn warmed(media: &str) -> Simulation {
    let preset = serpens::scene::presets::find("sidewinding").expect("a preset");
    let text = preset.text.trim_end().trim_end_matches(')');
    let scene = serpens::scene::Scene::parse(&format!("{text}    media: [{media}],\n)\n"), preset.file)
        .expect("valid scene");
    let mut sim = Simulation::new(&scene).expect("valid scene");
    for _ in 0..960 {
        sim.step().expect("runs");
    }
    sim
}

const MEDIA: [(&str, &str); 5] = [
    ("dry", ""),
    ("deep_water", "(region: Below(level: 1.0), medium: Water(density: 500.0))"),
    ("shallow_water", "(region: Below(level: 0.03), medium: Water())"),
    ("mud", "(region: Box(min: (-50.0, -50.0, -1.0), max: (50.0, 50.0, 0.02)), medium: Mud())"),
    ("friction_patch", "(region: Everywhere, medium: Friction(coefficient: 0.8))"),
];

#[divan::bench(args = ["dry", "deep_water", "shallow_water", "mud", "friction_patch"], sample_count = 100, sample_size = 20)]
fn step(bencher: Bencher, medium: &str) {
    let media = MEDIA.iter().find(|(name, _)| *name == medium).expect("a medium").1;
    let mut sim = warmed(media);
    bencher.bench_local(|| sim.step().expect("runs"));
}
