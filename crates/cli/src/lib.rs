#![doc = include_str!("../README.md")]

pub mod mjcf;
pub mod optimize;
mod output;
mod summary;
pub mod sweep;

use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::{Args, Parser, Subcommand};
use serpens_model::network::TransitionTarget;
use serpens_scene::Scene;
use serpens_scene::presets::{PresetKind, Source};

pub use serpens_sim::Simulation;
use serpens_sim::step_count;
pub use summary::Num;

/// Simulate CPG-controlled snake robots described by RON scene files.
#[derive(Parser, Debug)]
#[command(name = "serpens", version, about = "Simulate CPG-controlled snake robots described by RON scene files", long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a scene headless and print a summary (optionally write a CSV).
    Run(RunArgs),
    /// Validate a scene and print its network.
    Check {
        /// The scene file (RON), or a preset's name.
        scene: PathBuf,
    },
    /// List the preset scenes, sweeps and optimizations, each with its description.
    List,
    /// Run a parameter sweep in parallel; one CSV row per run.
    Sweep(sweep::SweepArgs),
    /// Search network parameters (CMA-ES) for an objective over one or several scenes.
    Optimize(optimize::OptimizeArgs),
    /// Draw a run's CSV as a PNG or SVG: CPG outputs, joint torques, phase differences, COM path.
    Plot(PlotArgs),
    /// Write a scene's robot as a MuJoCo model (MJCF).
    ExportMjcf {
        /// The scene file (RON), or a preset's name.
        scene: PathBuf,
        /// The MJCF file to write.
        #[arg(short, long, value_name = "FILE")]
        output: PathBuf,
    },
}

#[derive(Args, Debug)]
struct PlotArgs {
    /// The CSV of a run (`serpens run SCENE --csv RUN.csv`), or a
    /// preset's name (run first, sampled at 100 Hz).
    csv: PathBuf,
    /// The figure to write: PNG, or SVG when the name ends in `.svg`.
    #[arg(short, long, value_name = "FIG.png")]
    output: PathBuf,
    /// Width in pixels.
    #[arg(long, default_value_t = 1600)]
    width: u32,
    /// Height in pixels.
    #[arg(long, default_value_t = 1000)]
    height: u32,
    /// With several robots in the run: which one (default: the first).
    #[arg(long, value_name = "NAME")]
    robot: Option<String>,
    /// The panels, in order: layers, mnl, torques, phases, com.
    #[arg(long, value_name = "LIST", default_value = "layers,mnl,torques,com")]
    panels: String,
    /// Torques only of these joints, e.g. `yaw.0,yaw.3`.
    #[arg(long, value_name = "U.k,...")]
    joints: Option<String>,
    /// The run's scene (a file or a preset's name): its transition windows are
    /// shaded and its RGL phase biases drawn (implied when plotting a preset).
    #[arg(long, value_name = "SCENE")]
    scene: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct RunArgs {
    /// The scene file (RON), or a preset's name (`serpens list`).
    scene: PathBuf,
    /// Simulated time (s); default: the scene's `simulation.duration`.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    duration: Option<f64>,
    /// Write one row per sample to this CSV file.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// Samples per simulated second in the CSV.
    #[arg(long, value_name = "HZ", default_value_t = 100.0, allow_negative_numbers = true)]
    sample_hz: f64,
    /// Record telemetry to this Rerun `.rrd` file [default: runs/<scene>.rrd,
    /// unless streaming to a viewer].
    #[arg(long, value_name = "FILE")]
    rrd: Option<PathBuf>,
    /// Do not write the default recording runs/<scene>.rrd.
    #[arg(long, conflicts_with = "rrd")]
    no_rrd: bool,
    /// Write the recording without its footer (the chunk index, about 1 kB
    /// per chunk, which the writer holds until the end): memory stays flat
    /// however long the run. `rerun rrd verify --check-footers false`
    /// accepts such a file; `rerun rrd optimize` writes one with a footer.
    #[arg(long, conflicts_with = "no_rrd")]
    no_footer: bool,
    /// Stream telemetry live to a running Rerun viewer (start one with `rerun`).
    #[arg(long, value_name = "URL", num_args = 0..=1, default_missing_value = serpens_telemetry::DEFAULT_VIEWER_URL)]
    connect: Option<String>,
    /// Start a Rerun viewer (`rerun` on PATH) and stream to it.
    #[arg(long)]
    spawn: bool,
    /// Also record every link's contact points and the contact forces on
    /// the links (arrows in the 3D view, 2 cm per newton).
    #[arg(long)]
    contacts: bool,
    /// Run the CPG alone, without the robot's physics.
    #[arg(long)]
    no_physics: bool,
    /// No progress bar, no summary: only errors.
    #[arg(long)]
    quiet: bool,
    /// Time the step loop alone (CPG, physics, writeback, metrics and, when
    /// recording, the telemetry's sampling; not the start-up, the CSV or the
    /// summary) and print `timing: X us/step over N steps (Y× real time)`,
    /// even with --quiet; when recording, also how long finishing the
    /// recording took (`timing: recording finished in X ms`: its last batch
    /// sent, encoded, written and closed).
    #[arg(long)]
    timing: bool,
}

/// Print to stdout; a closed pipe (e.g. `| head`) is not an error.
pub(crate) fn emit(text: &str) {
    use std::io::Write as _;
    let _ = std::io::stdout().lock().write_all(text.as_bytes());
}

/// A failure with its exit code.
pub(crate) struct Failure {
    code: u8,
    message: String,
}

pub(crate) fn bad_input(message: impl std::fmt::Display) -> Failure {
    Failure { code: 2, message: message.to_string() }
}

pub(crate) fn run_failure(message: impl std::fmt::Display) -> Failure {
    Failure { code: 1, message: message.to_string() }
}

/// Parse the command line, run it, and return the process exit code.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
        }
    };
    let result = match cli.command {
        Command::Run(args) => run(args),
        Command::Check { scene } => check(&scene),
        Command::List => {
            emit(&serpens_scene::presets::listing());
            Ok(())
        }
        Command::Sweep(args) => sweep::run(args),
        Command::Optimize(args) => optimize::run(args),
        Command::ExportMjcf { scene, output } => export_mjcf(&scene, &output),
        Command::Plot(args) => plot(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            for line in f.message.lines() {
                eprintln!("error: {line}");
            }
            ExitCode::from(f.code)
        }
    }
}

