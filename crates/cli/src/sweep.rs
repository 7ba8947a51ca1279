//! `serpens sweep SWEEP.ron`: every run of a sweep in its own world, in
//! parallel (rayon), collected in run order — the table is the same whatever
//! the thread count or the shard split.

use std::io::IsTerminal;
use std::path::PathBuf;

use clap::Args;
use rayon::prelude::*;
use serpens_scene::sweep::Sweep;

use crate::{Failure, Simulation, bad_input, emit, output::OutputFile, run_failure};

/// `serpens sweep` arguments.
#[derive(Args, Debug)]
pub struct SweepArgs {
    /// The sweep file (RON).
    sweep: PathBuf,
    /// Write the results table here (default: standard output).
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// Worker threads (default: every core).
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
    /// Run only runs `i` with `i mod N = I` (0 ≤ I < N), e.g. one task of a job array.
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// The metric columns of a run.
const METRICS: [&str; 11] = [
    "speed",
    "velocity.x",
    "velocity.y",
    "path_speed",
    "travel_angle",
    "heading_rate",
    "body_lengths_per_cycle",
    "energy",
    "tracking_rms_max",
    "peak_torque_max",
    "peak_command_acceleration_max",
];

fn parse_shard(text: &str) -> Result<(usize, usize), Failure> {
    let bad = || bad_input(format!("--shard must be I/N with 0 ≤ I < N, got `{text}`"));
    let (i, n) = text.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (i.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
    if i < n { Ok((i, n)) } else { Err(bad()) }
}

/// One run: its metrics, or why it failed.
pub fn run_one(sweep: &Sweep, run: usize) -> Result<Vec<f64>, String> {
    let scene = sweep.scene(run)?;
    let mut sim = Simulation::new(&scene, sweep.physics)?;
    let dt = scene.simulation().dt;
    let steps = (sweep.duration / dt - 1e-9).ceil().max(1.0) as u64;
    for _ in 0..steps {
        sim.step()?;
    }
    let frequency = scene.network().units.first().map_or(0.0, |u| u.frequency);
    let max = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    Ok(match sim.metrics(scene.body().length(), frequency) {
        Some(m) => vec![
            m.speed,
            m.velocity[0],
            m.velocity[1],
            m.path_speed,
            m.travel_angle,
            m.heading_rate,
            m.body_lengths_per_cycle,
            m.energy,
            max(&m.tracking_rms),
            max(&m.peak_torque),
            max(&m.peak_command_acceleration),
        ],
        None => vec![f64::NAN; METRICS.len()],
    })
}

/// Run `runs` of `sweep` on `threads` worker threads (0: every core); the
/// results come back in the order of `runs`. `done` is called after each run.
pub fn run_many(
    sweep: &Sweep,
    runs: &[usize],
    threads: usize,
    done: impl Fn() + Sync,
) -> Result<Vec<Result<Vec<f64>, String>>, String> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| format!("cannot start worker threads: {e}"))?;
    Ok(pool.install(|| {
        runs.par_iter()
            .map(|&i| {
                let r = run_one(sweep, i);
                done();
                r
            })
            .collect()
    }))
}

/// The `serpens sweep` command.
pub(crate) fn run(args: SweepArgs) -> Result<(), Failure> {
    let sweep = Sweep::load(&args.sweep).map_err(|e| bad_input(e.to_string()))?;
    let (shard, shards) = args.shard.as_deref().map(parse_shard).transpose()?.unwrap_or((0, 1));
    if args.threads == Some(0) {
        return Err(bad_input("--threads must be ≥ 1"));
    }
    if let Some(csv) = &args.csv {
        serpens_files::refuse_same_files(&[("sweep", &args.sweep)], &[("--csv", csv)]).map_err(bad_input)?;
    }
    let mut out = args.csv.as_deref().map(OutputFile::create).transpose().map_err(bad_input)?;
    let runs: Vec<usize> = (0..sweep.runs.len()).filter(|i| i % shards == shard).collect();
    let progress = (!args.quiet && std::io::stderr().is_terminal()).then(|| {
        let bar = indicatif::ProgressBar::new(runs.len() as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} runs, {elapsed} elapsed, ETA {eta}",
            )
            .expect("valid template"),
        );
        bar
    });
    let results = run_many(&sweep, &runs, args.threads.unwrap_or(0), || {
        if let Some(bar) = &progress {
            bar.inc(1);
        }
    })
    .map_err(run_failure)?;
    if let Some(bar) = progress {
        bar.finish_and_clear();
    }
    let mut header = vec!["run".to_string()];
    header.extend(sweep.axes.iter().map(|(label, _)| label.clone()));
    header.extend(METRICS.iter().map(|m| m.to_string()));
    header.push("status".into());
    let mut table = String::new();
    let mut push = |cells: Vec<String>| -> Result<(), Failure> {
        match out.as_mut() {
            Some(csv) => csv.row(cells).map_err(run_failure),
            None => {
                table += &cells.join(",");
                table.push('\n');
                Ok(())
            }
        }
    };
    push(header)?;
    for (&i, result) in runs.iter().zip(&results) {
        let mut cells = vec![i.to_string()];
        cells.extend(sweep.runs[i].iter().map(f64::to_string));
        let (metrics, status) = match result {
            Ok(m) => (m.clone(), "ok".to_string()),
            Err(e) => (vec![f64::NAN; METRICS.len()], e.replace([',', '\n'], ";")),
        };
        cells.extend(metrics.iter().map(f64::to_string));
        cells.push(status);
        push(cells)?;
    }
    match out {
        Some(csv) => csv.finish().map_err(run_failure)?,
        None => emit(&table),
    }
    Ok(())
}
