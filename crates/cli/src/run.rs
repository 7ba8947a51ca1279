//! `serpens run`: a scene stepped headless, sampled into a CSV and a
//! recording, with a progress bar and a summary at the end.

use super::*;

#[derive(Args, Debug)]
pub(crate) struct RunArgs {
    /// The scene file (RON), or a preset's name (`serpens list`).
    pub(crate) scene: PathBuf,
    /// Simulated time (s); default: the scene's `simulation.duration`.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub(crate) duration: Option<f64>,
    /// Write one row per sample to this CSV file.
    #[arg(long, value_name = "FILE")]
    pub(crate) csv: Option<PathBuf>,
    /// Samples per simulated second in the CSV.
    #[arg(long, value_name = "HZ", default_value_t = 100.0, allow_negative_numbers = true)]
    pub(crate) sample_hz: f64,
    /// Also write every link's state to the CSV (with physics): per link
    /// `i`, head first, `link.i.x y z` (m), `qw qx qy qz`, `vx vy vz` (m/s)
    /// and `wx wy wz` (rad/s), world frame, at the step's end.
    #[arg(long, requires = "csv")]
    pub(crate) csv_links: bool,
    /// Also write the force of the scene's water and mud on every link to
    /// the CSV (with physics): per link `i`, head first, `link.i.medium.fx
    /// fy fz` (N, world frame), over the step that ended.
    #[arg(long, requires = "csv")]
    pub(crate) csv_media: bool,
    /// Record telemetry to this Rerun `.rrd` file [default: runs/<scene>.rrd,
    /// unless streaming to a viewer].
    #[arg(long, value_name = "FILE")]
    pub(crate) rrd: Option<PathBuf>,
    /// Do not write the default recording runs/<scene>.rrd.
    #[arg(long, conflicts_with = "rrd")]
    pub(crate) no_rrd: bool,
    /// Write the recording without its footer (the chunk index, about 1 kB
    /// per chunk, which the writer holds until the end): memory stays flat
    /// however long the run. `rerun rrd verify --check-footers false`
    /// accepts such a file; `rerun rrd optimize` writes one with a footer.
    #[arg(long, conflicts_with = "no_rrd")]
    pub(crate) no_footer: bool,
    /// Stream telemetry live to a running Rerun viewer (start one with `rerun`).
    #[arg(long, value_name = "URL", num_args = 0..=1, default_missing_value = serpens_telemetry::DEFAULT_VIEWER_URL)]
    pub(crate) connect: Option<String>,
    /// Start a Rerun viewer (`rerun` on PATH) and stream to it.
    #[arg(long)]
    pub(crate) spawn: bool,
    /// Also record every link's contact points and the contact forces on
    /// the links (arrows in the 3D view, 2 cm per newton).
    #[arg(long)]
    pub(crate) contacts: bool,
    /// Run the CPG alone, without the robot's physics.
    #[arg(long)]
    pub(crate) no_physics: bool,
    /// No progress bar, no summary: only errors.
    #[arg(long)]
    pub(crate) quiet: bool,
    /// Time the step loop alone (CPG, physics, writeback, metrics and, when
    /// recording, the telemetry's sampling; not the start-up, the CSV or the
    /// summary) and print `timing: X us/step over N steps (Y× real time)`,
    /// even with --quiet; when recording, also how long finishing the
    /// recording took (`timing: recording finished in X ms`: its last batch
    /// sent, encoded, written and closed).
    #[arg(long)]
    pub(crate) timing: bool,
}

/// `serpens run`: the arguments checked, the run set up (outputs opened
/// before any step), stepped with progress, and reported.
pub(crate) fn run(args: RunArgs) -> Result<(), Failure> {
    // A signal stops the run between two steps: the CSV keeps every whole row
    // written so far and the recording every sample; both are moved into
    // place; the exit code is 130. Installed first, so that no moment of the
    // run is left to the default handler (which would leave temporary files).
    let interrupted = interrupt_flag();
    check_arguments(&args)?;
    let mut run = Run::start(&args)?;
    let stepped = run.step_all(&args, &interrupted)?;
    run.finish(&args, stepped, &interrupted)
}

/// Refuse a sample rate or duration that is not a positive number.
fn check_arguments(args: &RunArgs) -> Result<(), Failure> {
    if !(args.sample_hz > 0.0 && args.sample_hz.is_finite()) {
        return Err(bad_input(format!("--sample-hz must be a number > 0, got {}", args.sample_hz)));
    }
    if let Some(d) = args.duration
        && !(d > 0.0 && d.is_finite())
    {
        return Err(bad_input(format!("--duration must be a number of seconds > 0, got {d}")));
    }
    Ok(())
}

/// Print `warnings` (unless `--quiet`), above the progress bar if there is one.
fn warn(args: &RunArgs, progress: Option<&indicatif::ProgressBar>, warnings: Vec<String>) {
    for w in warnings.into_iter().filter(|_| !args.quiet) {
        match progress {
            Some(bar) => bar.println(format!("warning: {w}")),
            None => eprintln!("warning: {w}"),
        }
    }
}

