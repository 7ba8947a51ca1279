//! Cost of telemetry: the sidewinding scene (CPG + physics, 20 s simulated)
//! without telemetry, and recording to an `.rrd` file at 100 Hz. The ratio
//! of the two medians is the overhead (target ≤ 1.10); the file size per
//! simulated second is printed once.
//!
//! ```text
//! cargo bench -p serpens_benches --bench telemetry_overhead
//! ```

use std::path::{Path, PathBuf};

use divan::Bencher;
use serpens::cli::Simulation;
use serpens::scene::Scene;
use serpens::telemetry::{Recording, RecordingOptions, TelemetryPlugin};

const SIMULATED: f64 = 20.0;

fn main() {
    let rrd = scratch().join("size.rrd");
    run(Some(&rrd));
    let bytes = std::fs::metadata(&rrd).map_or(0, |m| m.len());
    println!("recording at 100 Hz: {:.1} kB per simulated second", bytes as f64 / SIMULATED / 1e3);
    divan::main();
}

fn scratch() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("serpens-telemetry-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// One run of the scene; with `rrd`, recorded there at 100 Hz.
fn run(rrd: Option<&Path>) {
    let scene = Scene::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/sidewinding.ron"))
        .expect("the preset loads");
    let mut sim = Simulation::new(&scene, true).expect("spawns");
    if let Some(path) = rrd {
        let options =
            RecordingOptions { name: scene.name.clone(), file: Some(path.into()), ..Default::default() };
        sim.record_to(Recording::open(&options).expect("file opens"), TelemetryPlugin::new(100.0));
    }
    let steps = (SIMULATED / scene.simulation().dt).round() as u64;
    for _ in 0..steps {
        sim.step().expect("steps");
    }
    sim.finish_recording().expect("recording finishes");
}

#[divan::bench(sample_count = 10, sample_size = 1)]
fn no_telemetry(bencher: Bencher) {
    bencher.bench_local(|| run(None));
}

#[divan::bench(sample_count = 10, sample_size = 1)]
fn rrd_at_100_hz(bencher: Bencher) {
    let rrd = scratch().join("bench.rrd");
    bencher.bench_local(|| run(Some(&rrd)));
}
