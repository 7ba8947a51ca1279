//! The `serpens` command line: exit codes, messages, the CSV contract.

mod common;

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use serpens::scene::Scene;

/// The binary, run in a scratch directory: the default recording
/// (`runs/<scene>.rrd`) lands there, not in the repository.
fn serpens() -> Command {
    let scratch = std::env::temp_dir().join(format!("serpens-cli-tests-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).unwrap();
    let mut cmd = Command::cargo_bin("serpens").unwrap();
    cmd.current_dir(scratch);
    cmd
}

fn scene(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name)
}

fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Run and check the exit code; return stdout and stderr.
fn expect(cmd: &mut Command, code: i32) -> (String, String) {
    let out = cmd.output().unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(code), "stderr:\n{err}");
    assert!(!err.contains("panicked") && !err.contains("backtrace"), "{err}");
    (String::from_utf8_lossy(&out.stdout).into_owned(), err)
}

#[test]
fn check_prints_the_network() {
    let (out, _) = expect(serpens().args(["check"]).arg(scene("sidewinding.ron")), 0);
    assert!(out.contains("network: 2 units, 14 interneurons (2 RGL + 12 PGL), 12 motoneurons"), "{out}");
    assert!(out.contains("pitch ↔ yaw  w 80  ϕ 0.7854 rad (yaw leads pitch)"), "{out}");
    assert!(out.contains("head → tail: pitch[0] yaw[0] pitch[1]"), "{out}");
    assert!(out.trim_end().ends_with("ok"));
}

#[test]
fn bad_scenes_exit_2_with_the_location() {
    let bad = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_scenes");
    let (_, err) = expect(serpens().arg("check").arg(bad.join("many_errors.ron")), 2);
    assert_eq!(err.lines().count(), 7, "{err}");
    assert!(err.lines().all(|l| l.starts_with("error: ")), "{err}");
    assert!(err.contains("units[1].motoneuron.tau: must be > 0 s"));
    let (_, err) = expect(serpens().arg("run").arg(bad.join("syntax_unknown_field.ron")), 2);
    assert!(err.contains("syntax_unknown_field.ron:3:36: Unexpected field named `frequncy`"), "{err}");
    let (_, err) = expect(serpens().args(["run", "no/such/scene.ron"]), 2);
    assert!(err.starts_with("error: no/such/scene.ron: cannot read"), "{err}");
    let (_, err) = expect(serpens().args(["check", env!("CARGO_MANIFEST_DIR")]), 2);
    assert!(err.contains("is a directory"), "{err}");
}

#[test]
fn bad_arguments_exit_2() {
    let f8 = scene("figure8.ron");
    let (_, err) = expect(serpens().arg("run").arg(&f8).args(["--sample-hz", "0"]), 2);
    assert!(err.contains("--sample-hz must be a number > 0"), "{err}");
    let (_, err) = expect(serpens().arg("run").arg(&f8).args(["--duration", "-3"]), 2);
    assert!(err.contains("--duration must be"), "{err}");
    expect(serpens().args(["run", "--bogus"]), 2);
    expect(serpens().arg("frobnicate"), 2);
}

#[test]
fn run_writes_the_csv_contract() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("f8.csv");
    let (out, _) = expect(
        serpens().arg("run").arg(scene("figure8.ron")).arg("--csv").arg(&csv).args([
            "--duration",
            "2",
            "--sample-hz",
            "10",
        ]),
        0,
    );
    assert!(out.contains("locked after"), "summary:\n{out}");
    assert!(out.contains("unit1 → unit2"), "{out}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let mut expected = vec!["t".to_string(), "rgl.unit1.theta".into(), "rgl.unit2.theta".into()];
    for u in ["unit1", "unit2"] {
        for k in 0..2 {
            expected.extend([format!("pgl.{u}.{k}.theta"), format!("mnl.{u}.{k}.y"), format!("out.{u}.{k}")]);
        }
    }
    assert_eq!(header, expected.join(","));
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len(), 21, "t = 0, 0.1, …, 2.0");
    assert_eq!(rows[0][0], 0.0);
    let dt = 1.0 / 240.0;
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(row.len(), expected.len());
        // The first step at or after each sample instant, at an exact multiple of dt.
        let t = row[0];
        let steps = (t / dt).round();
        assert_eq!(t, steps * dt);
        assert!(t >= i as f64 * 0.1 - 1e-12 && t - dt < i as f64 * 0.1 + 1e-12, "row {i}: t = {t}");
    }
    // Phases are unwrapped: 2 s at 0.3 Hz is 3.77 rad, beyond π.
    assert!(rows.last().unwrap()[1] > std::f64::consts::PI);
}