/// A run set up: its scene, simulation, outputs and summaries.
struct Run {
    scene: Scene,
    sim: Simulation,
    csv: Option<output::OutputFile>,
    /// Whether the CSV rows carry the links' states (`--csv-links`).
    csv_links: bool,
    /// Whether they carry the media's force on each link (`--csv-media`).
    csv_media: bool,
    recording: bool,
    summaries: Vec<summary::Summary>,
    sampler: serpens_cpg::Sampler,
    dt: f64,
    duration: f64,
    steps: u64,
}

/// What the step loop measured.
struct Stepped {
    /// Wall time of the loop (s).
    wall: f64,
    /// Time in `Simulation::step` alone, and how many steps it covers (`--timing`).
    stepping: std::time::Duration,
    timed_steps: u64,
}

impl Run {
    /// Load the scene, open every output, build the simulation.
    fn start(args: &RunArgs) -> Result<Run, Failure> {
        let (rrd, fallback_rrd) = recording_files(args);
        let outputs: Vec<(&str, &std::path::Path)> =
            [("--csv", args.csv.as_deref()), ("--rrd", rrd.as_deref())]
                .into_iter()
                .chain([("the fallback recording", fallback_rrd.as_deref())])
                .filter_map(|(what, path)| Some((what, path?)))
                .collect();
        refuse_overwriting_input("scene", &args.scene, &outputs)?;
        let scene = load(&args.scene, args.quiet)?;
        let settings = scene.simulation();
        let physics = settings.physics && !args.no_physics;
        let mut csv = args.csv.as_deref().map(output::OutputFile::create).transpose().map_err(bad_input)?;
        let (dt, duration) = (settings.dt, args.duration.unwrap_or(settings.duration));
        if !physics && scene.network().has_feedback() && !args.quiet {
            eprintln!("warning: {}: --no-physics: the feedback has no sensors and is left out", scene.origin);
        }
        if !physics && !scene.terrain().media.is_empty() && !args.quiet {
            eprintln!(
                "warning: {}: --no-physics: the media have no links to act on and are left out",
                scene.origin
            );
        }
        let options = if physics { SimulationOptions::default() } else { SimulationOptions::cpg_only() };
        let mut sim = Simulation::with_options(&scene, options).map_err(bad_input)?;
        let recording = open_recording(args, &scene)?;
        let recording_telemetry = recording.is_some();
        if let Some(recording) = recording {
            sim.record_to(
                serpens_telemetry::TelemetryPlugin::new(recording)
                    .sample_hz(args.sample_hz)
                    .with_contacts(args.contacts),
            );
        }
        warn(args, None, sim.telemetry_warnings());
        if let Some(csv) = csv.as_mut() {
            let mut header = sim.columns();
            if args.csv_links {
                header.extend(sim.link_columns());
            }
            if args.csv_media {
                header.extend(sim.medium_columns());
            }
            csv.row(header).map_err(run_failure)?;
        }
        Ok(Run {
            summaries: scene.robots().iter().map(|_| Default::default()).collect(),
            scene,
            sim,
            csv,
            csv_links: args.csv_links,
            csv_media: args.csv_media,
            recording: recording_telemetry,
            sampler: serpens_cpg::Sampler::new(args.sample_hz),
            dt,
            duration,
            steps: step_count(duration, dt),
        })
    }

    /// A CSV row and the summaries' samples, when the sampler is due. The
    /// summary's samples are taken only when it is printed; with neither a
    /// CSV nor a summary nothing runs between two steps.
    fn sample(&mut self, summarize: bool) -> Result<(), Failure> {
        let t = self.sim.time();
        if !self.sampler.take(t, self.dt) || (self.csv.is_none() && !summarize) {
            return Ok(());
        }
        let snapshots = self.sim.snapshots();
        if let Some(csv) = self.csv.as_mut() {
            let mut row = self.sim.row(&snapshots);
            if self.csv_links {
                row.extend(self.sim.link_row());
            }
            if self.csv_media {
                row.extend(self.sim.medium_row());
            }
            csv.row(row).map_err(run_failure)?;
        }
        if summarize {
            for (i, (summary, snapshot)) in self.summaries.iter_mut().zip(snapshots).enumerate() {
                summary.record(t, snapshot, &self.sim.lock_errors(i));
            }
        }
        Ok(())
    }

