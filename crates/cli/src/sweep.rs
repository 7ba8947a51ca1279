//! `serpens sweep SWEEP.ron`: every run of a sweep in its own world, in
//! parallel (rayon), collected in run order — the table is the same whatever
//! the thread count or the shard split.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::Args;
use rayon::prelude::*;
use serpens_scene::sweep::Sweep;

use serpens_files::FileError;
use serpens_sim::SimulationError;

use crate::{Failure, Simulation, SimulationOptions, bad_input, emit, output::OutputFile, run_failure};

/// `serpens sweep` arguments.
#[derive(Args, Debug)]
pub struct SweepArgs {
    /// The sweep file (RON), or a preset sweep's name (`serpens list`).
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
    /// Keep the rows of the runs already in the --csv file (left by an
    /// interrupted run of the same command) and run only the others: the
    /// table is byte-identical to one uninterrupted run.
    #[arg(long, requires = "csv")]
    resume: bool,
}

/// The metric columns of a run.
const METRICS: [&str; 16] = [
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
    "cost_of_transport",
    "slip",
    "progress",
    "progress_speed",
    "goal_time",
];

fn parse_shard(text: &str) -> Result<(usize, usize), Failure> {
    let bad = || bad_input(format!("--shard must be I/N with 0 ≤ I < N, got `{text}`"));
    let (i, n) = text.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (i.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
    if i < n { Ok((i, n)) } else { Err(bad()) }
}

/// A finished run's metrics and its scene's warnings, or why it failed.
pub type RunResult = Result<(Vec<f64>, Vec<String>), String>;

/// One run: its metrics, or why it failed; `None` if `stop` was set before it ended.
pub fn run_one(sweep: &Sweep, run: usize, stop: &AtomicBool) -> Option<RunResult> {
    if stop.load(Ordering::Relaxed) {
        return None;
    }
    let scene = match sweep.scene(run) {
        Ok(scene) => scene,
        Err(e) => return Some(Err(e)),
    };
    Some(
        simulate(&scene, sweep.duration, sweep.physics, stop)?
            .map(|sim| (metrics_of(&sim, &scene), scene.warnings()))
            .map_err(|e| e.to_string()),
    )
}

/// `scene` simulated for `duration` s (at least one step), or why it
/// failed; `None` if `stop` was set before it ended.
pub fn simulate(
    scene: &serpens_scene::Scene,
    duration: f64,
    physics: bool,
    stop: &AtomicBool,
) -> Option<Result<Simulation, SimulationError>> {
    let mut sim = match Simulation::with_options(scene, SimulationOptions::default().physics(physics)) {
        Ok(sim) => sim,
        Err(e) => return Some(Err(e)),
    };
    let steps = serpens_sim::step_count(duration, scene.simulation().dt);
    for _ in 0..steps {
        if stop.load(Ordering::Relaxed) {
            return None;
        }
        if let Err(e) = sim.step() {
            return Some(Err(e));
        }
    }
    Some(Ok(sim))
}

/// The metric columns of a finished run (NaN where there is no steady window).
fn metrics_of(sim: &Simulation, scene: &serpens_scene::Scene) -> Vec<f64> {
    let frequency = scene.network().units.first().map_or(0.0, |u| u.frequency);
    let max = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    match sim.metrics(scene.body().length(), frequency).filter(|m| m.window > 0.0) {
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
            m.cost_of_transport,
            m.slip,
            m.progress.unwrap_or(f64::NAN),
            m.progress_speed.unwrap_or(f64::NAN),
            m.goal_time.unwrap_or(f64::NAN),
        ],
        None => vec![f64::NAN; METRICS.len()],
    }
}

/// Run `runs` of `sweep` on `threads` worker threads (0: every core); the
/// results come back in the order of `runs`, `None` for the runs `stop`
/// interrupted or never started. `done(k, result)` is called, on the worker,
/// as soon as `runs[k]` has finished.
pub fn run_many(
    sweep: &Sweep,
    runs: &[usize],
    threads: usize,
    stop: &AtomicBool,
    done: impl Fn(usize, &RunResult) + Sync,
) -> Result<Vec<Option<RunResult>>, String> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| format!("cannot start worker threads: {e}"))?;
    Ok(pool.install(|| {
        runs.par_iter()
            .enumerate()
            .map(|(k, &i)| {
                let r = run_one(sweep, i, stop);
                if let Some(result) = &r {
                    done(k, result);
                }
                r
            })
            .collect()
    }))
}