#[test]
fn quiet_prints_nothing() {
    let (out, err) =
        expect(serpens().arg("run").arg(scene("sidewinding.ron")).args(["--quiet", "--duration", "1"]), 0);
    assert!(out.is_empty() && err.is_empty(), "stdout {out:?} stderr {err:?}");
    let (out, _) = expect(serpens().arg("run").arg(scene("sidewinding.ron")).args(["--duration", "3"]), 0);
    assert!(out.contains("mean velocity") && out.contains("peak |torque|"), "{out}");
    let (out, _) = expect(
        serpens().arg("run").arg(scene("sidewinding.ron")).args(["--duration", "3", "--no-physics"]),
        0,
    );
    assert!(!out.contains("mean velocity"), "{out}");
}

#[test]
fn with_physics_the_csv_gains_the_robot_columns() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("sw.csv");
    expect(
        serpens().arg("run").arg(scene("sidewinding.ron")).arg("--csv").arg(&csv).args([
            "--duration",
            "1",
            "--quiet",
        ]),
        0,
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    // t, 2 RGL, 12 × (pgl, mnl, out), 12 × (angle, velocity, torque), com.x/y/z, heading.
    assert_eq!(header.len(), 1 + 2 + 36 + 36 + 4);
    assert_eq!(
        header[39..45],
        [
            "joint.pitch.0.angle",
            "joint.pitch.0.velocity",
            "joint.pitch.0.torque",
            "joint.pitch.1.angle",
            "joint.pitch.1.velocity",
            "joint.pitch.1.torque"
        ]
    );
    assert_eq!(header[75..], ["com.x", "com.y", "com.z", "heading"]);
    assert_eq!(text.lines().count(), 1 + 101);
    let last: Vec<f64> = text.lines().last().unwrap().split(',').map(|v| v.parse().unwrap()).collect();
    // The robot rests on the ground (z up): its COM is about half a link high.
    let z = last[header.iter().position(|c| *c == "com.z").unwrap()];
    assert!((0.0..0.1).contains(&z), "com.z = {z}");
}

