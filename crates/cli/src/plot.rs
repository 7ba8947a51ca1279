//! `serpens plot`: a run's CSV (or a preset, run first) drawn as a PNG or
//! SVG, with the scene's transition windows and phase biases marked.

use super::*;

#[derive(Args, Debug)]
pub(crate) struct PlotArgs {
    /// The CSV of a run (`serpens run SCENE --csv RUN.csv`), or a
    /// preset's name (run first, sampled at 100 Hz).
    pub(crate) csv: PathBuf,
    /// The figure to write: PNG, or SVG when the name ends in `.svg`.
    #[arg(short, long, value_name = "FIG.png")]
    pub(crate) output: PathBuf,
    /// Width in pixels.
    #[arg(long, default_value_t = 1600)]
    pub(crate) width: u32,
    /// Height in pixels.
    #[arg(long, default_value_t = 1000)]
    pub(crate) height: u32,
    /// With several robots in the run: which one (default: the first).
    #[arg(long, value_name = "NAME")]
    pub(crate) robot: Option<String>,
    /// The panels, in order: layers, mnl, torques, phases, com.
    #[arg(long, value_name = "LIST", default_value = "layers,mnl,torques,com")]
    pub(crate) panels: String,
    /// Torques only of these joints, e.g. `yaw.0,yaw.3`.
    #[arg(long, value_name = "U.k,...")]
    pub(crate) joints: Option<String>,
    /// The run's scene (a file or a preset's name): its transition windows are
    /// shaded and its RGL phase biases drawn (implied when plotting a preset).
    #[arg(long, value_name = "SCENE")]
    pub(crate) scene: Option<PathBuf>,
}

pub(crate) fn plot(args: PlotArgs) -> Result<(), Failure> {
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
pub(crate) fn parse_joints(list: &str) -> Result<Vec<(String, usize)>, Failure> {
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
pub(crate) fn scene_marks(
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
pub(crate) fn preset_csv(scene: &Scene, sample_hz: f64) -> Result<String, Failure> {
    let settings = scene.simulation();
    let dt = settings.dt;
    let mut sim = Simulation::new(scene).map_err(bad_input)?;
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