/// Where a command's scene (or sweep) comes from: the file at `path`, else
/// the preset of that name; neither is an error that names the presets.
pub(crate) fn source(path: &std::path::Path, kind: PresetKind) -> Result<Source<'_>, Failure> {
    let source = Source::find(path, kind);
    if let Source::File(p) = source
        && let Err(e) = p.symlink_metadata()
    {
        let what = match kind {
            PresetKind::Scene => "scene",
            PresetKind::Sweep => "sweep",
            PresetKind::Optimization => "optimization",
        };
        return Err(bad_input(format!(
            "{}: cannot read: {e}; nor is it a preset {what} (presets: {}; `serpens list` describes them)",
            p.display(),
            serpens_scene::presets::names(kind).join(", ")
        )));
    }
    Ok(source)
}

/// Refuse outputs that are the input file `path` (a preset is no file) or each other.
pub(crate) fn refuse_overwriting_input(
    what: &str,
    path: &std::path::Path,
    outputs: &[(&str, &std::path::Path)],
) -> Result<(), Failure> {
    let inputs: Vec<(&str, &std::path::Path)> =
        if path.symlink_metadata().is_ok() { vec![(what, path)] } else { vec![] };
    serpens_files::refuse_same_files(&inputs, outputs).map_err(bad_input)
}

/// Load a scene (a file or a preset); print its warnings (unless `quiet`).
fn load(path: &std::path::Path, quiet: bool) -> Result<Scene, Failure> {
    let scene = Scene::from_source(source(path, PresetKind::Scene)?).map_err(|e| bad_input(e.to_string()))?;
    if !quiet {
        for w in scene.warnings() {
            eprintln!("warning: {}: {w}", scene.origin);
        }
    }
    Ok(scene)
}

/// A flag that SIGINT (Ctrl-C), SIGTERM and SIGHUP (what batch schedulers
/// send on preemption or timeout) set instead of ending the process, so a
/// command can stop between two steps and keep what it wrote.
pub(crate) fn interrupt_flag() -> std::sync::Arc<std::sync::atomic::AtomicBool> {
    let interrupted = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flag = interrupted.clone();
    // Fails only if a handler is already set (e.g. embedded): then the signals keep their default.
    let _ = ctrlc::set_handler(move || flag.store(true, std::sync::atomic::Ordering::SeqCst));
    interrupted
}

