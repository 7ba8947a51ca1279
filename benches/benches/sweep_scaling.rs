//! Sweep throughput on 1 and 2 worker threads: eight 4-second sidewinding
//! runs (CPG + physics). The ratio of the two is the scaling.
//!
//! ```text
//! cargo bench -p serpens_benches --bench sweep_scaling
//! ```

use std::path::Path;

use divan::Bencher;
use serpens::cli::sweep::run_many;
use serpens::scene::sweep::Sweep;

fn main() {
    divan::main();
}

fn sweep() -> Sweep {
    let dir = std::env::temp_dir().join(format!("serpens-sweep-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/sidewinding.ron");
    let path = dir.join("eight.ron");
    std::fs::write(
        &path,
        format!(
            "(scene: {:?}, duration: 4.0, axes: [(target: Unit(\"yaw\", Amplitude), values: [0.4, 0.5, 0.6, 0.7]), \
             (target: Coupling(\"pitch\", \"yaw\", PhaseBias), values: [0.5, 0.8])])",
            scene.display().to_string()
        ),
    )
    .expect("write sweep");
    Sweep::load(&path).expect("valid sweep")
}

#[divan::bench(args = [1, 2], sample_count = 5, sample_size = 1)]
fn eight_runs(bencher: Bencher, threads: usize) {
    let sweep = sweep();
    let runs: Vec<usize> = (0..sweep.runs.len()).collect();
    bencher.bench_local(|| {
        run_many(&sweep, &runs, threads, &std::sync::atomic::AtomicBool::new(false), |_, _| {})
            .expect("threads start")
    });
}
