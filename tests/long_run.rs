//! One hour of simulated sidewinding recorded to an `.rrd` file keeps memory
//! flat. Ignored by default (about two minutes in release):
//!
//! ```text
//! cargo test --release --all-features --test long_run -- --ignored --nocapture
//! ```

use std::path::Path;

use serpens::cli::Simulation;
use serpens::scene::Scene;
use serpens::telemetry::{Recording, RecordingOptions, TelemetryPlugin};

/// Resident set size now and at its peak (kB), from `/proc/self/status`.
fn rss_kb() -> (u64, u64) {
    let status = std::fs::read_to_string("/proc/self/status").expect("Linux /proc");
    let field = |name: &str| {
        status
            .lines()
            .find_map(|l| l.strip_prefix(name)?.trim().strip_suffix("kB")?.trim().parse().ok())
            .unwrap_or(0)
    };
    (field("VmRSS:"), field("VmHWM:"))
}

#[test]
#[ignore = "one hour of simulated time; run with --release -- --ignored"]
fn an_hour_recorded_to_rrd_keeps_memory_flat() {
    let scene = Scene::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/sidewinding.ron")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("hour.rrd");
    let mut sim = Simulation::new(&scene, true).unwrap();
    let options =
        RecordingOptions { name: scene.name.clone(), file: Some(rrd.clone()), ..Default::default() };
    // As `serpens run` records runs this long: 30 s batches.
    sim.record_to(Recording::open(&options).unwrap(), TelemetryPlugin::new(100.0).with_flush_seconds(30.0));
    let dt = scene.simulation().dt;
    let steps_per_minute = (60.0 / dt).round() as u64;
    let mut at = Vec::new();
    let started = std::time::Instant::now();
    for minute in 1..=60u64 {
        for _ in 0..steps_per_minute {
            sim.step().unwrap();
        }
        if [1, 10, 30, 60].contains(&minute) {
            let (rss, peak) = rss_kb();
            println!(
                "{minute:>2} min simulated ({:.0} s wall): RSS {:.1} MB, peak {:.1} MB",
                started.elapsed().as_secs_f64(),
                rss as f64 / 1e3,
                peak as f64 / 1e3
            );
            at.push(rss);
        }
    }
    sim.finish_recording().unwrap();
    let size = std::fs::metadata(&rrd).unwrap().len();
    println!(
        "recording: {:.1} MB for 3600 s ({:.1} kB per simulated second)",
        size as f64 / 1e6,
        size as f64 / 3600e3
    );
    let (first, last) = (at[0] as f64, at[at.len() - 1] as f64);
    assert!(last < first * 1.25 + 20e3, "RSS grew from {first} kB at 1 min to {last} kB at 60 min");
}