fn run(args: RunArgs) -> Result<(), Failure> {
    // A signal stops the run between two steps: the CSV keeps every whole row
    // written so far and the recording every sample; both are moved into
    // place; the exit code is 130. Installed first, so that no moment of the
    // run is left to the default handler (which would leave temporary files).
    let interrupted = interrupt_flag();
    // With the CSV on standard output, the timing line and the summary go to standard error.
    let csv_on_stdout = args.csv.as_deref().is_some_and(output::is_stdout);
    let report_out = |text: &str| if csv_on_stdout { eprint!("{text}") } else { emit(text) };
    if !(args.sample_hz > 0.0 && args.sample_hz.is_finite()) {
        return Err(bad_input(format!("--sample-hz must be a number > 0, got {}", args.sample_hz)));
    }
    if let Some(d) = args.duration
        && !(d > 0.0 && d.is_finite())
    {
        return Err(bad_input(format!("--duration must be a number of seconds > 0, got {d}")));
    }
    let (rrd, fallback_rrd) = recording_files(&args);
    let outputs: Vec<(&str, &std::path::Path)> = [("--csv", args.csv.as_deref()), ("--rrd", rrd.as_deref())]
        .into_iter()
        .chain([("the fallback recording", fallback_rrd.as_deref())])
        .filter_map(|(what, path)| Some((what, path?)))
        .collect();
    refuse_overwriting_input("scene", &args.scene, &outputs)?;
    let scene = load(&args.scene, args.quiet)?;
    let sim_settings = scene.simulation();
    let physics = sim_settings.physics && !args.no_physics;
    let mut csv = args.csv.as_deref().map(output::OutputFile::create).transpose().map_err(bad_input)?;
    let dt = sim_settings.dt;
    let duration = args.duration.unwrap_or(sim_settings.duration);
    let steps = step_count(duration, dt);

    if !physics && scene.network().has_feedback() && !args.quiet {
        eprintln!("warning: {}: --no-physics: the feedback has no sensors and is left out", scene.origin);
    }
    let mut sim = Simulation::new(&scene, physics).map_err(bad_input)?;
    let recording = open_recording(&args, &scene)?;
    let warn = |progress: Option<&indicatif::ProgressBar>, warnings: Vec<String>| {
        for w in warnings.into_iter().filter(|_| !args.quiet) {
            match progress {
                Some(bar) => bar.println(format!("warning: {w}")),
                None => eprintln!("warning: {w}"),
            }
        }
    };
    let recording_telemetry = recording.is_some();
    if let Some(recording) = recording {
        sim.record_to(
            serpens_telemetry::TelemetryPlugin::new(recording)
                .sample_hz(args.sample_hz)
                .with_contacts(args.contacts),
        );
    }
    warn(None, sim.telemetry_warnings());
    if let Some(csv) = csv.as_mut() {
        csv.row(sim.columns()).map_err(run_failure)?;
    }
    let progress = (!args.quiet && std::io::stderr().is_terminal()).then(|| {
        let bar = indicatif::ProgressBar::new(steps);
        bar.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {msg} simulated, {elapsed} elapsed, ETA {eta}")
                .expect("valid template"),
        );
        bar
    });
    let mut summaries: Vec<summary::Summary> = scene.robots().iter().map(|_| Default::default()).collect();
    let mut sampler = serpens_cpg::Sampler::new(args.sample_hz);
    // The summary's samples are taken only when it is printed; with neither
    // a CSV nor a summary nothing runs between two steps.
    let summarize = !args.quiet;
    let mut sample = |sim: &mut Simulation, csv: &mut Option<output::OutputFile>| -> Result<(), Failure> {
        let t = sim.time();
        if !sampler.take(t, dt) || (csv.is_none() && !summarize) {
            return Ok(());
        }
        let snapshots = sim.snapshots();
        if let Some(csv) = csv.as_mut() {
            csv.row(sim.row(&snapshots)).map_err(run_failure)?;
        }
        if summarize {
            for (i, (summary, snapshot)) in summaries.iter_mut().zip(snapshots).enumerate() {
                summary.record(t, snapshot, &sim.lock_errors(i));
            }
        }
        Ok(())
    };
    let started = Instant::now();
    let mut stepping = std::time::Duration::ZERO;
    let mut stepped = 0u64;
    sample(&mut sim, &mut csv)?;
    for step in 1..=steps {
        if interrupted.load(std::sync::atomic::Ordering::SeqCst) {
            break;
        }
        let step_started = args.timing.then(Instant::now);
        let result = sim.step();
        if let Some(t) = step_started {
            stepping += t.elapsed();
            stepped += 1;
        }
        if let Err(e) = result {
            // The recording of a run that diverged shows how it did: keep it.
            let kept = sim.finish_recording().ok().and_then(|f| f.file);
            let kept =
                kept.map_or(String::new(), |p| format!("; the recording up to then is in {}", p.display()));
            return Err(run_failure(format!("{e}{kept}")));
        }
        sample(&mut sim, &mut csv)?;
        if step % 64 == 0 {
            warn(progress.as_ref(), sim.telemetry_warnings());
            if let Some(bar) = &progress {
                bar.set_position(step);
                bar.set_message(format!("{:.1} s / {duration:.1} s", sim.time()));
            }
        }
    }
    if let Some(bar) = progress {
        bar.finish_and_clear();
    }
    let wall = started.elapsed().as_secs_f64();
    warn(None, sim.telemetry_warnings());
    let finish_started = Instant::now();
    let finished = sim.finish_recording().map_err(run_failure)?;
    let finishing = finish_started.elapsed();
    warn(None, finished.warnings);
    let recorded = finished.file;
    if let Some(csv) = csv {
        csv.finish().map_err(run_failure)?;
    }
    if interrupted.load(std::sync::atomic::Ordering::SeqCst) {
        let kept: Vec<String> = args
            .csv
            .iter()
            .map(|p| format!("{} holds every row up to then", p.display()))
            .chain(recorded.iter().map(|p| format!("{} is a complete recording up to then", p.display())))
            .collect();
        let kept = if kept.is_empty() { String::new() } else { format!("; {}", kept.join("; ")) };
        return Err(Failure { code: 130, message: format!("interrupted at t = {:.6} s{kept}", sim.time()) });
    }
    if args.timing && stepped > 0 {
        let per_step = stepping.as_secs_f64() / stepped as f64;
        let line = format!(
            "timing: {:.3} us/step over {stepped} steps ({:.0}× real time)\n",
            per_step * 1e6,
            dt / per_step
        );
        report_out(&line);
        if recording_telemetry {
            report_out(&format!("timing: recording finished in {:.1} ms\n", finishing.as_secs_f64() * 1e3));
        }
    }
    if !args.quiet {
        let t_end = sim.time();
        let mut report = String::new();
        let _ = writeln!(
            report,
            "{}: {t_end:.3} s simulated ({steps} RK4 steps of {dt:.6} s) in {wall:.2} s ({:.0}× real time)\n",
            scene.name,
            t_end / wall.max(1e-9)
        );
        let several = scene.robots().len() > 1;
        for (i, (robot, summary)) in scene.robots().iter().zip(&summaries).enumerate() {
            if several {
                let [x, y] = robot.origin;
                let _ = writeln!(
                    report,
                    "{}robot `{}` (started at ({x}, {y}) m, heading {:.1}°)\n",
                    if i > 0 { "\n" } else { "" },
                    robot.name,
                    robot.heading.to_degrees()
                );
            }
            report += &summary.render(&robot.network, t_end);
            let frequency = robot.network.units.first().map_or(0.0, |u| u.frequency);
            match sim.robot_metrics(i, robot.body.length(), frequency) {
                Some(m) if m.window > 0.0 => {
                    report += "\n";
                    report += &summary::render_metrics(&m, &robot.network, &robot.body);
                }
                Some(_) if !args.quiet => eprintln!(
                    "warning: the run ended at {t_end} s, before its steady window (after {} s): no gait metrics",
                    serpens_physics::STEADY_AFTER
                ),
                _ => {}
            }
        }
        if let Some(path) = args.csv.as_deref().filter(|p| !output::is_stdout(p)) {
            let _ = writeln!(report, "\nCSV: {}", path.display());
        }
        if let Some(path) = &recorded {
            let _ =
                writeln!(report, "recording: {} (open it with `rerun {}`)", path.display(), path.display());
        }
        report_out(&report);
    }
    Ok(())
}

