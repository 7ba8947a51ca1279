//! `serpens optimize OPT.ron`: CMA-ES over network parameters. Each
//! generation's candidates run in parallel (rayon), each in every scene of
//! the optimization; their scores come back in candidate order, so the search
//! is the same bits whatever the thread count. Every evaluation is a row of
//! the log, written as it finishes; `--resume` replays the search from the
//! log and evaluates only what it lacks.
//!
//! Generation 0 is the starting point (the first scene's own parameters);
//! generations 1 … G are CMA-ES's. The score of a candidate is the mean over
//! the scenes of `Σ weight · term`, each term measured over the run's steady
//! window; a run that fails scores NaN and ranks last.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use clap::Args;
use rayon::prelude::*;
use serpens_files::FileError;
use serpens_optimize::{CmaEs, reflect};
use serpens_scene::optimize::{ObjectiveTerm, Optimization};
use serpens_scene::presets::PresetKind;

use crate::sweep::{Table, finish_table, resumed_rows, simulate};
use crate::{Failure, Num, bad_input, emit, output::OutputFile, run_failure};

/// `serpens optimize` arguments.
#[derive(Args, Debug)]
pub struct OptimizeArgs {
    /// The optimization file (RON), or a preset optimization's name (`serpens list`).
    optimization: PathBuf,
    /// Where the log (`log.csv`), the best scenes (`best_<scene>.ron`) and
    /// the progress chart (`progress.png`) go [default: runs/optimize/<name>].
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Continue from the log in the output directory (left by an interrupted
    /// run of the same file): its evaluations are reused, the rest run; the
    /// log ends byte-identical to one uninterrupted run's.
    #[arg(long)]
    resume: bool,
    /// Worker threads (default: every core).
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
    /// No progress bar and no summary: only errors.
    #[arg(long)]
    quiet: bool,
}

/// One candidate's result: per scene, the value of each objective term; and the score.
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluation {
    /// `terms[scene][term]`, NaN where a run failed.
    pub terms: Vec<Vec<f64>>,
    /// Mean over the scenes of `Σ weight · term` (NaN if any run failed).
    pub score: f64,
    /// Why a run failed, if one did.
    pub failure: Option<String>,
}

/// The value of `term` in a finished run's metrics.
fn term_value(term: ObjectiveTerm, m: &serpens_physics::MetricsSummary) -> f64 {
    match term {
        ObjectiveTerm::Speed => m.speed,
        ObjectiveTerm::SpeedAlong(a) => m.velocity[0] * a.cos() + m.velocity[1] * a.sin(),
        ObjectiveTerm::CostOfTransport => m.cost_of_transport,
        ObjectiveTerm::TurnRate => m.heading_rate,
    }
}

/// Evaluate the parameter `values` in every scene of `opt`; `None` if `stop`
/// was set before it ended.
pub fn evaluate(opt: &Optimization, values: &[f64], stop: &AtomicBool) -> Option<Evaluation> {
    let mut terms = Vec::new();
    let mut failure = None;
    for k in 0..opt.scenes.len() {
        let measured = opt.scene(k, values).and_then(|scene| {
            let sim = match simulate(&scene, opt.duration, true, stop) {
                None => return Ok(None),
                Some(sim) => sim.map_err(|e| e.to_string())?,
            };
            let frequency = scene.network().units.first().map_or(0.0, |u| u.frequency);
            let m = sim
                .metrics(scene.body().length(), frequency)
                .filter(|m| m.window > 0.0)
                .ok_or_else(|| "no steady window".to_string())?;
            Ok(Some(opt.objective.iter().map(|&(term, _)| term_value(term, &m)).collect::<Vec<f64>>()))
        });
        match measured {
            Ok(Some(values)) => terms.push(values),
            Ok(None) => return None,
            Err(e) => {
                failure.get_or_insert(format!("{}: {e}", opt.scenes[k].name));
                terms.push(vec![f64::NAN; opt.objective.len()]);
            }
        }
    }
    let score =
        terms.iter().map(|t| t.iter().zip(&opt.objective).map(|(v, (_, w))| w * v).sum::<f64>()).sum::<f64>()
            / terms.len() as f64;
    Some(Evaluation { terms, score, failure })
}

/// Evaluate `candidates` (parameter values) on `threads` worker threads (0:
/// every core), in candidate order; `None` for those `stop` interrupted.
/// `done(k, evaluation)` is called on the worker as soon as candidate `k` has finished.
pub fn evaluate_many(
    opt: &Optimization,
    candidates: &[Vec<f64>],
    pool: &rayon::ThreadPool,
    stop: &AtomicBool,
    done: impl Fn(usize, &Evaluation) + Sync,
) -> Vec<Option<Evaluation>> {
    pool.install(|| {
        candidates
            .par_iter()
            .enumerate()
            .map(|(k, values)| {
                let evaluation = evaluate(opt, values, stop);
                if let Some(e) = &evaluation {
                    done(k, e);
                }
                evaluation
            })
            .collect()
    })
}

/// The log's header: which evaluation, the parameters, each scene's terms,
/// the score, the search's identity and the status.
fn header(opt: &Optimization) -> Vec<String> {
    let mut header = vec!["evaluation".to_string(), "generation".into(), "candidate".into()];
    header.extend(opt.axes.iter().map(|a| a.label.clone()));
    for scene in &opt.scenes {
        header.extend(opt.objective.iter().map(|(term, _)| format!("{}.{}", scene.name, term.label())));
    }
    header.extend(["score".to_string(), "identity".into(), "status".into()]);
    header
}

/// The log row of evaluation `index` (generation, candidate) at `values`.
fn row(
    index: usize,
    (generation, candidate): (usize, usize),
    values: &[f64],
    e: &Evaluation,
    identity: &str,
) -> String {
    let mut cells = vec![index.to_string(), generation.to_string(), candidate.to_string()];
    cells.extend(values.iter().map(f64::to_string));
    cells.extend(e.terms.iter().flatten().map(f64::to_string));
    cells.push(e.score.to_string());
    cells.push(identity.to_string());
    cells.push(e.failure.as_deref().map_or("ok".into(), |f| f.replace([',', '\n'], ";")));
    cells.join(",")
}

/// The evaluation a logged row (of evaluation `index` at `values`, `scenes`
/// × `terms` term columns) holds; an error if the row holds other values
/// (the log of another search).
fn logged_evaluation(
    row: &str,
    index: usize,
    values: &[f64],
    (scenes, terms): (usize, usize),
) -> Result<Evaluation, String> {
    let cells: Vec<&str> = row.split(',').collect();
    let logged = &cells[3..3 + values.len()];
    if logged.iter().zip(values).any(|(cell, v)| *cell != v.to_string()) {
        return Err(format!(
            "evaluation {index} of the log was of other parameters than this search's: \
             the log is of another optimization (or seed)"
        ));
    }
    let number = |cell: &str| {
        cell.parse::<f64>().map_err(|_| format!("evaluation {index} of the log has `{cell}` for a number"))
    };
    let from = 3 + values.len();
    let score = from + scenes * terms;
    let terms = (0..scenes)
        .map(|k| cells[from + k * terms..from + (k + 1) * terms].iter().map(|c| number(c)).collect())
        .collect::<Result<Vec<Vec<f64>>, String>>()?;
    let status = cells[score + 2];
    let failure = (status != "ok").then(|| status.to_string());
    Ok(Evaluation { terms, score: number(cells[score])?, failure })
}

/// The best candidate so far: its evaluation, values, generation and index.
#[derive(Clone)]
struct Best {
    evaluation: Evaluation,
    values: Vec<f64>,
    generation: usize,
    candidate: usize,
}

/// What the search found: per generation, the best and mean scores; the
/// start's evaluation and the best candidate.
struct Progress {
    best_so_far: Vec<f64>,
    generation_mean: Vec<f64>,
    best: Option<Best>,
    start: Option<Evaluation>,
}

impl Progress {
    fn generation(&mut self, g: usize, values: &[Vec<f64>], evaluations: &[Evaluation]) {
        for (c, (e, v)) in evaluations.iter().zip(values).enumerate() {
            if e.score.is_finite() && self.best.as_ref().is_none_or(|b| e.score > b.evaluation.score) {
                self.best =
                    Some(Best { evaluation: e.clone(), values: v.clone(), generation: g, candidate: c });
            }
        }
        let scores: Vec<f64> = evaluations.iter().map(|e| e.score).collect();
        let finite: Vec<f64> = scores.iter().copied().filter(|s| s.is_finite()).collect();
        let mean = finite.iter().sum::<f64>() / finite.len() as f64;
        self.generation_mean.push(mean);
        self.best_so_far.push(self.best.as_ref().map_or(f64::NAN, |b| b.evaluation.score));
    }
}

/// The `serpens optimize` command.
pub(crate) fn run(args: OptimizeArgs) -> Result<(), Failure> {
    // SIGINT, SIGTERM, SIGHUP: the evaluations in progress stop, the log keeps
    // every finished one, exit 130; `--resume` continues.
    let interrupted = crate::interrupt_flag();
    let source = crate::source(&args.optimization, PresetKind::Optimization)?;
    let stem = source.stem();
    let opt = Optimization::from_source(source).map_err(|e| bad_input(e.to_string()))?;
    let origin = args.optimization.display().to_string();
    if opt.duration <= serpens_physics::STEADY_AFTER {
        return Err(bad_input(format!(
            "{origin}: duration: the objective is measured after {} s; a run must last longer, got {} s",
            serpens_physics::STEADY_AFTER,
            opt.duration
        )));
    }
    if args.threads == Some(0) {
        return Err(bad_input("--threads must be ≥ 1"));
    }
    let out = args.out.clone().unwrap_or_else(|| Path::new("runs/optimize").join(&stem));
    std::fs::create_dir_all(&out).map_err(|e| bad_input(format!("{}: cannot create: {e}", out.display())))?;
    let log = out.join("log.csv");
    let bests: Vec<PathBuf> =
        opt.scenes.iter().map(|s| out.join(format!("best_{}.ron", file_component(&s.name)))).collect();
    for (i, best) in bests.iter().enumerate() {
        if let Some(j) = bests[..i].iter().position(|b| b == best) {
            return Err(bad_input(format!(
                "scenes `{}` and `{}` would both write {}: give one of them another `name:`",
                opt.scenes[j].name,
                opt.scenes[i].name,
                best.display()
            )));
        }
    }
    let chart = out.join("progress.png");
    let outputs: Vec<(&str, &Path)> = std::iter::once(("the log", log.as_path()))
        .chain(bests.iter().map(|b| ("a best scene", b.as_path())))
        .chain([("the progress chart", chart.as_path())])
        .collect();
    crate::refuse_overwriting_input("optimization", &args.optimization, &outputs)?;
    for scene in &opt.scenes {
        crate::refuse_overwriting_input("scene", Path::new(&scene.origin), &outputs)?;
    }

    let lambda = opt.population;
    let evaluations = 1 + opt.generations * lambda;
    // Evaluation 0 is the start; evaluation 1 + (g − 1) λ + c is candidate c of generation g.
    let index = |g: usize, c: usize| if g == 0 { 0 } else { 1 + (g - 1) * lambda + c };
    let header = header(&opt);
    // The candidates' values are not in it: each logged one is checked
    // against the search's own as the search is replayed.
    let identity = crate::sweep::identity(&opt.scenes, &(&opt.axes, &opt.objective, opt.duration));
    let (kept, leftovers) = if args.resume {
        let all: Vec<usize> = (0..evaluations).collect();
        resumed_rows("optimization", &log, &header, &all, &identity, |_| vec![])?
    } else {
        Default::default()
    };
    let threads = args.threads.map_or(0, |t| t.min(lambda).min(256));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| run_failure(format!("cannot start worker threads: {e}")))?;
    let sink = OutputFile::create(&log).map_err(bad_input)?;
    // Every output is opened (its hidden temporary created beside it) before
    // the search runs: an unwritable one fails now, not after the work.
    let mut best_files: Vec<OutputFile> =
        bests.iter().map(|b| OutputFile::create(b).map_err(bad_input)).collect::<Result<_, _>>()?;
    let chart_file = OutputFile::create(&chart).map_err(bad_input)?;
    let mut table = Table::new(Some(sink), &header, evaluations).map_err(run_failure)?;
    for (&i, row) in &kept {
        table.put(i, row.clone()).map_err(run_failure)?;
    }
    let table = std::sync::Mutex::new(table);
    let failed = std::sync::Mutex::new(None::<FileError>);
    let bar = (!args.quiet && std::io::stderr().is_terminal()).then(|| {
        let bar = indicatif::ProgressBar::new(evaluations as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} evaluations, {elapsed} elapsed, ETA {eta}; {msg}",
            )
            .expect("valid template"),
        );
        bar.set_position(kept.len() as u64);
        bar
    });

    let started = Instant::now();
    let mut es = CmaEs::new(opt.start.clone(), opt.sigma, Some(lambda), opt.seed);
    let mut progress = Progress { best_so_far: vec![], generation_mean: vec![], best: None, start: None };
    let shape = (opt.scenes.len(), opt.objective.len());
    let mut evaluated = 0usize;
    let mut complete = true;
    for g in 0..=opt.generations {
        // Generation 0: the start itself; then CMA-ES's candidates, folded into the unit cube.
        let unit: Vec<Vec<f64>> = match g {
            0 => vec![],
            _ => es.ask().into_iter().map(|c| c.into_iter().map(reflect).collect()).collect(),
        };
        let values: Vec<Vec<f64>> = match g {
            0 => vec![opt.start_values.clone()],
            _ => unit.iter().map(|u| opt.values(u)).collect(),
        };
        let mut evaluations: Vec<Option<Evaluation>> = vec![None; values.len()];
        let mut todo = Vec::new();
        for (c, v) in values.iter().enumerate() {
            match kept.get(&index(g, c)) {
                Some(row) => {
                    let logged = logged_evaluation(row, index(g, c), v, shape)
                        .map_err(|e| bad_input(format!("--resume: {}: {e}", log.display())))?;
                    evaluations[c] = Some(logged);
                }
                None => todo.push(c),
            }
        }
        let candidates: Vec<Vec<f64>> = todo.iter().map(|&c| values[c].clone()).collect();
        let results = evaluate_many(&opt, &candidates, &pool, &interrupted, |k, e| {
            let (c, i) = (todo[k], index(g, todo[k]));
            if let Err(err) =
                table.lock().expect("no writer panics").put(i, row(i, (g, c), &values[c], e, &identity))
            {
                // A full disk: stop, say so.
                failed.lock().expect("no writer panics").get_or_insert(err);
                interrupted.store(true, Ordering::SeqCst);
            }
            if let Some(bar) = &bar {
                bar.inc(1);
            }
        });
        evaluated += results.iter().flatten().count();
        for (&c, result) in todo.iter().zip(results) {
            evaluations[c] = result;
        }
        let Some(evaluations) = evaluations.into_iter().collect::<Option<Vec<Evaluation>>>() else {
            complete = false;
            break;
        };
        if g == 0 {
            progress.start = Some(evaluations[0].clone());
        } else {
            // CMA-ES minimises: the cost is the negated score.
            es.tell(&unit, &evaluations.iter().map(|e| -e.score).collect::<Vec<f64>>());
        }
        progress.generation(g, &values, &evaluations);
        if let Some(bar) = &bar {
            bar.set_message(format!("best {:.4}", Num(progress.best_so_far[g])));
        }
    }
    let elapsed = started.elapsed().as_secs_f64();
    let written = finish_table(bar, failed, table, leftovers)?;
    if !complete {
        return Err(Failure {
            code: 130,
            message: format!(
                "interrupted: {written} of {evaluations} evaluations are in {}; `--resume` continues",
                log.display()
            ),
        });
    }
    let Some(best) = &progress.best else {
        return Err(run_failure(format!("no candidate could be evaluated; {} says why", log.display())));
    };
    for (scene, file) in opt.scenes.iter().zip(best_files.drain(..)) {
        let text = scene.to_ron_with(&opt.parameters(&best.values)).map_err(run_failure)?;
        let header = format!(
            "// best_{} — {} with the best parameters `serpens optimize {}` found\n\
             // (score {:.6} at generation {}, candidate {}).\n",
            scene.name,
            scene.name,
            args.optimization.display(),
            Num(best.evaluation.score),
            best.generation,
            best.candidate,
        );
        write_file(file, format!("{header}{text}\n").as_bytes())?;
    }
    let generations: Vec<f64> = (0..=opt.generations).map(|g| g as f64).collect();
    let series = [
        ("best so far".to_string(), progress.best_so_far.clone()),
        ("generation mean".to_string(), progress.generation_mean.clone()),
    ];
    let objective: Vec<String> =
        opt.objective.iter().map(|(term, w)| format!("{}·{}", Num(*w), term.label())).collect();
    let png = serpens_plot::progress_png(
        &format!(
            "serpens optimize {stem}: score = {}, mean over {} scene(s)",
            objective.join(" + ").replace("+ -", "− "),
            opt.scenes.len()
        ),
        ("generation", "score"),
        &generations,
        &series,
        (1200, 700),
    )
    .map_err(run_failure)?;
    write_file(chart_file, &png)?;
    if !args.quiet {
        emit(&summary(
            &opt,
            &progress,
            (evaluated, elapsed, pool.current_num_threads()),
            &bests,
            &log,
            &chart,
        ));
    }
    Ok(())
}

