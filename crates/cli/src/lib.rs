#![doc = include_str!("../README.md")]

pub mod mjcf;
pub mod optimize;
use serpens_files::output;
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

use serpens_sim::step_count;
pub use serpens_sim::{Simulation, SimulationOptions};
pub use summary::Num;

mod check;
mod export;
mod plot;
mod run;
use check::*;
use export::*;
use plot::*;
use run::*;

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
    Source::existing(path, kind).map_err(bad_input)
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