/// The `.rrd` file `run` writes, and the one it falls back to when no viewer
/// answers: `--rrd FILE`, or `runs/<scene file stem>.rrd` unless `--no-rrd`.
fn recording_files(args: &RunArgs) -> (Option<PathBuf>, Option<PathBuf>) {
    let viewer = args.connect.is_some() || args.spawn;
    let default_file = (!args.no_rrd).then(|| {
        let stem = args.scene.file_stem().map_or_else(|| "run".into(), |s| s.to_string_lossy().into_owned());
        PathBuf::from("runs").join(format!("{stem}.rrd"))
    });
    match (&args.rrd, viewer) {
        (Some(path), _) => (Some(path.clone()), None),
        (None, true) => (None, default_file),
        (None, false) => (default_file, None),
    }
}

/// The recording `run` writes: `--rrd FILE`, a viewer (`--connect`,
/// `--spawn`), or by default `runs/<scene file stem>.rrd`; `None` with
/// `--no-rrd` and no viewer.
fn open_recording(args: &RunArgs, scene: &Scene) -> Result<Option<serpens_telemetry::Recording>, Failure> {
    let viewer = args.connect.is_some() || args.spawn;
    let (file, fallback_file) = recording_files(args);
    if file.is_none() && !viewer {
        return Ok(None);
    }
    let options = serpens_telemetry::RecordingOptions {
        name: scene.name.clone(),
        file,
        connect: args.connect.clone(),
        spawn: args.spawn,
        fallback_file,
        create_dirs: args.rrd.is_none(),
        no_footer: args.no_footer,
    };
    serpens_telemetry::Recording::open(&options).map(Some).map_err(|e| bad_input(e.to_string()))
}