/// Write `bytes` to an output opened before the search, and move it into place.
fn write_file(mut file: OutputFile, bytes: &[u8]) -> Result<(), Failure> {
    file.write_all(bytes).map_err(run_failure)?;
    file.finish().map_err(run_failure)
}

/// A scene's name as one file-name component of `best_<name>.ron`: path
/// separators and control characters become `_`, a leading `.` too (no
/// `..`, no hidden file), and at most 200 bytes of it (room for the rest of
/// the name and its temporary within the filesystem's 255).
fn file_component(name: &str) -> String {
    let mut component: String =
        name.chars().map(|c| if c == '/' || c == '\\' || c.is_control() { '_' } else { c }).collect();
    if component.starts_with('.') {
        component.replace_range(..1, "_");
    }
    let mut end = component.len().min(200);
    while !component.is_char_boundary(end) {
        end -= 1;
    }
    component.truncate(end);
    component
}

/// The end-of-search summary: scores, parameters start → best, files.
fn summary(
    opt: &Optimization,
    progress: &Progress,
    (evaluated, elapsed, threads): (usize, f64, usize),
    bests: &[PathBuf],
    log: &Path,
    chart: &Path,
) -> String {
    use std::fmt::Write as _;
    let best = progress.best.as_ref().expect("a best candidate");
    let start = progress.start.as_ref().expect("the start was evaluated");
    let mut s = String::new();
    let _ = writeln!(
        s,
        "searched {} parameters in {} scene(s): {} generations of {}, {evaluated} evaluations in {:.1} s ({:.2} per second, {threads} threads)",
        opt.axes.len(),
        opt.scenes.len(),
        opt.generations,
        opt.population,
        Num(elapsed),
        Num(evaluated as f64 / elapsed.max(1e-9)),
    );
    let _ = writeln!(
        s,
        "score: start {:.4} → best {:.4} (generation {}, candidate {})",
        Num(start.score),
        Num(best.evaluation.score),
        best.generation,
        best.candidate
    );
    let terms: Vec<String> = opt
        .scenes
        .iter()
        .flat_map(|scene| {
            opt.objective.iter().map(move |(term, _)| format!("{}: {}", scene.name, term.label()))
        })
        .collect();
    let width =
        opt.axes.iter().map(|a| a.label.len()).chain(terms.iter().map(String::len)).max().unwrap_or(0);
    let _ = writeln!(s, "  {:width$}  {:>10}  {:>10}", "objective term", "start", "best");
    let measured = start.terms.iter().flatten().zip(best.evaluation.terms.iter().flatten());
    for (label, (from, to)) in terms.iter().zip(measured) {
        let _ = writeln!(
            s,
            "  {label:width$}  {:>10}  {:>10}",
            format!("{:.4}", Num(*from)),
            format!("{:.4}", Num(*to))
        );
    }
    let _ = writeln!(s, "  {:width$}  {:>10}  {:>10}  range", "parameter", "start", "best");
    for ((axis, from), to) in opt.axes.iter().zip(&opt.start_values).zip(&best.values) {
        let _ = writeln!(
            s,
            "  {:width$}  {:>10}  {:>10}  {} … {}",
            axis.label,
            format!("{:.4}", Num(*from)),
            format!("{:.4}", Num(*to)),
            Num(axis.range.0),
            Num(axis.range.1)
        );
    }
    for path in bests {
        let _ = writeln!(s, "best scene: {}", path.display());
    }
    let _ = writeln!(s, "log: {}\nprogress: {}", log.display(), chart.display());
    s
}