/// `--csv-links`: each link's pose and twist, head first; the COM is their
/// mean (equal links), the quaternions are unit, and each link's position
/// moves by its velocity over a step (its velocity is the step's own).
#[test]
fn csv_links_writes_every_links_state_at_the_steps_end() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("sw.csv");
    let dt = 1.0 / 240.0;
    expect(
        serpens().arg("run").arg(scene("sidewinding.ron")).arg("--csv").arg(&csv).args([
            "--csv-links",
            "--sample-hz",
            "240",
            "--duration",
            "3",
            "--quiet",
        ]),
        0,
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let links = 13;
    assert_eq!(header.len(), 1 + 2 + 36 + 36 + 4 + 13 * links);
    assert_eq!(header[79..92], serpens::model::columns::link(0).each_ref().map(String::as_str));
    assert_eq!(header.last(), Some(&"link.12.wz"));
    let col = |name: &str| header.iter().position(|c| *c == name).unwrap();
    let rows: Vec<Vec<f64>> =
        text.lines().skip(1).map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    let (mut moved, mut fresh, mut stale) = (0.0, 0.0, 0.0);
    for (k, row) in rows.iter().enumerate() {
        for (axis, com) in ["x", "y", "z"].iter().zip(["com.x", "com.y", "com.z"]) {
            let mean = (0..links).map(|i| row[col(&format!("link.{i}.{axis}"))]).sum::<f64>() / links as f64;
            assert!(
                (mean - row[col(com)]).abs() < 1e-9,
                "t = {}: {com} {} vs links {mean}",
                row[0],
                row[col(com)]
            );
        }
        for i in 0..links {
            let q: f64 =
                ["qw", "qx", "qy", "qz"].iter().map(|c| row[col(&format!("link.{i}.{c}"))].powi(2)).sum();
            // rapier keeps poses in f32 (and renormalizes them).
            assert!((q - 1.0).abs() < 1e-5, "t = {}: link {i}'s quaternion has norm² {q}", row[0]);
        }
        if k == 0 || row[0] < 1.0 {
            continue;
        }
        for i in 0..links {
            for axis in ["x", "y", "z"] {
                let v = |r: &[f64]| r[col(&format!("link.{i}.v{axis}"))];
                let x = |r: &[f64]| r[col(&format!("link.{i}.{axis}"))];
                let step = (x(row) - x(&rows[k - 1])) / dt;
                moved += step.powi(2);
                fresh += (step - v(row)).powi(2);
                stale += (step - v(&rows[k - 1])).powi(2);
            }
        }
    }
    // The multibody moves its joint coordinates by the step's generalized
    // velocities: a link's centre moves by its end-of-step velocity to first
    // order (the chain's rotations bend the path by a few %), while the last
    // step's velocity is off by the step's change of velocity as well
    // (measured: 3.6 % and 6.5 % of the RMS displacement).
    let (moved, fresh, stale) = (moved.sqrt(), fresh.sqrt(), stale.sqrt());
    assert!(
        fresh < 0.05 * moved && fresh < 0.75 * stale,
        "RMS {moved}: off the step's velocity {fresh}, the last's {stale}"
    );
    let (_, err) = expect(serpens().args(["run", "sidewinding", "--csv-links", "--no-rrd"]), 2);
    assert!(err.contains("--csv"), "{err}");
}

#[test]
fn an_unwritable_csv_fails_before_the_run() {
    let (_, err) =
        expect(serpens().arg("run").arg(scene("figure8.ron")).args(["--csv", "/no/such/dir/out.csv"]), 2);
    assert!(err.contains("/no/such/dir/out.csv: cannot write"), "{err}");
}

#[test]
fn a_diverging_run_exits_1_and_leaves_no_csv() {
    let dir = tempfile::tempdir().unwrap();
    let scene_path = dir.path().join("huge.ron");
    std::fs::write(
        &scene_path,
        "(simulation: (physics: false), units: [(name: \"a\", joints: 2, amplitude: 1e308)])",
    )
    .unwrap();
    let csv = dir.path().join("out.csv");
    let (_, err) = expect(serpens().arg("run").arg(&scene_path).arg("--csv").arg(&csv), 1);
    let err = err.lines().find(|l| l.starts_with("error: ")).expect("an error line").to_string();
    assert!(err.starts_with("error: at t = "), "{err}");
    assert!(err.contains("the CPG diverged: the state of mnl.a."), "{err}");
    assert!(!csv.exists());
    let leftovers: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(leftovers.len(), 1, "only the scene remains: {leftovers:?}");
}

#[test]
fn the_csv_of_figure8_equals_the_in_process_network() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("f8.csv");
    let path = scene("figure8.ron");
    expect(serpens().arg("run").arg(&path).arg("--csv").arg(&csv).args(["--duration", "5", "--quiet"]), 0);
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<Vec<f64>> =
        text.lines().skip(1).map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len(), 501);

    let spec = Scene::load(&path).unwrap().network().clone();
    let mut sim = common::network_sim(&spec, 1.0 / 240.0);
    let mut rows = rows.iter().peekable();
    let mut compared = 0;
    loop {
        let t = sim.time();
        if let Some(row) = rows.next_if(|r| r[0] == t) {
            let s = sim.snapshot();
            let mut values = vec![t];
            values.extend(s.units.iter().map(|u| u.rhythm_phase));
            for u in &s.units {
                for k in 0..2 {
                    values.extend([u.pattern_phases[k], u.outputs[k], u.commands[k]]);
                }
            }
            assert_eq!(row, &values, "at t = {t}");
            compared += 1;
        }
        if rows.peek().is_none() {
            break;
        }
        sim.step().unwrap();
    }
    assert_eq!(compared, 501);
}