fn plot(args: PlotArgs) -> Result<(), Failure> {
    let PlotArgs { csv, output, width, height, robot, .. } = &args;
    let (csv, output) = (csv.as_path(), output.as_path());
    let mut inputs = vec![("CSV", csv)];
    inputs.extend(args.scene.as_deref().map(|s| ("--scene", s)));
    for (what, input) in inputs {
        refuse_overwriting_input(what, input, &[("-o", output)])?;
    }
    let mut figure = serpens_plot::Figure::new(String::new(), *width, *height);
    figure.panels =
        serpens_plot::PanelKind::parse_list(&args.panels).map_err(|e| bad_input(format!("--panels: {e}")))?;
    figure.joints = args.joints.as_deref().map(parse_joints).transpose()?;
    let mut scene = args.scene.as_deref().map(|path| load(path, true)).transpose()?;
    let text = match Source::find(csv, PresetKind::Scene) {
        Source::Preset(preset) => {
            let run = preset.scene().map_err(|e| bad_input(e.to_string()))?;
            eprintln!(
                "running preset {} ({} s simulated) to plot it",
                preset.name,
                run.simulation().duration
            );
            let text = preset_csv(&run, 100.0)?;
            scene.get_or_insert(run);
            text
        }
        Source::File(_) => {
            let text =
                std::fs::read(csv).map_err(|e| bad_input(format!("{}: cannot read: {e}", csv.display())))?;
            String::from_utf8(text)
                .map_err(|_| bad_input(format!("{}: not a UTF-8 text file", csv.display())))?
        }
    };
    let table =
        serpens_plot::RunTable::parse(&text).map_err(|e| bad_input(format!("{}: {e}", csv.display())))?;
    let mut title = csv.file_stem().map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    let robots = table.robots();
    let table = match (robots.first(), robot.clone()) {
        (None, None) => table,
        (None, Some(name)) => {
            return Err(bad_input(format!("{}: --robot {name}: the run has one robot", csv.display())));
        }
        (Some(first), name) => {
            let name = name.unwrap_or_else(|| first.clone());
            let Some(one) = table.robot(&name) else {
                return Err(bad_input(format!(
                    "{}: no robot `{name}` in the run (its robots: {})",
                    csv.display(),
                    robots.join(", ")
                )));
            };
            title = format!("{title} — {name}");
            if robots.len() > 1 {
                eprintln!("plotting robot `{name}` of {} (--robot NAME for another)", robots.join(", "));
            }
            one
        }
    };
    if let Some(scene) = &scene {
        let chosen = robot.clone().or_else(|| robots.first().cloned());
        let of_scene = scene.robots().iter().find(|r| chosen.as_ref().is_none_or(|name| *name == r.name));
        if let Some(one) = of_scene {
            (figure.windows, figure.phase_pairs) = scene_marks(&one.network, scene.simulation().duration);
        }
    }
    figure.title = title;
    let svg = output.extension().is_some_and(|e| e.eq_ignore_ascii_case("svg"));
    let bytes = if svg { figure.svg(&table).map(String::into_bytes) } else { figure.png(&table) }
        .map_err(|e| bad_input(e.to_string()))?;
    let mut file = output::OutputFile::create(output).map_err(bad_input)?;
    file.write_all(&bytes).map_err(run_failure)?;
    file.finish().map_err(run_failure)?;
    emit(&format!(
        "{}: {width}×{height} {}, {} rows of {}\n",
        output.display(),
        if svg { "SVG" } else { "PNG" },
        table.time().len(),
        csv.display()
    ));
    Ok(())
}