/// The table of a sweep, written in run order while the runs finish: a row
/// goes out — to the operating system, so that not even SIGKILL loses it —
/// as soon as every row before it is out. Rows after a run that never
/// finished (a signal) go out at the end, in order.
pub(crate) struct Table {
    sink: Option<OutputFile>,
    rows: Vec<Option<String>>,
    next: usize,
    written: usize,
}

impl Table {
    /// A table to `sink` (`None`: standard output) of `len` rows after `header`.
    pub(crate) fn new(sink: Option<OutputFile>, header: &[String], len: usize) -> Result<Self, FileError> {
        let mut table = Self { sink, rows: vec![None; len], next: 0, written: 0 };
        table.write(&header.join(","))?;
        table.flush()?;
        Ok(table)
    }

    fn write(&mut self, row: &str) -> Result<(), FileError> {
        match self.sink.as_mut() {
            Some(file) => file.row([row]),
            None => {
                emit(&format!("{row}\n"));
                Ok(())
            }
        }
    }

    fn flush(&mut self) -> Result<(), FileError> {
        self.sink.as_mut().map_or(Ok(()), OutputFile::flush)
    }

    /// Row `k` is known; write it and every known row after it without a gap.
    pub(crate) fn put(&mut self, k: usize, row: String) -> Result<(), FileError> {
        self.rows[k] = Some(row);
        let before = self.written;
        while let Some(Some(row)) = self.rows.get_mut(self.next).map(Option::take) {
            self.write(&row)?;
            self.next += 1;
            self.written += 1;
        }
        if self.written > before { self.flush() } else { Ok(()) }
    }

    /// Write the rows still held (after a gap), move the file into place; the rows written.
    pub(crate) fn finish(mut self) -> Result<usize, FileError> {
        for k in self.next..self.rows.len() {
            if let Some(row) = self.rows[k].take() {
                self.write(&row)?;
                self.written += 1;
            }
        }
        if let Some(file) = self.sink.take() {
            file.finish()?;
        }
        Ok(self.written)
    }
}

/// Run `i`'s row: its index, axis values, metrics and status.
fn row_of(sweep: &Sweep, i: usize, result: &RunResult, identity: &str) -> String {
    let mut cells = vec![i.to_string()];
    cells.extend(sweep.runs[i].iter().map(f64::to_string));
    let (metrics, status) = match result {
        // Only a run with physics and a steady window has gait metrics.
        Ok((m, _)) if sweep.physics && m.iter().all(|v| v.is_nan()) => (
            m.clone(),
            format!("no steady window (a run must last more than {} s)", serpens_physics::STEADY_AFTER),
        ),
        Ok((m, warnings)) if !warnings.is_empty() => {
            (m.clone(), format!("ok; warning: {}", warnings.join("; ").replace([',', '\n'], ";")))
        }
        Ok((m, _)) => (m.clone(), "ok".to_string()),
        Err(e) => (vec![f64::NAN; METRICS.len()], e.replace([',', '\n'], ";")),
    };
    cells.extend(metrics.iter().map(f64::to_string));
    cells.push(identity.to_string());
    cells.push(status);
    cells.join(",")
}

/// A table's `identity` column: 16 hex digits of a stable hash of what
/// decides its rows besides their own values — the resolved `scenes` (their
/// networks, bodies, terrain and every field, but not the path they were
/// read from) and the command's `settings`. Another scene, robot file,
/// terrain or duration gives another identity, and `--resume` refuses the
/// rows it wrote.
pub(crate) fn identity(scenes: &[serpens_scene::Scene], settings: &impl std::fmt::Debug) -> String {
    let scenes: Vec<serpens_scene::Scene> = scenes
        .iter()
        .cloned()
        .map(|mut scene| {
            scene.origin.clear();
            scene
        })
        .collect();
    format!("{:016x}", serpens_files::stable_hash(format!("{scenes:?} {settings:?}").as_bytes()))
}