#[test]
fn every_parameter_of_the_model_is_written_in_a_scene_and_printed_by_check() {
    let dir = tempfile::tempdir().unwrap();
    let text = r#"(
    units: [(name: "u", joints: 4, amplitude: 0.3, lag: 0.5, harmonics: [(order: 2, sin: 0.1)],
             overrides: {2: (weight: 50.0, lag: 0.3, initial_y: 0.1, initial_z: -0.02)})],
    transitions: [
        (target: Unit("u", RhythmFrequency), to: 0.5, start: 1.0, duration: 1.0),
        (target: Joint("u", 3, Lag), to: 0.9, start: 1.0, duration: 1.0),
        (target: Joint("u", 1, Weight), to: 30.0, start: 1.0, duration: 1.0),
        (target: Joint("u", 1, HarmonicSin(2)), to: 0.2, start: 1.0, duration: 1.0),
        (target: Unit("u", HarmonicCos(2)), to: 0.05, start: 1.0, duration: 1.0),
        (target: Mask(Midpoint), to: 2.0, start: 0.0, duration: 1.0, shape: Smootherstep),
        (target: Mask(Steepness), to: 5.0, start: 0.0, duration: 1.0),
    ],
    simulation: (physics: false),
)"#;
    let path = dir.path().join("all.ron");
    std::fs::write(&path, text).unwrap();
    let (out, _) = expect(serpens().arg("check").arg(&path), 0);
    for printed in [
        "[2] pair with [1]: w 50  Δ 0.3000 rad  y(0) 0.1  z(0) -0.02",
        "start-up mask: σ(10 (t − 1 s))",
        "u.RhythmFrequency",
        "u[3].Lag",
        "u[1].Weight",
        "u[1].HarmonicSin(2)",
        "u.HarmonicCos(2)",
        "mask.Midpoint",
        "mask.Steepness",
    ] {
        assert!(out.contains(printed), "`{printed}` missing from:\n{out}");
    }
    // And the run takes them: the CSV's first row starts joint 2 from y(0)·mask.
    let csv = dir.path().join("all.csv");
    expect(
        serpens().arg("run").arg(&path).args(["--duration", "2", "--no-rrd", "--quiet", "--csv"]).arg(&csv),
        0,
    );
    let rows = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = rows.lines().next().unwrap().split(',').collect();
    let first: Vec<f64> = rows.lines().nth(1).unwrap().split(',').map(|v| v.parse().unwrap()).collect();
    let y2 = header.iter().position(|h| *h == "mnl.u.2.y").expect("mnl.u.2.y column");
    assert_eq!(first[y2], 0.1, "y(0) of joint 2");
}

#[test]
fn a_pair_parameter_of_joint_0_and_a_missing_harmonic_are_refused_with_their_paths() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (r#"overrides: {0: (lag: 0.3)}"#, "", "units[0].overrides[0].lag"),
        (
            "",
            r#"(target: Joint("u", 0, Weight), to: 30.0, start: 1.0, duration: 1.0)"#,
            "transitions[0].target",
        ),
        (
            "",
            r#"(target: Joint("u", 1, HarmonicSin(3)), to: 0.2, start: 1.0, duration: 1.0)"#,
            "no harmonic of order 3",
        ),
    ];
    for (overrides, transition, expected) in cases {
        let text = format!(
            r#"(units: [(name: "u", joints: 3, amplitude: 0.3, {overrides})], transitions: [{transition}])"#
        );
        let path = dir.path().join("bad.ron");
        std::fs::write(&path, text).unwrap();
        let (_, err) = expect(serpens().arg("check").arg(&path), 2);
        assert!(err.contains(expected), "`{expected}` missing from:\n{err}");
    }
}