/// `yaw.0,pitch.3` as `(unit, joint)` pairs.
fn parse_joints(list: &str) -> Result<Vec<(String, usize)>, Failure> {
    list.split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|joint| {
            joint
                .rsplit_once('.')
                .and_then(|(unit, k)| Some((unit.to_string(), k.parse().ok()?)))
                .filter(|(unit, _)| !unit.is_empty())
                .ok_or_else(|| bad_input(format!("--joints: `{joint}` is not UNIT.INDEX (e.g. yaw.3)")))
        })
        .collect()
}

/// What a scene adds to a figure of a robot's run: its transition windows
/// `[t1, t1 + D]`, and for each RGL coupling (unit `b` leads unit `a` by `ϕ`
/// at lock) the bias that `θ_b − θ_a` locks to, following the curves of the
/// transitions of that bias.
fn scene_marks(
    network: &serpens_model::network::NetworkSpec,
    end: f64,
) -> (Vec<(f64, f64)>, Vec<serpens_plot::PhasePair>) {
    use serpens_model::network::{CouplingParameter, TransitionTarget};
    let windows = network
        .transitions
        .iter()
        .map(|s| (s.transition.start, s.transition.start + s.transition.duration))
        .collect();
    let pairs = network
        .rhythm_couplings
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let mut moves: Vec<_> = network
                .transitions
                .iter()
                .filter(|s| {
                    s.target
                        == TransitionTarget::Coupling { coupling: i, parameter: CouplingParameter::PhaseBias }
                })
                .map(|s| &s.transition)
                .collect();
            moves.sort_by(|p, q| p.start.total_cmp(&q.start));
            // Each transition's own curve (sigmoid, smootherstep, step), 64 points.
            let mut bias = vec![(0.0, c.phase_bias)];
            for t in moves {
                let curve = t.from_value(bias.last().map_or(c.phase_bias, |p| p.1));
                let (from, to) = (t.begins().max(0.0), t.ends());
                bias.push((from, curve.from));
                bias.extend((0..=64).map(|i| {
                    let at = from + (to - from) * i as f64 / 64.0;
                    (at, curve.at(at).value)
                }));
            }
            let (last_t, last) = bias.last().copied().unwrap_or((0.0, c.phase_bias));
            bias.push((end.max(last_t), last));
            let name = |u: usize| network.units[u].name.clone();
            serpens_plot::PhasePair { a: name(c.a), b: name(c.b), bias }
        })
        .collect();
    (windows, pairs)
}

/// A scene's whole run as CSV text sampled at `sample_hz` (what `run --csv` writes).
fn preset_csv(scene: &Scene, sample_hz: f64) -> Result<String, Failure> {
    let settings = scene.simulation();
    let dt = settings.dt;
    let mut sim = Simulation::new(scene, settings.physics).map_err(bad_input)?;
    let mut sampler = serpens_cpg::Sampler::new(sample_hz);
    let mut text = output::csv_line(sim.columns());
    for step in 0..=step_count(settings.duration, dt) {
        if step > 0 {
            sim.step().map_err(run_failure)?;
        }
        if sampler.take(sim.time(), dt) {
            let snapshots = sim.snapshots();
            text += &output::csv_line(sim.row(&snapshots));
        }
    }
    Ok(text)
}