/// The `serpens sweep` command.
pub(crate) fn run(args: SweepArgs) -> Result<(), Failure> {
    // SIGINT, SIGTERM, SIGHUP: the runs in progress stop, none starts, the rows
    // of every finished run are written, exit 130.
    let interrupted = crate::interrupt_flag();
    let source = crate::source(&args.sweep, serpens_scene::presets::PresetKind::Sweep)?;
    let sweep = Sweep::from_source(source).map_err(|e| bad_input(e.to_string()))?;
    let (shard, shards) = args.shard.as_deref().map(parse_shard).transpose()?.unwrap_or((0, 1));
    if args.threads == Some(0) {
        return Err(bad_input("--threads must be ≥ 1"));
    }
    if let Some(csv) = &args.csv {
        crate::refuse_overwriting_input("sweep", &args.sweep, &[("--csv", csv.as_path())])?;
    }
    let runs: Vec<usize> = (0..sweep.runs.len()).filter(|i| i % shards == shard).collect();
    let mut header = vec!["run".to_string()];
    header.extend(sweep.axes.iter().map(|(label, _)| label.clone()));
    header.extend(METRICS.iter().map(|m| m.to_string()));
    header.extend(["identity".to_string(), "status".into()]);
    let identity = identity(std::slice::from_ref(&sweep.base), &(&sweep.axes, sweep.duration, sweep.physics));
    // Resumed from the finished table and from what killed runs left in temporary files.
    let (kept, leftovers) = match (&args.csv, args.resume) {
        (Some(csv), true) => resumed_rows("sweep", csv, &header, &runs, &identity, |i| {
            sweep.runs[i].iter().map(f64::to_string).collect()
        })?,
        _ => Default::default(),
    };
    let out = args.csv.as_deref().map(OutputFile::create).transpose().map_err(bad_input)?;
    let todo: Vec<usize> = runs.iter().copied().filter(|i| !kept.contains_key(i)).collect();
    let progress = (!args.quiet && std::io::stderr().is_terminal()).then(|| {
        let bar = indicatif::ProgressBar::new(todo.len() as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} runs, {elapsed} elapsed, ETA {eta}",
            )
            .expect("valid template"),
        );
        bar
    });
    let mut table = Table::new(out, &header, runs.len()).map_err(run_failure)?;
    let position: std::collections::HashMap<usize, usize> =
        runs.iter().enumerate().map(|(k, &i)| (i, k)).collect();
    for (i, row) in &kept {
        table.put(position[i], row.clone()).map_err(run_failure)?;
    }
    let table = std::sync::Mutex::new(table);
    let failed = std::sync::Mutex::new(None::<FileError>);
    // More threads than runs (or than a machine can use) would only wait.
    let threads = args.threads.map_or(0, |t| t.min(runs.len().max(1)).min(MAX_THREADS));
    run_many(&sweep, &todo, threads, &interrupted, |k, result| {
        let i = todo[k];
        let written =
            table.lock().expect("no writer panics").put(position[&i], row_of(&sweep, i, result, &identity));
        if let Err(e) = written {
            // A full disk: stop, say so.
            failed.lock().expect("no writer panics").get_or_insert(e);
            interrupted.store(true, std::sync::atomic::Ordering::SeqCst);
        }
        if let Some(bar) = &progress {
            bar.inc(1);
        }
    })
    .map_err(run_failure)?;
    let finished = finish_table(progress, failed, table, leftovers)?;
    if finished < runs.len() {
        return Err(Failure {
            code: 130,
            message: format!(
                "interrupted: {finished} of {} runs finished; the table has their rows",
                runs.len()
            ),
        });
    }
    Ok(())
}

