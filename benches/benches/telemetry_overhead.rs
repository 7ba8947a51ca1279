//! Cost of telemetry: the sidewinding scene (CPG + physics, 20 s simulated)
//! without telemetry, and recording to an `.rrd` file at 100 Hz. The ratio
//! of the two medians is the overhead (target ≤ 1.10); the file size per
//! simulated second is printed once. Because the load of a shared machine
//! drifts between divan's two series, `main` first times the two runs in
//! alternating pairs and prints the median of the per-pair ratios
//! (`SERPENS_PAIRS`, default 8; 0 skips it).
//!
//! ```text
//! cargo bench -p serpens_benches --bench telemetry_overhead
//! ```

use std::path::{Path, PathBuf};

use divan::Bencher;
use serpens::scene::Scene;
use serpens::sim::Simulation;
use serpens::telemetry::{Recording, RecordingOptions, TelemetryPlugin};

const SIMULATED: f64 = 20.0;

fn main() {
    let rrd = scratch().join("size.rrd");
    run(Some(&rrd));
    let bytes = std::fs::metadata(&rrd).map_or(0, |m| m.len());
    println!("recording at 100 Hz: {:.1} kB per simulated second", bytes as f64 / SIMULATED / 1e3);
    let pairs: usize = std::env::var("SERPENS_PAIRS").ok().and_then(|n| n.parse().ok()).unwrap_or(8);
    if pairs > 0 {
        let timed = |rrd: Option<&Path>| {
            let started = std::time::Instant::now();
            run(rrd);
            started.elapsed().as_secs_f64()
        };
        let mut ratios: Vec<f64> = (0..pairs)
            .map(|i| {
                // Alternate which of the two goes first.
                let (without, with) = if i % 2 == 0 {
                    let a = timed(None);
                    (a, timed(Some(&rrd)))
                } else {
                    let b = timed(Some(&rrd));
                    (timed(None), b)
                };
                with / without
            })
            .collect();
        ratios.sort_by(f64::total_cmp);
        let median = (ratios[(pairs - 1) / 2] + ratios[pairs / 2]) / 2.0;
        let shown: Vec<String> = ratios.iter().map(|r| format!("{r:.3}")).collect();
        println!(
            "with / without telemetry, {pairs} alternating pairs: median ×{median:.3} ({})",
            shown.join(", ")
        );
    }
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
        sim.record_to(TelemetryPlugin::new(Recording::open(&options).expect("file opens")).sample_hz(100.0));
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