/// RK4 steps of `dt` that cover `duration` (at least one).
fn export_mjcf(path: &std::path::Path, output: &std::path::Path) -> Result<(), Failure> {
    refuse_overwriting_input("scene", path, &[("-o", output)])?;
    let scene = load(path, false)?;
    let mut file = output::OutputFile::create(output).map_err(bad_input)?;
    file.write_all(mjcf::mjcf(&scene).as_bytes()).map_err(run_failure)?;
    file.finish().map_err(run_failure)?;
    if let [first, _, ..] = scene.robots() {
        eprintln!(
            "warning: {}: the scene places {} robots; the model is of the first, `{}`",
            scene.origin,
            scene.robots().len(),
            first.name
        );
    }
    if scene.body().friction.anisotropic.is_some() {
        eprintln!(
            "warning: {}: anisotropic friction has no MJCF equivalent; the model uses the isotropic coefficient",
            scene.origin
        );
    }
    emit(&format!(
        "{}: {} joints, {} actuators\n",
        output.display(),
        scene.body().joints.len(),
        scene.body().joints.len()
    ));
    Ok(())
}

fn check(path: &std::path::Path) -> Result<(), Failure> {
    let scene = load(path, false)?;
    let mut out = String::new();
    macro_rules! outln {
        ($out:ident, $($arg:tt)*) => { let _ = writeln!($out, $($arg)*); };
    }
    let sim = scene.simulation();
    let max_dt = scene.robots().iter().map(|r| r.network.max_stable_dt()).fold(f64::INFINITY, f64::min);
    outln!(out, "scene `{}` ({})", scene.name, scene.origin);
    outln!(
        out,
        "simulation: dt {:.6} s (RK4, stable up to {max_dt:.6} s), duration {} s, physics {}, seed {}",
        sim.dt,
        sim.duration,
        if sim.physics { "on" } else { "off" },
        sim.seed
    );
    let several = scene.robots().len() > 1;
    if several {
        outln!(
            out,
            "{} robots, {}colliding with each other",
            scene.robots().len(),
            if sim.robot_collisions { "" } else { "not " }
        );
    }
    for robot in scene.robots() {
        let (spec, body) = (&robot.network, &robot.body);
        if several {
            let [x, y] = robot.origin;
            outln!(
                out,
                "\nrobot `{}` at ({x}, {y}) m, heading {:.1}°:",
                robot.name,
                robot.heading.to_degrees()
            );
        }
        let joints = spec.joint_count();
        let units = spec.units.len();
        let couplings: usize = spec.graph().neurons.iter().map(|n| n.couplings.len()).sum();
        outln!(
            out,
            "network: {units} units, {} interneurons ({units} RGL + {joints} PGL), {joints} motoneurons, {couplings} couplings",
            units + joints
        );
        outln!(out, "\nunits:");
        for (u, unit) in spec.units.iter().enumerate() {
            let axis = body.joints.iter().find(|j| j.unit == u).map_or([0.0; 3], |j| j.axis);
            let j0 = &unit.joints[0];
            outln!(
                out,
                "  {:<10} {:>2} joints  axis ({:.3}, {:.3}, {:.3})  f {:.3} Hz  w {}  Δ {:.4} rad  A {:.4}  γ {:.4}  τ {} α {} {:?}",
                unit.name,
                unit.joints.len(),
                axis[0],
                axis[1],
                axis[2],
                unit.frequency,
                unit.weight,
                unit.lag,
                j0.desired.amplitude,
                j0.desired.offset,
                j0.gains.tau,
                j0.gains.alpha,
                j0.gains.mode
            );
            for (k, joint) in unit.joints.iter().enumerate() {
                if let Some(line) = joint_differences(unit, k, joint) {
                    outln!(out, "    [{k}] {line}");
                }
            }
        }
        let mask = spec.mask;
        outln!(out, "\nstart-up mask: σ({} (t − {} s))", mask.steepness, mask.midpoint);
        outln!(out, "\nrhythm couplings:");
        if spec.rhythm_couplings.is_empty() {
            outln!(out, "  none");
        }
        for c in &spec.rhythm_couplings {
            let (a, b) = (&spec.units[c.a].name, &spec.units[c.b].name);
            outln!(out, "  {a} ↔ {b}  w {}  ϕ {:.4} rad ({b} leads {a})", c.weight, c.phase_bias);
        }
        let order: Vec<String> =
            body.joints.iter().map(|j| format!("{}[{}]", spec.units[j.unit].name, j.index)).collect();
        outln!(out, "\nbody: {} joints, head → tail: {}", body.joints.len(), order.join(" "));
        outln!(
            out,
            "  links {} × {} × {} m, {} kg; {:?} joints; motors k {} d {} max {} N·m; limit ±{:.4} rad; friction {}{}",
            body.link.length,
            body.link.width,
            body.link.height,
            body.link.mass,
            body.joint_model,
            body.motor.stiffness,
            body.motor.damping,
            body.motor.max_torque,
            body.joint_limit,
            body.friction.coefficient,
            body.friction.anisotropic.map_or(String::new(), |a| format!(
                " (anisotropic: normal {}, tangential {})",
                a.normal, a.tangential
            ))
        );
        outln!(
            out,
            "  solver: {} substep(s) of {} Gauss–Seidel sweep(s) per step",
            body.solver_iterations,
            body.pgs_iterations
        );
        if !spec.feedback.is_empty() || !spec.phase_feedback.is_empty() {
            outln!(out, "\nfeedback:");
        }
        for f in &spec.feedback {
            let l = &f.law;
            outln!(
                out,
                "  {:<12} {:?} → {}  kp {} ki {}  [{}, {}]  every {} s from {} s",
                f.name,
                f.signal,
                target_name(spec, f.output),
                l.kp,
                l.ki,
                l.min,
                l.max,
                f.period,
                f.start
            );
        }
        for f in &spec.phase_feedback {
            let units: Vec<&str> = f.units.iter().map(|&u| spec.units[u].name.as_str()).collect();
            outln!(
                out,
                "  {:<12} {:?} → PGL phases of {}  σ {}  low-pass {} s from {} s",
                f.name,
                f.signal,
                units.join(", "),
                f.sigma,
                f.time_constant,
                f.start
            );
        }
        outln!(out, "\ntransitions:");
        if spec.transitions.is_empty() {
            outln!(out, "  none");
        }
        for t in &spec.transitions {
            let target = target_name(spec, t.target);
            let tr = &t.transition;
            outln!(
                out,
                "  {target:<28} → {}  from {} s over {} s ({:?})",
                tr.to,
                tr.start,
                tr.duration,
                tr.shape
            );
        }
    }
    outln!(out, "\nok");
    emit(&out);
    Ok(())
}

