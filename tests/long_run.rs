//! One hour of simulated sidewinding recorded to an `.rrd` file keeps memory
//! flat (without the footer), or grows only by the footer's chunk index.
//! Ignored by default (about two minutes each in release):
//!
//! ```text
//! cargo test --release --all-features --test long_run -- --ignored --nocapture
//! ```

use std::path::Path;

use serpens::scene::Scene;
use serpens::sim::Simulation;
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

/// Record one hour of sidewinding at 100 Hz in 30 s batches (twice as many
/// chunks as `serpens run`'s default sends at most: every 0.5 s of wall time,
/// and at the latest every 60 simulated seconds); RSS (kB) at 1, 10, 30 and 60 simulated
/// minutes and the file's size (bytes).
fn record_an_hour(no_footer: bool) -> (Vec<u64>, u64) {
    let scene = Scene::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/sidewinding.ron")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("hour.rrd");
    let mut sim = Simulation::new(&scene).unwrap();
    let options = RecordingOptions {
        name: scene.name.clone(),
        file: Some(rrd.clone()),
        no_footer,
        ..Default::default()
    };
    sim.record_to(
        TelemetryPlugin::new(Recording::open(&options).unwrap())
            .sample_hz(100.0)
            .with_flush_seconds(30.0)
            .with_flush_interval(std::time::Duration::MAX),
    );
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
                "{}{minute:>2} min simulated ({:.0} s wall): RSS {:.1} MB, peak {:.1} MB",
                if no_footer { "no footer: " } else { "" },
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
    (at, size)
}

#[test]
#[ignore = "one hour of simulated time; run with --release -- --ignored"]
fn an_hour_recorded_without_a_footer_keeps_memory_flat() {
    let (at, _) = record_an_hour(true);
    // Batches grow with the run (an eighth of it) up to their 30 s ceiling,
    // reached at 4 min, and the columns keep the capacity of the largest:
    // memory rises until then. From 10 min on it must be flat: what is
    // left is the allocator's noise, not a growing structure.
    let (first, last) = (at[1] as f64, at[at.len() - 1] as f64);
    assert!(last < first + 2e3, "RSS grew from {first} kB at 10 min to {last} kB at 60 min");
}

#[test]
#[ignore = "one hour of simulated time; run with --release -- --ignored"]
fn with_a_footer_memory_grows_only_by_the_chunk_index() {
    let (at, size) = record_an_hour(false);
    // From 10 min, once the batches have reached their ceiling (as above).
    let (first, last) = (at[1] as f64, at[at.len() - 1] as f64);
    // The footer's index: about 1 kB per chunk, well under 2 % of the file.
    let index = 0.02 * size as f64 / 1e3;
    assert!(last < first + 2e3 + index, "RSS grew from {first} kB at 10 min to {last} kB at 60 min");
}