#[test]
fn list_names_every_preset_and_a_preset_runs_by_name_from_anywhere() {
    let (out, _) = expect(serpens().arg("list"), 0);
    for preset in serpens::scene::presets::PRESETS {
        let line = out.lines().find(|l| l.split_whitespace().next() == Some(preset.name));
        let line = line.unwrap_or_else(|| panic!("{} not listed:\n{out}", preset.name));
        assert!(line.ends_with(&preset.description()), "{line}");
    }
    assert!(out.contains("the paper's fastest 3D gait on its 12-joint pitch-yaw robot"), "{out}");
    assert!(out.starts_with("scenes:\n") && out.contains("\nsweeps:\n  sidewinding_grid "), "{out}");

    // The scratch directory has no scenes/: the name finds the compiled-in preset.
    let (out, _) = expect(serpens().args(["run", "spinning", "--duration", "1", "--no-rrd"]), 0);
    assert!(out.starts_with("spinning: 1.000 s simulated"), "{out}");
    let (out, _) = expect(serpens().args(["check", "two_snakes.ron"]), 0);
    assert!(out.contains("scenes/two_snakes.ron (preset)") && out.contains("2 robots"), "{out}");
    let dir = tempfile::tempdir().unwrap();
    let mjcf = dir.path().join("spinning.xml");
    expect(serpens().args(["export-mjcf", "spinning", "-o"]).arg(&mjcf), 0);
    assert!(std::fs::read_to_string(&mjcf).unwrap().contains("<mujoco model=\"spinning\""));

    // A file of that name wins over the preset.
    let own = dir.path().join("spinning");
    std::fs::write(&own, "( units: [ (name: \"solo\", axis: Yaw, joints: 2) ] )").unwrap();
    let (out, _) = expect(serpens().arg("check").arg(&own), 0);
    assert!(out.contains("network: 1 units"), "{out}");

    let (_, err) = expect(serpens().args(["run", "sidewindin"]), 2);
    assert!(err.starts_with("error: sidewindin: cannot read: No such file or directory"), "{err}");
    assert!(err.contains("nor is it a preset scene (presets: circular_travelling_wave,"), "{err}");
    assert!(err.contains("sidewinding, sidewinding_2x10") && err.contains("serpens list"), "{err}");
    // A sweep's name is no scene, a scene's name no sweep.
    let (_, err) = expect(serpens().args(["run", "sidewinding_grid"]), 2);
    assert!(err.contains("nor is it a preset scene"), "{err}");
    let (_, err) = expect(serpens().args(["sweep", "sidewinding"]), 2);
    assert!(err.contains("nor is it a preset sweep (presets: sidewinding_grid;"), "{err}");
}

#[test]
fn plot_runs_a_preset_given_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("figure8.png");
    let (out, err) = expect(serpens().args(["plot", "figure8", "-o"]).arg(&png), 0);
    assert!(err.contains("running preset figure8"), "{err}");
    assert!(out.contains("1600×1000 PNG"), "{out}");
    assert_eq!(&std::fs::read(&png).unwrap()[..4], b"\x89PNG");
}

#[test]
fn plot_writes_svg_by_the_name_and_refuses_bad_panels_and_joints() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("figure8.csv");
    expect(
        serpens().args(["run", "figure8", "--duration", "3", "--no-rrd", "--quiet", "--csv"]).arg(&csv),
        0,
    );
    let svg = dir.path().join("figure8.svg");
    let (out, _) = expect(
        serpens().arg("plot").arg(&csv).arg("-o").arg(&svg).args([
            "--panels",
            "layers,phases",
            "--scene",
            "figure8",
        ]),
        0,
    );
    assert!(out.contains("1600×1000 SVG"), "{out}");
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") && text.contains("ϕ unit1–unit2"), "the scene's bias is drawn");
    let png = dir.path().join("f.png");
    let (_, err) =
        expect(serpens().arg("plot").arg(&csv).arg("-o").arg(&png).args(["--panels", "layers,torque"]), 2);
    assert!(
        err.contains("--panels: `torque` is not a panel (choose from layers, mnl, torques, phases, com)"),
        "{err}"
    );
    let (_, err) = expect(serpens().arg("plot").arg(&csv).arg("-o").arg(&png).args(["--joints", "yaw"]), 2);
    assert!(err.contains("--joints: `yaw` is not UNIT.INDEX (e.g. yaw.3)"), "{err}");
    assert!(!png.exists(), "nothing written on bad input");
}