/// `yaw.Amplitude`, `yaw[3].Lag`, `pitch↔yaw.PhaseBias`, `mask.Midpoint`.
fn target_name(spec: &serpens_model::network::NetworkSpec, target: TransitionTarget) -> String {
    match target {
        TransitionTarget::Unit { unit, parameter } => format!("{}.{parameter:?}", spec.units[unit].name),
        TransitionTarget::Joint { unit, joint, parameter } => {
            format!("{}[{joint}].{parameter:?}", spec.units[unit].name)
        }
        TransitionTarget::Coupling { coupling, parameter } => {
            let c = &spec.rhythm_couplings[coupling];
            format!("{}↔{}.{parameter:?}", spec.units[c.a].name, spec.units[c.b].name)
        }
        TransitionTarget::Mask { parameter } => format!("mask.{parameter:?}"),
    }
}

/// What joint `k` of `unit` sets differently from the unit's first joint (and
/// from the unit's chain), for `check`; `None` if nothing.
fn joint_differences(
    unit: &serpens_model::network::UnitSpec,
    k: usize,
    joint: &serpens_model::network::JointSpec,
) -> Option<String> {
    let j0 = &unit.joints[0];
    let mut parts = Vec::new();
    if joint.frequency != j0.frequency {
        parts.push(format!("f {:.3} Hz", joint.frequency));
    }
    if k > 0 && (joint.weight.is_some() || joint.lag.is_some()) {
        let (w, lag) = unit.pair(k);
        parts.push(format!("pair with [{}]: w {w}  Δ {lag:.4} rad", k - 1));
    }
    if joint.desired != j0.desired {
        let d = &joint.desired;
        parts.push(format!("A {:.4}  γ {:.4}  harmonics {:?}", d.amplitude, d.offset, d.harmonics));
    }
    if joint.gains != j0.gains {
        parts.push(format!("τ {} α {} {:?}", joint.gains.tau, joint.gains.alpha, joint.gains.mode));
    }
    if joint.initial_y != 0.0 || joint.initial_z != 0.0 {
        parts.push(format!("y(0) {}  z(0) {}", joint.initial_y, joint.initial_z));
    }
    (!parts.is_empty()).then(|| parts.join("  "))
}