    /// Every step (until a signal), sampled, with a progress bar on a terminal;
    /// a step that fails ends the run with its error (the recording kept).
    fn step_all(
        &mut self,
        args: &RunArgs,
        interrupted: &std::sync::atomic::AtomicBool,
    ) -> Result<Stepped, Failure> {
        let progress = (!args.quiet && std::io::stderr().is_terminal()).then(|| {
            let bar = indicatif::ProgressBar::new(self.steps);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{bar:40} {msg} simulated, {elapsed} elapsed, ETA {eta}",
                )
                .expect("valid template"),
            );
            bar
        });
        let summarize = !args.quiet;
        let started = Instant::now();
        let (mut stepping, mut timed_steps) = (std::time::Duration::ZERO, 0u64);
        self.sample(summarize)?;
        for step in 1..=self.steps {
            if interrupted.load(std::sync::atomic::Ordering::SeqCst) {
                break;
            }
            let step_started = args.timing.then(Instant::now);
            let result = self.sim.step();
            if let Some(t) = step_started {
                stepping += t.elapsed();
                timed_steps += 1;
            }
            if let Err(e) = result {
                // The recording of a run that diverged shows how it did: keep it.
                let kept = self.sim.finish_recording().ok().and_then(|f| f.file);
                let kept = kept
                    .map_or(String::new(), |p| format!("; the recording up to then is in {}", p.display()));
                return Err(run_failure(format!("{e}{kept}")));
            }
            self.sample(summarize)?;
            if step % 64 == 0 {
                warn(args, progress.as_ref(), self.sim.telemetry_warnings());
                if let Some(bar) = &progress {
                    bar.set_position(step);
                    bar.set_message(format!("{:.1} s / {:.1} s", self.sim.time(), self.duration));
                }
            }
        }
        if let Some(bar) = progress {
            bar.finish_and_clear();
        }
        Ok(Stepped { wall: started.elapsed().as_secs_f64(), stepping, timed_steps })
    }

    /// Finish the recording and the CSV (moved into place), then: exit 130
    /// after a signal, else the timing lines and the summary.
    fn finish(
        mut self,
        args: &RunArgs,
        stepped: Stepped,
        interrupted: &std::sync::atomic::AtomicBool,
    ) -> Result<(), Failure> {
        warn(args, None, self.sim.telemetry_warnings());
        let finish_started = Instant::now();
        let finished = self.sim.finish_recording().map_err(run_failure)?;
        let finishing = finish_started.elapsed();
        warn(args, None, finished.warnings);
        let recorded = finished.file;
        if let Some(csv) = self.csv.take() {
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
            return Err(Failure {
                code: 130,
                message: format!("interrupted at t = {:.6} s{kept}", self.sim.time()),
            });
        }
        // With the CSV on standard output, the timing line and the summary go to standard error.
        let csv_on_stdout = args.csv.as_deref().is_some_and(output::is_stdout);
        let report_out = |text: &str| if csv_on_stdout { eprint!("{text}") } else { emit(text) };
        if args.timing && stepped.timed_steps > 0 {
            let per_step = stepped.stepping.as_secs_f64() / stepped.timed_steps as f64;
            report_out(&format!(
                "timing: {:.3} us/step over {} steps ({:.0}× real time)\n",
                per_step * 1e6,
                stepped.timed_steps,
                self.dt / per_step
            ));
            if self.recording {
                report_out(&format!(
                    "timing: recording finished in {:.1} ms\n",
                    finishing.as_secs_f64() * 1e3
                ));
            }
        }
        if !args.quiet {
            report_out(&self.report(args, stepped.wall, recorded.as_deref()));
        }
        Ok(())
    }

    /// The summary: time simulated, each robot's CPG and gait metrics, the files written.
    fn report(&self, args: &RunArgs, wall: f64, recorded: Option<&std::path::Path>) -> String {
        let (scene, t_end) = (&self.scene, self.sim.time());
        let mut report = String::new();
        let _ = writeln!(
            report,
            "{}: {t_end:.3} s simulated ({} RK4 steps of {:.6} s) in {wall:.2} s ({:.0}× real time)\n",
            scene.name,
            self.steps,
            self.dt,
            t_end / wall.max(1e-9)
        );
        let several = scene.robots().len() > 1;
        for (i, (robot, summary)) in scene.robots().iter().zip(&self.summaries).enumerate() {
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
            match self.sim.robot_metrics(i, robot.body.length(), frequency) {
                Some(m) if m.window > 0.0 => {
                    report += "\n";
                    report += &summary::render_metrics(&m, &robot.network, &robot.body);
                    if let Some(work) = self.sim.media_work(i) {
                        report += &summary::render_media(&work, &self.scene.terrain().media, m.energy);
                    }
                    report += &summary::render_triggers(&self.sim.trigger_times(i));
                }
                Some(_) => eprintln!(
                    "warning: the run ended at {t_end} s, before its steady window (after {} s): no gait metrics",
                    serpens_physics::STEADY_AFTER
                ),
                None => {}
            }
        }
        if let Some(path) = args.csv.as_deref().filter(|p| !output::is_stdout(p)) {
            let _ = writeln!(report, "\nCSV: {}", path.display());
        }
        if let Some(path) = recorded {
            let _ =
                writeln!(report, "recording: {} (open it with `rerun {}`)", path.display(), path.display());
        }
        report
    }
}

/// The `.rrd` file `run` writes, and the one it falls back to when no viewer
/// answers: `--rrd FILE`, or `runs/<scene file stem>.rrd` unless `--no-rrd`.
pub(crate) fn recording_files(args: &RunArgs) -> (Option<PathBuf>, Option<PathBuf>) {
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
pub(crate) fn open_recording(
    args: &RunArgs,
    scene: &Scene,
) -> Result<Option<serpens_telemetry::Recording>, Failure> {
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