/// The rows an interrupted run of the same command left (`--resume`): in
/// `csv` and in the temporary files of processes that no longer run, by row
/// number; and those temporary files, to remove once their rows are out.
pub(crate) fn resumed_rows(
    what: &str,
    csv: &std::path::Path,
    header: &[String],
    runs: &[usize],
    identity: &str,
    cells_of: impl Fn(usize) -> Vec<String>,
) -> Result<(std::collections::BTreeMap<usize, String>, Vec<PathBuf>), Failure> {
    let leftovers = serpens_files::leftover_partials(csv);
    let sources = csv.exists().then_some(csv).into_iter().chain(leftovers.iter().map(|p| p.as_path()));
    Ok((earlier_rows(what, sources, &header.join(","), runs, identity, cells_of)?, leftovers))
}

/// The end of a streamed table: the progress bar cleared, a failed write
/// reported, the table moved into place and the temporary files it resumed
/// from removed (their rows are in it now); the rows written.
pub(crate) fn finish_table(
    bar: Option<indicatif::ProgressBar>,
    failed: std::sync::Mutex<Option<FileError>>,
    table: std::sync::Mutex<Table>,
    leftovers: Vec<PathBuf>,
) -> Result<usize, Failure> {
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    if let Some(e) = failed.into_inner().expect("no writer panics") {
        return Err(run_failure(e));
    }
    let written = table.into_inner().expect("no writer panics").finish().map_err(run_failure)?;
    for leftover in leftovers {
        let _ = std::fs::remove_file(leftover);
    }
    Ok(written)
}

/// The rows of earlier tables of this `what` (a sweep, an optimization: same
/// `header`; the finished table, or what a killed run left in its temporary
/// file), by the row number in their first column; each must be one of
/// `runs` (sorted) and, after its number, hold the cells `cells_of(run)`
/// says that run has (a sweep's axis values: a table of the same header but
/// another grid is not this sweep's) and, before its status, this `what`'s
/// [`identity`] (a table of the same grid over another scene is not this
/// sweep's either).
/// A last line without its newline (cut by the kill) is left out.
pub(crate) fn earlier_rows<'a>(
    what: &str,
    tables: impl IntoIterator<Item = &'a std::path::Path>,
    header: &str,
    runs: &[usize],
    identity: &str,
    cells_of: impl Fn(usize) -> Vec<String>,
) -> Result<std::collections::BTreeMap<usize, String>, Failure> {
    let mut rows = std::collections::BTreeMap::new();
    for csv in tables {
        let fail = |why: String| bad_input(format!("--resume: {}: {why}", csv.display()));
        let text = serpens_scene::read_table(csv).map_err(fail)?;
        let whole = match text.rfind('\n') {
            Some(end) => &text[..=end],
            None => "",
        };
        let mut lines = whole.lines();
        match lines.next() {
            Some(first) if first == header => {}
            // A temporary file killed before its header was whole holds nothing.
            None => continue,
            Some(_) => {
                return Err(fail(format!(
                    "its header is not this {what}'s: it is the table of another {what}"
                )));
            }
        }
        for (n, line) in lines.enumerate() {
            let run = line.split(',').next().and_then(|r| r.parse::<usize>().ok());
            match run {
                Some(i)
                    if runs.binary_search(&i).is_ok()
                        && line.split(',').count() == header.split(',').count() =>
                {
                    let expected = cells_of(i);
                    let found: Vec<&str> = line.split(',').skip(1).take(expected.len()).collect();
                    if found != expected {
                        return Err(fail(format!(
                            "line {} is run {i} with ({}), but this {what}'s run {i} is ({}): the table is another {what}'s",
                            n + 2,
                            found.join(", "),
                            expected.join(", ")
                        )));
                    }
                    let written_by = line.rsplit(',').nth(1).unwrap_or_default();
                    if written_by != identity {
                        return Err(fail(format!(
                            "line {} (run {i}) has identity {written_by}, this {what}'s is {identity}: \
                             it was written for another scene or other settings (a scene, robot or \
                             terrain file or the duration changed since); run without --resume \
                             for a new table",
                            n + 2
                        )));
                    }
                    rows.insert(i, line.to_string());
                }
                _ => return Err(fail(format!("line {} is not a row of this {what} (or this shard)", n + 2))),
            }
        }
    }
    Ok(rows)
}

/// Most worker threads `--threads` starts.
const MAX_THREADS: usize = 256;
