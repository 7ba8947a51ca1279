//! Cost of telemetry: the sidewinding scene (CPG + physics, 20 s simulated)
//! without telemetry, and recording to an `.rrd` file at 100 Hz. The ratio
//! of the two medians is the overhead (target ≤ 1.05); the file size per
//! simulated second is printed once. Because the load of a shared machine
//! drifts between divan's two series, `main` first times the two runs in
//! alternating pairs and prints the median of the per-pair ratios
//! (`SERPENS_PAIRS`, default 8; 0 skips it), with how long finishing the
//! recording takes. `SERPENS_FLUSH_MS=100,500,inf,2.5s` compares send rules
//! in the same pairs (milliseconds of wall time, with the plugin's idle sends;
//! `Ns`: every N simulated seconds only; `inf`: `5s`). `SERPENS_SIMULATED=120`
//! makes each run 120 simulated seconds instead of 20.
//!
//! ```text
//! cargo bench -p serpens_benches --bench telemetry_overhead
//! ```

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use divan::Bencher;
use serpens::scene::Scene;
use serpens::sim::Simulation;
use serpens::telemetry::{FLUSH_INTERVAL, Recording, RecordingOptions, TelemetryPlugin};

/// Simulated seconds per run (`SERPENS_SIMULATED`, default 20).
fn simulated() -> f64 {
    std::env::var("SERPENS_SIMULATED").ok().and_then(|s| s.parse().ok()).unwrap_or(20.0)
}

fn main() {
    let rrd = scratch().join("size.rrd");
    run(Some(&rrd), SendRule::Wall(FLUSH_INTERVAL));
    let bytes = std::fs::metadata(&rrd).map_or(0, |m| m.len());
    println!("recording at 100 Hz: {:.1} kB per simulated second", bytes as f64 / simulated() / 1e3);
    let pairs: usize = std::env::var("SERPENS_PAIRS").ok().and_then(|n| n.parse().ok()).unwrap_or(8);
    if pairs > 0 {
        // Send rules to compare; default: the plugin's.
        let rules: Vec<SendRule> = std::env::var("SERPENS_FLUSH_MS")
            .map_or(vec![SendRule::Wall(FLUSH_INTERVAL)], |list| {
                list.split(',').map(|rule| SendRule::parse(rule.trim())).collect()
            });
        let mut ratios = vec![Vec::new(); rules.len()];
        let mut finishing = vec![Vec::new(); rules.len()];
        for i in 0..pairs {
            // Alternate which goes first.
            let mut order: Vec<Option<usize>> =
                std::iter::once(None).chain((0..rules.len()).map(Some)).collect();
            if i % 2 == 1 {
                order.reverse();
            }
            let mut without = 0.0;
            let mut with = vec![0.0; rules.len()];
            for variant in order {
                match variant {
                    None => without = run(None, SendRule::Wall(FLUSH_INTERVAL)).0,
                    Some(k) => {
                        let (wall, finish) = run(Some(&rrd), rules[k]);
                        with[k] = wall;
                        finishing[k].push(finish * 1e3);
                    }
                }
            }
            for (k, w) in with.iter().enumerate() {
                ratios[k].push(w / without);
            }
        }
        for (k, rule) in rules.iter().enumerate() {
            let shown: Vec<String> = sorted(&mut ratios[k]).iter().map(|r| format!("{r:.3}")).collect();
            let every = match rule {
                SendRule::Simulated(s) => format!("{s} simulated s"),
                SendRule::Wall(d) => format!("{d:?} of wall time (or when idle)"),
            };
            println!(
                "sent every {every}: with / without telemetry, {pairs} alternating pairs: median ×{:.3} ({}); finishing the recording {:.1} ms (median)",
                median(&ratios[k]),
                shown.join(", "),
                median(sorted(&mut finishing[k])),
            );
        }
    }
    divan::main();
}

fn sorted(values: &mut [f64]) -> &[f64] {
    values.sort_by(f64::total_cmp);
    values
}

/// Of sorted values.
fn median(values: &[f64]) -> f64 {
    let n = values.len();
    (values[(n - 1) / 2] + values[n / 2]) / 2.0
}

fn scratch() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("serpens-telemetry-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// When the recording's columns are sent.
#[derive(Clone, Copy, Debug)]
enum SendRule {
    /// The plugin's rules with this wall-time interval (idle sends included).
    Wall(Duration),
    /// Every this many simulated seconds, and only then.
    Simulated(f64),
}

impl SendRule {
    /// `500` (ms of wall time), `2.5s` (simulated seconds) or `inf` (`5s`).
    fn parse(rule: &str) -> Self {
        let bad = format!("SERPENS_FLUSH_MS: {rule:?} is not milliseconds, Ns or inf");
        match rule {
            "inf" => SendRule::Simulated(5.0),
            r if r.ends_with('s') => SendRule::Simulated(r.trim_end_matches('s').parse().expect(&bad)),
            r => SendRule::Wall(Duration::from_millis(r.parse().expect(&bad))),
        }
    }
}

/// One run of the scene; with `rrd`, recorded there at 100 Hz, sent by `rule`.
/// Returns the whole run's wall time and that of finishing the recording (s).
fn run(rrd: Option<&Path>, rule: SendRule) -> (f64, f64) {
    let started = Instant::now();
    let scene = Scene::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/sidewinding.ron"))
        .expect("the preset loads");
    let mut sim = Simulation::new(&scene).expect("spawns");
    if let Some(path) = rrd {
        let options =
            RecordingOptions { name: scene.name.clone(), file: Some(path.into()), ..Default::default() };
        let plugin = TelemetryPlugin::new(Recording::open(&options).expect("file opens")).sample_hz(100.0);
        sim.record_to(match rule {
            SendRule::Wall(interval) => plugin.with_flush_interval(interval),
            SendRule::Simulated(s) => plugin.with_flush_seconds(s).with_flush_interval(Duration::MAX),
        });
    }
    let steps = (simulated() / scene.simulation().dt).round() as u64;
    for _ in 0..steps {
        sim.step().expect("steps");
    }
    let finish_started = Instant::now();
    sim.finish_recording().expect("recording finishes");
    (started.elapsed().as_secs_f64(), finish_started.elapsed().as_secs_f64())
}

#[divan::bench(sample_count = 10, sample_size = 1)]
fn no_telemetry(bencher: Bencher) {
    bencher.bench_local(|| run(None, SendRule::Wall(FLUSH_INTERVAL)));
}

#[divan::bench(sample_count = 10, sample_size = 1)]
fn rrd_at_100_hz(bencher: Bencher) {
    let rrd = scratch().join("bench.rrd");
    bencher.bench_local(|| run(Some(&rrd), SendRule::Wall(FLUSH_INTERVAL)));
}