#[test]
fn timing_reports_the_step_loop_and_the_recordings_finish() {
    let number = |out: &str, prefix: &str, suffix: &str| -> f64 {
        let line =
            out.lines().find(|l| l.starts_with(prefix)).unwrap_or_else(|| panic!("no `{prefix}` in:\n{out}"));
        line[prefix.len()..].split(suffix).next().unwrap().trim().parse().unwrap_or_else(|_| panic!("{line}"))
    };
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("t.rrd");
    let args = ["run", "--duration", "0.5", "--quiet", "--timing"];
    let (out, _) = expect(serpens().args(args).arg("--rrd").arg(&rrd).arg(scene("sidewinding.ron")), 0);
    assert!(number(&out, "timing:", "us/step") > 0.0, "{out}");
    let finishing = number(&out, "timing: recording finished in", "ms");
    assert!(finishing > 0.0 && finishing < 60_000.0, "{out}");
    assert!(rrd.exists());
    let (out, _) = expect(serpens().args(args).arg("--no-rrd").arg(scene("sidewinding.ron")), 0);
    assert!(number(&out, "timing:", "us/step") > 0.0, "{out}");
    assert!(!out.contains("recording finished"), "nothing recorded, nothing finished:\n{out}");
}

/// Output names as long as the filesystem accepts (255 bytes) are written:
/// the hidden temporary file beside each fits too.
#[test]
fn outputs_with_the_longest_names_the_filesystem_accepts_are_written() {
    let dir = tempfile::tempdir().unwrap();
    let long = |ext: &str| format!("{}.{ext}", "n".repeat(255 - 1 - ext.len()));
    let (csv, rrd, xml) =
        (dir.path().join(long("csv")), dir.path().join(long("rrd")), dir.path().join(long("xml")));
    let out = serpens()
        .arg("run")
        .arg(scene("sidewinding.ron"))
        .args(["--duration", "0.5", "--quiet", "--csv"])
        .arg(&csv)
        .arg("--rrd")
        .arg(&rrd)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let out =
        serpens().arg("export-mjcf").arg(scene("sidewinding.ron")).arg("-o").arg(&xml).output().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    for file in [&csv, &rrd, &xml] {
        assert!(std::fs::metadata(file).unwrap().len() > 0, "{}", file.display());
    }
    // Nothing else is left beside them.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 3);
}

/// `--csv-media`: the media's force on each link; the summary gives each
/// medium's work and when each trigger fired.
#[test]
fn media_forces_work_and_triggers_reach_the_csv_and_the_summary() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("swim.csv");
    let (out, _) = expect(
        serpens().args(["run", "swimming", "--no-rrd", "--duration", "3", "--csv-media", "--csv"]).arg(&csv),
        0,
    );
    assert!(out.contains("media[0] water  everywhere: -"), "{out}");
    assert!(out.contains("% of the motors' energy"), "{out}");
    assert!(out.contains("slip              — (no contact point pressed on the ground)"), "{out}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    assert_eq!(&header[header.len() - 3..], ["link.12.medium.fx", "link.12.medium.fy", "link.12.medium.fz"]);
    let last: Vec<f64> = text.lines().last().unwrap().split(',').map(|v| v.parse().unwrap()).collect();
    let lateral =
        (0..13).map(|i| last[header.iter().position(|c| *c == format!("link.{i}.medium.fy")).unwrap()]);
    assert!(lateral.map(f64::abs).fold(0.0, f64::max) > 1e-3, "the water pushes on the links");
    let (out, _) = expect(serpens().args(["run", "shore", "--no-rrd", "--duration", "12"]), 0);
    assert!(out.contains("triggers[0] fired at 7.021 s (the head entered its region)"), "{out}");
    let (out, _) = expect(serpens().args(["run", "shore", "--no-rrd", "--duration", "5"]), 0);
    assert!(out.contains("triggers[0] did not fire"), "{out}");
    // Without physics the media act on nothing: said once, and the run goes on.
    let (_, err) =
        expect(serpens().args(["run", "swimming", "--no-physics", "--no-rrd", "--duration", "1"]), 0);
    assert!(err.contains("--no-physics: the media have no links to act on and are left out"), "{err}");
}
