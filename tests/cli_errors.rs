//! Every error path of the command line gives exit 2 (bad input) or 1 (a run
//! that failed) with one clear `error:` line, no panic, and no partial output.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::Output;

use assert_cmd::Command;

fn serpens(dir: &Path) -> Command {
    let mut cmd = Command::cargo_bin("serpens").unwrap();
    cmd.current_dir(dir);
    cmd
}

fn preset(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name)
}

/// The exit code and the one `error:` line; no panic, no backtrace.
fn failure(out: Output) -> (i32, String) {
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!err.contains("panicked") && !err.contains("backtrace"), "{err}");
    let errors: Vec<&str> = err.lines().filter(|l| l.starts_with("error: ")).collect();
    assert_eq!(errors.len(), 1, "one error line:\n{err}");
    (out.status.code().unwrap(), errors[0].to_string())
}

/// Files in `dir` other than `keep`.
fn leftovers(dir: &Path, keep: &[&str]) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !keep.contains(&n.as_str()))
        .collect()
}

#[test]
fn the_error_table() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("latin1.ron"), b"(units: [(name: \"caf\xe9\", joints: 2)])").unwrap();
    std::fs::write(d.join("empty.ron"), b"").unwrap();
    std::fs::write(
        d.join("diverges.ron"),
        "(simulation: (physics: false), units: [(name: \"a\", joints: 2, amplitude: 1e308)])",
    )
    .unwrap();
    std::fs::create_dir(d.join("adir.ron")).unwrap();
    let f8 = preset("figure8.ron");
    let cases: Vec<(Vec<std::ffi::OsString>, i32, &str)> = vec![
        (
            vec!["run".into(), "missing.ron".into()],
            2,
            "error: missing.ron: cannot read: No such file or directory",
        ),
        (vec!["run".into(), "adir.ron".into()], 2, "error: adir.ron: is a directory, not a file"),
        (
            vec!["check".into(), "latin1.ron".into()],
            2,
            "error: latin1.ron: not UTF-8 text: byte 0xE9 at line 1, column 21",
        ),
        (vec!["run".into(), "empty.ron".into()], 2, "error: empty.ron:1:1: the file is empty"),
        (
            vec!["run".into(), "diverges.ron".into(), "--csv".into(), "out.csv".into()],
            1,
            "the CPG diverged: the state of mnl.a.",
        ),
        (
            vec!["run".into(), f8.clone().into(), "--csv".into(), "no/such/dir/out.csv".into()],
            2,
            "error: no/such/dir/out.csv: cannot write",
        ),
        (vec!["run".into(), f8.clone().into(), "--csv".into(), ".".into()], 2, "error: .: is a directory"),
        (
            vec!["run".into(), f8.clone().into(), "--csv".into(), "/dev/null".into()],
            2,
            "error: /dev/null: exists and is not a regular file",
        ),
        (
            vec!["run".into(), f8.clone().into(), "--sample-hz".into(), "nan".into()],
            2,
            "error: --sample-hz must be a number > 0",
        ),
    ];
    for (args, code, message) in cases {
        let out = serpens(d).args(&args).output().unwrap();
        let (got, line) = failure(out);
        assert_eq!(got, code, "{args:?}: {line}");
        assert!(line.contains(message), "{args:?}:\n  expected `{message}`\n  got `{line}`");
    }
    // `runs/` holds the recording of the run that diverged (kept on purpose).
    assert_eq!(
        leftovers(d, &["latin1.ron", "empty.ron", "diverges.ron", "adir.ron", "runs"]),
        Vec::<String>::new()
    );
    assert_eq!(leftovers(&d.join("runs"), &[]), ["diverges.rrd"]);
}

/// Run `serpens run sidewinding.ron ARGS` with an 8 KiB file-size limit (a
/// full disk: writes beyond it fail with EFBIG, SIGXFSZ ignored as the shell
/// passes it on) and check it fails with `OUTPUT: write failed`, leaving nothing.
fn fails_on_a_full_disk(args: &str, output: &str) {
    let dir = tempfile::tempdir().unwrap();
    let bin = assert_cmd::cargo::cargo_bin("serpens");
    let script = format!(
        "trap '' XFSZ; ulimit -f 16; exec '{}' run '{}' {args} --no-physics --quiet",
        bin.display(),
        preset("sidewinding.ron").display()
    );
    let out =
        std::process::Command::new("sh").arg("-c").arg(script).current_dir(dir.path()).output().unwrap();
    let (code, line) = failure(out);
    assert_eq!(code, 1, "{line}");
    assert!(line.contains(&format!("{output}: write failed")), "{line}");
    assert_eq!(leftovers(dir.path(), &[]), Vec::<String>::new());
}

#[test]
fn a_full_disk_fails_the_run_and_leaves_no_csv() {
    fails_on_a_full_disk("--csv out.csv --no-rrd", "out.csv");
}

#[test]
fn a_full_disk_fails_the_recording_and_leaves_no_rrd() {
    fails_on_a_full_disk("--rrd out.rrd", "out.rrd");
}

#[test]
fn amplitudes_beyond_the_joint_limit_warn_and_run() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("wide.ron"),
        "(simulation: (duration: 1.0, physics: false), units: [(name: \"yaw\", joints: 2, amplitude: 1.4, offset: 0.5)])",
    )
    .unwrap();
    let out = serpens(dir.path()).args(["run", "wide.ron"]).output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    let err = String::from_utf8_lossy(&out.stderr);
    // One line for the unit, not one per joint.
    assert!(
        err.contains("warning: wide.ron: units[0] (`yaw`) joints 0–1: the desired motion reaches up to 1.9000 rad, beyond the joint limit ±1.5708 rad"),
        "{err}"
    );
    assert_eq!(err.matches("beyond the joint limit").count(), 1, "{err}");
}

/// `serpens ARGS` in `dir`, sent `signal` (`-TERM`, …) after `after_ms`: its
/// exit code and its one `error:` line.
fn signalled(dir: &Path, args: &[&OsStr], signal: &str, after_ms: u64) -> (i32, String) {
    let child = std::process::Command::new(assert_cmd::cargo::cargo_bin("serpens"))
        .current_dir(dir)
        .args(args)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(after_ms));
    let status = std::process::Command::new("kill").args([signal, &child.id().to_string()]).status().unwrap();
    assert!(status.success());
    failure(child.wait_with_output().unwrap())
}

/// `serpens run` stopped by `signal` after 1.5 s: exit 130, a CSV of whole rows, nothing else left.
fn a_signal_keeps_a_csv_of_whole_rows(signal: &str) {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("long.csv");
    let scene = preset("sidewinding.ron");
    let args = [OsStr::new("run"), scene.as_os_str(), "--duration".as_ref(), "100000".as_ref()];
    let args =
        [&args[..], &["--quiet".as_ref(), "--no-rrd".as_ref(), "--csv".as_ref(), csv.as_os_str()]].concat();
    let (code, line) = signalled(dir.path(), &args, signal, 1500);
    assert_eq!(code, 130, "{signal}: {line}");
    assert!(
        line.starts_with("error: interrupted at t = ") && line.contains("holds every row up to then"),
        "{line}"
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.ends_with('\n'));
    let width = text.lines().next().unwrap().split(',').count();
    let rows: Vec<&str> = text.lines().skip(1).collect();
    assert!(rows.len() > 10, "{} rows", rows.len());
    assert!(
        rows.iter().all(|r| r.split(',').count() == width && r.split(',').all(|v| v.parse::<f64>().is_ok()))
    );
    assert_eq!(leftovers(dir.path(), &["long.csv"]), Vec::<String>::new());
}

#[test]
fn ctrl_c_keeps_a_csv_of_whole_rows() {
    a_signal_keeps_a_csv_of_whole_rows("-INT");
}

#[test]
fn sigterm_and_sighup_stop_a_run_as_ctrl_c_does() {
    a_signal_keeps_a_csv_of_whole_rows("-TERM");
    a_signal_keeps_a_csv_of_whole_rows("-HUP");
}

#[test]
fn sigterm_stops_a_sweep_and_keeps_the_rows_of_finished_runs() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy(preset("sidewinding.ron"), d.join("s.ron")).unwrap();
    // 40 runs of 30 s each, one thread: a few finish in 4 s, most do not.
    let sweep = r#"(scene: "s.ron", duration: 30.0, axes: [(target: Unit("yaw", Amplitude), values: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]), (target: Unit("pitch", Amplitude), values: [0.1, 0.2, 0.3, 0.4])])"#;
    std::fs::write(d.join("grid.ron"), sweep).unwrap();
    let args = ["sweep", "grid.ron", "--threads", "1", "--quiet", "--csv", "table.csv"].map(OsStr::new);
    let (code, line) = signalled(d, &args, "-TERM", 4000);
    assert_eq!(code, 130, "{line}");
    assert!(line.contains("interrupted:") && line.contains("of 40 runs finished"), "{line}");
    let text = std::fs::read_to_string(d.join("table.csv")).unwrap();
    let rows: Vec<&str> = text.lines().skip(1).collect();
    assert!(!rows.is_empty() && rows.len() < 40, "{} rows", rows.len());
    assert!(rows.iter().all(|r| r.ends_with(",ok")), "{text}");
    assert_eq!(leftovers(d, &["s.ron", "grid.ron", "table.csv"]), Vec::<String>::new());
}

#[test]
fn hostile_inputs_are_refused_without_aborting_hanging_or_echoing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let fig8 = std::fs::read_to_string(preset("sidewinding.ron")).unwrap();
    std::fs::write(d.join("fig8.ron"), &fig8).unwrap();
    // A scene naming itself, and two naming each other.
    let robots = |other: &str| format!(r#"(robots: [(name: "a", scene: "{other}")])"#);
    std::fs::write(d.join("self.ron"), robots("self.ron")).unwrap();
    std::fs::write(d.join("ping.ron"), robots("pong.ron")).unwrap();
    std::fs::write(d.join("pong.ron"), robots("ping.ron")).unwrap();
    // A referenced file that is not a scene: its content is never echoed.
    std::fs::write(d.join("secret.txt"), "root:x:0:0\n").unwrap();
    std::fs::write(d.join("peek.ron"), robots("secret.txt")).unwrap();
    // Names with control characters.
    std::fs::write(
        d.join("escape.ron"),
        fig8.replacen("name: \"sidewinding\"", "name: \"side\\u{1b}[31mwinding\"", 1),
    )
    .unwrap();
    // A sweep of 10¹¹ samples and one of a 10-axis grid of 10 values.
    std::fs::write(
        d.join("huge.ron"),
        r#"(scene: "fig8.ron", samples: 100000000000, axes: [(target: Unit("yaw", Amplitude), range: (0.1, 0.5))])"#,
    )
    .unwrap();
    let axis =
        r#"(target: Unit("yaw", Amplitude), values: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0])"#;
    std::fs::write(d.join("grid.ron"), format!(r#"(scene: "fig8.ron", axes: [{}])"#, [axis; 10].join(", ")))
        .unwrap();
    let cases: [(&[&str], &str); 7] = [
        (&["check", "self.ron"], "a cycle of scene references"),
        (&["check", "ping.ron"], "pong.ron → "),
        (&["check", "peek.ron"], "must name a `.ron` scene file"),
        (&["check", "/dev/zero"], "not a regular file"),
        (&["check", "escape.ron"], "a control character"),
        (&["sweep", "huge.ron"], "at most 1000000"),
        (&["sweep", "grid.ron"], "at most 1000000"),
    ];
    for (args, expected) in cases {
        let started = std::time::Instant::now();
        let out = serpens(d).args(args).output().unwrap();
        let (code, line) = failure(out);
        assert_eq!(code, 2, "{args:?}: {line}");
        assert!(line.contains(expected), "{args:?}: `{expected}` not in {line}");
        assert!(!line.contains("root:x"), "{line}");
        assert!(!line.contains('\u{1b}'), "no raw escape in {line:?}");
        assert!(started.elapsed().as_secs() < 10, "{args:?} took {:?}", started.elapsed());
    }
    // A FIFO as the scene is refused at once instead of blocking.
    if std::process::Command::new("mkfifo").arg(d.join("pipe.ron")).status().is_ok_and(|s| s.success()) {
        let (code, line) = failure(serpens(d).args(["check", "pipe.ron"]).output().unwrap());
        assert_eq!((code, line.contains("not a regular file")), (2, true), "{line}");
    }
}

/// The table `--resume` reads back follows the input rules: a FIFO or a link
/// to a device is refused at once (it used to hang, or read without end).
#[test]
fn resume_refuses_a_table_that_is_not_a_regular_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy(preset("sidewinding.ron"), d.join("s.ron")).unwrap();
    std::fs::write(
        d.join("grid.ron"),
        r#"(scene: "s.ron", duration: 2.5, axes: [(target: Unit("yaw", Amplitude), values: [0.5])])"#,
    )
    .unwrap();
    let fifo =
        std::process::Command::new("mkfifo").arg(d.join("fifo.csv")).status().is_ok_and(|s| s.success());
    std::os::unix::fs::symlink("/dev/zero", d.join("zero.csv")).unwrap();
    for table in ["zero.csv", "fifo.csv"].into_iter().filter(|t| fifo || *t == "zero.csv") {
        let started = std::time::Instant::now();
        let out = serpens(d)
            .args(["sweep", "grid.ron", "--quiet", "--csv", table, "--resume"])
            .timeout(std::time::Duration::from_secs(60))
            .output()
            .unwrap();
        let (code, line) = failure(out);
        assert_eq!((code, line.contains("not a regular file")), (2, true), "{table}: {line}");
        assert!(started.elapsed().as_secs() < 10, "{table}: refused only after {:?}", started.elapsed());
    }
}

#[test]
fn more_threads_than_runs_are_not_started_and_a_huge_csv_still_plots() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy(preset("sidewinding.ron"), d.join("fig8.ron")).unwrap();
    std::fs::write(
        d.join("small.ron"),
        r#"(scene: "fig8.ron", duration: 0.5, physics: false, axes: [(target: Unit("yaw", Amplitude), values: [0.1, 0.2])])"#,
    )
    .unwrap();
    let started = std::time::Instant::now();
    let out = serpens(d).args(["sweep", "small.ron", "--threads", "100000", "--quiet"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(started.elapsed().as_secs() < 20, "{:?}", started.elapsed());
    // A CSV whose columns span ±1e308 (a diverged run) gives a figure.
    let run = serpens(d)
        .args(["run", "fig8.ron", "--duration", "1", "--no-rrd", "--quiet", "--csv", "r.csv"])
        .output();
    assert!(run.unwrap().status.success());
    let text = std::fs::read_to_string(d.join("r.csv")).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let width = lines[0].split(',').count();
    for (k, line) in lines.iter_mut().enumerate().skip(1).take(4) {
        let mut cells: Vec<String> = line.split(',').map(String::from).collect();
        for cell in cells.iter_mut().skip(1) {
            *cell = if k % 2 == 0 { "1e308".into() } else { "-1e308".into() };
        }
        // And a time far beyond the others (found by tests/fuzz.rs: it overflowed plotters).
        if k == 2 {
            cells[0] = "1e308".into();
        }
        assert_eq!(cells.len(), width);
        *line = cells.join(",");
    }
    std::fs::write(d.join("huge.csv"), lines.join("\n") + "\n").unwrap();
    let out = serpens(d).args(["plot", "huge.csv", "-o", "huge.png"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(std::fs::metadata(d.join("huge.png")).unwrap().len() > 1000);
}

#[test]
fn an_output_that_is_an_input_or_another_output_is_refused_before_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scene = std::fs::read_to_string(preset("figure8.ron")).unwrap();
    std::fs::write(d.join("s.ron"), &scene).unwrap();
    let cases: [&[&str]; 4] = [
        &["run", "s.ron", "--csv", "s.ron", "--no-rrd"],
        &["run", "s.ron", "--csv", "./s.ron", "--no-rrd"],
        &["run", "s.ron", "--csv", "x.out", "--rrd", "x.out"],
        &["export-mjcf", "s.ron", "-o", "s.ron"],
    ];
    for args in cases {
        let (code, line) = failure(serpens(d).args(args).output().unwrap());
        assert_eq!(code, 2, "{args:?}: {line}");
        assert!(
            line.contains("refusing to overwrite an input") || line.contains("same file"),
            "{args:?}: {line}"
        );
        assert_eq!(std::fs::read_to_string(d.join("s.ron")).unwrap(), scene, "{args:?}: the scene is intact");
        assert_eq!(leftovers(d, &["s.ron"]), Vec::<String>::new(), "{args:?}");
    }
    std::fs::write(d.join("r.csv"), "time\n0\n").unwrap();
    let (code, line) = failure(serpens(d).args(["plot", "r.csv", "-o", "r.csv"]).output().unwrap());
    assert_eq!((code, line.contains("refusing to overwrite an input")), (2, true), "{line}");
    assert_eq!(std::fs::read_to_string(d.join("r.csv")).unwrap(), "time\n0\n");
}

#[cfg(unix)]
#[test]
fn an_output_symlink_is_written_through_and_a_device_is_never_replaced() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir(d.join("data")).unwrap();
    std::os::unix::fs::symlink("data/real.csv", d.join("link.csv")).unwrap();
    std::os::unix::fs::symlink("/dev/null", d.join("null.csv")).unwrap();
    let fig8 = preset("figure8.ron");
    let mut run = serpens(d);
    run.args(["run"]).arg(&fig8).args(["--duration", "0.5", "--no-rrd", "--quiet", "--csv", "link.csv"]);
    let out = run.output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(std::fs::symlink_metadata(d.join("link.csv")).unwrap().file_type().is_symlink());
    let rows = std::fs::read_to_string(d.join("data/real.csv")).unwrap();
    assert!(rows.starts_with("t,") && rows.lines().count() > 10, "the link's target holds the CSV");
    let (code, line) = failure(
        serpens(d).args(["run"]).arg(&fig8).args(["--no-rrd", "--csv", "null.csv"]).output().unwrap(),
    );
    assert_eq!(code, 2);
    assert!(line.contains("not a regular file"), "{line}");
    assert_eq!(std::fs::read_link(d.join("null.csv")).unwrap(), Path::new("/dev/null"));
    assert_eq!(leftovers(d, &["data", "link.csv", "null.csv"]), Vec::<String>::new());
}

#[test]
fn a_sweep_stopped_by_sigterm_and_resumed_gives_the_uninterrupted_table() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy(preset("sidewinding.ron"), d.join("s.ron")).unwrap();
    let values: Vec<String> = (1..=12).map(|k| format!("{}", 0.1 * k as f64)).collect();
    // Long enough runs (~0.5 s each in a debug build) that the signal at 2.5 s comes mid-sweep.
    let sweep = format!(
        r#"(scene: "s.ron", duration: 24.0, axes: [(target: Unit("yaw", Amplitude), values: [{}])])"#,
        values.join(", ")
    );
    std::fs::write(d.join("grid.ron"), sweep).unwrap();
    let full =
        serpens(d).args(["sweep", "grid.ron", "--threads", "1", "--quiet", "--csv", "full.csv"]).output();
    assert!(full.unwrap().status.success());
    let args =
        ["sweep", "grid.ron", "--threads", "1", "--quiet", "--csv", "part.csv", "--resume"].map(OsStr::new);
    let (code, line) = signalled(d, &args, "-TERM", 2500);
    assert_eq!(code, 130, "{line}");
    let partial = std::fs::read_to_string(d.join("part.csv")).unwrap();
    let finished = partial.lines().count() - 1;
    assert!(finished < 12, "{line}");
    // The same command again continues where it stopped.
    let mut again = serpens(d);
    again.args(["sweep", "grid.ron", "--threads", "1", "--quiet", "--csv", "part.csv", "--resume"]);
    let out = again.output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(std::fs::read(d.join("part.csv")).unwrap(), std::fs::read(d.join("full.csv")).unwrap());
    // The table of another sweep is not resumed from.
    std::fs::write(d.join("other.csv"), "run,x,status\n0,1,ok\n").unwrap();
    let out =
        serpens(d).args(["sweep", "grid.ron", "--quiet", "--csv", "other.csv", "--resume"]).output().unwrap();
    let (code, line) = failure(out);
    assert_eq!((code, line.contains("not this sweep's")), (2, true), "{line}");
}

/// SIGKILL cannot be handled: the rows of the runs that finished are already
/// in the table's temporary file, and `--resume` continues from them (and
/// removes the file), giving the uninterrupted table.
#[test]
fn a_sweep_killed_outright_resumes_from_the_rows_it_had_written() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy(preset("sidewinding.ron"), d.join("s.ron")).unwrap();
    let values: Vec<String> = (1..=8).map(|k| format!("{}", 0.1 * k as f64)).collect();
    let sweep = format!(
        r#"(scene: "s.ron", duration: 6.0, axes: [(target: Unit("yaw", Amplitude), values: [{}])])"#,
        values.join(", ")
    );
    std::fs::write(d.join("grid.ron"), sweep).unwrap();
    let full =
        serpens(d).args(["sweep", "grid.ron", "--threads", "1", "--quiet", "--csv", "full.csv"]).output();
    assert!(full.unwrap().status.success());
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("serpens"))
        .current_dir(d)
        .args(["sweep", "grid.ron", "--threads", "1", "--quiet", "--csv", "part.csv", "--resume"])
        .spawn()
        .unwrap();
    let partial = || {
        std::fs::read_dir(d)
            .unwrap()
            .filter_map(|e| e.ok())
            .map(|e| e.path())
            .find(|p| p.file_name().unwrap().to_string_lossy().starts_with(".part.csv.partial-"))
    };
    // Two rows out: kill it.
    let started = std::time::Instant::now();
    while partial().is_none_or(|p| std::fs::read_to_string(p).unwrap().matches('\n').count() < 3) {
        assert!(started.elapsed() < std::time::Duration::from_secs(120), "no rows written");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let left = partial().expect("the temporary file stays after SIGKILL");
    let rows = std::fs::read_to_string(&left).unwrap().lines().count() - 1;
    assert!((2..8).contains(&rows), "{rows} rows before the kill");
    assert!(!d.join("part.csv").exists());
    let mut again = serpens(d);
    again.args(["sweep", "grid.ron", "--threads", "1", "--quiet", "--csv", "part.csv", "--resume"]);
    let out = again.output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(std::fs::read(d.join("part.csv")).unwrap(), std::fs::read(d.join("full.csv")).unwrap());
    assert!(partial().is_none(), "the resumed rows' temporary file is removed");
}

#[test]
fn a_run_without_a_steady_window_says_so_instead_of_reporting_zeros() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy(preset("sidewinding.ron"), d.join("s.ron")).unwrap();
    let out = serpens(d).args(["run", "s.ron", "--duration", "1.5", "--no-rrd"]).output().unwrap();
    assert!(out.status.success());
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(stderr.contains("before its steady window"), "{stderr}");
    assert!(!stdout.contains("mean velocity"), "{stdout}");
    std::fs::write(
        d.join("short.ron"),
        r#"(scene: "s.ron", duration: 1.5, axes: [(target: Unit("yaw", Amplitude), values: [0.6])])"#,
    )
    .unwrap();
    let out = serpens(d).args(["sweep", "short.ron", "--quiet"]).output().unwrap();
    assert!(out.status.success());
    let table = String::from_utf8_lossy(&out.stdout);
    let row = table.lines().nth(1).unwrap();
    assert!(
        row.contains(",NaN,") && row.ends_with("no steady window (a run must last more than 2 s)"),
        "{row}"
    );
}

#[test]
fn sweep_values_are_checked_as_the_scene_fields_they_set() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy(preset("sidewinding.ron"), d.join("s.ron")).unwrap();
    let sweep = |axes: &str| format!(r#"(scene: "s.ron", duration: 2.5, axes: [{axes}])"#);
    std::fs::write(
        d.join("negative.ron"),
        sweep(r#"(target: Coupling("pitch", "yaw", Weight), values: [80.0, -5.0])"#),
    )
    .unwrap();
    let (code, line) = failure(serpens(d).args(["sweep", "negative.ron"]).output().unwrap());
    assert_eq!(code, 2);
    assert!(line.contains("axes[0].values[1]: must be ≥ 0"), "{line}");
    std::fs::write(d.join("tau.ron"), sweep(r#"(target: Unit("yaw", TimeConstant), values: [0.0])"#))
        .unwrap();
    let (code, line) = failure(serpens(d).args(["sweep", "tau.ron"]).output().unwrap());
    assert_eq!((code, line.contains("axes[0].values[0]: must be > 0")), (2, true), "{line}");
    // A target that names nothing movable is refused before any run, as a
    // transition's is: joint 0 has no pair lag, the unit no third harmonic.
    for (axis, expected) in [
        (r#"(target: Joint("yaw", 0, Lag), values: [0.5])"#, "axes[0].target: joint 0 has no previous joint"),
        (
            r#"(target: Unit("yaw", HarmonicSin(3)), values: [0.1])"#,
            "axes[0].target: joint 0 of unit `yaw` has no harmonic of order 3",
        ),
    ] {
        std::fs::write(d.join("nothing.ron"), sweep(axis)).unwrap();
        let (code, line) = failure(serpens(d).args(["sweep", "nothing.ron"]).output().unwrap());
        assert_eq!((code, line.contains(expected)), (2, true), "{line}");
    }
    let scene = std::fs::read_to_string(d.join("s.ron")).unwrap();
    let end = scene.trim_end().rfind(')').unwrap();
    let with = format!("{}    parameters: [(target: Joint(\"yaw\", 0, Lag), value: 0.5)],\n)", &scene[..end]);
    std::fs::write(d.join("lag0.ron"), with).unwrap();
    let (code, line) = failure(serpens(d).args(["run", "lag0.ron"]).output().unwrap());
    assert_eq!(
        (code, line.contains("parameters[0].target: joint 0 has no previous joint")),
        (2, true),
        "{line}"
    );
    // A value beyond the joint limit runs, and its row says so.
    std::fs::write(d.join("reach.ron"), sweep(r#"(target: Unit("yaw", Amplitude), values: [1e9])"#)).unwrap();
    let out = serpens(d).args(["sweep", "reach.ron", "--quiet"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(
        table.lines().nth(1).unwrap().contains("ok; warning: ") && table.contains("beyond the joint limit"),
        "{table}"
    );
}

#[test]
fn a_csv_of_dash_streams_to_standard_output_and_the_summary_to_standard_error() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = serpens(d)
        .args(["run"])
        .arg(preset("sidewinding.ron"))
        .args(["--duration", "2.5", "--no-rrd", "--csv", "-"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(stdout.starts_with("t,"), "{stdout:.200}");
    let width = stdout.lines().next().unwrap().split(',').count();
    assert!(
        stdout
            .lines()
            .skip(1)
            .all(|r| r.split(',').count() == width && r.split(',').all(|v| v.parse::<f64>().is_ok()))
    );
    assert_eq!(stdout.lines().count(), 1 + 251, "t = 0 to 2.5 s at 100 Hz");
    assert!(stderr.contains("mean velocity"), "the summary is on stderr: {stderr}");
    assert_eq!(leftovers(d, &[]), Vec::<String>::new(), "no file named `-`");
}

/// A scene's name becomes CSV columns (an optimization's `<scene>.<term>`):
/// one taken from a file name with a comma or a quote is refused at load,
/// with what to do.
#[test]
fn a_file_name_that_would_break_a_csv_header_is_refused_as_the_scenes_name() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy(preset("figure8.ron"), d.join("a,b.ron")).unwrap();
    let text = std::fs::read_to_string(preset("figure8.ron")).unwrap();
    assert!(text.contains("name: \"figure8\""), "figure8.ron names itself");
    std::fs::write(d.join("a,b.ron"), text.replace("    name: \"figure8\",\n", "")).unwrap();
    let (code, line) = failure(serpens(d).args(["check", "a,b.ron"]).output().unwrap());
    assert_eq!(code, 2, "{line}");
    assert!(line.contains("name: `a,b` must not contain ','") && line.contains("give it one"), "{line}");
}

/// `--resume` keeps only rows that are runs of this sweep: a table with the
/// same header but other axis values (another grid, a grid grown along one
/// axis of two) is refused, not taken as done.
#[test]
fn resume_refuses_the_table_of_another_grid_with_the_same_header() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy(preset("sidewinding.ron"), d.join("s.ron")).unwrap();
    let grid = |yaw: &str, pitch: &str| {
        format!(
            r#"(scene: "s.ron", duration: 2.5, physics: false, axes: [(target: Unit("yaw", Amplitude), values: [{yaw}]), (target: Unit("pitch", Amplitude), values: [{pitch}])])"#
        )
    };
    std::fs::write(d.join("grid.ron"), grid("0.5, 0.6", "0.2")).unwrap();
    let out = serpens(d).args(["sweep", "grid.ron", "--quiet", "--csv", "t.csv"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // The pitch axis grown: run 1 is now (0.5, 0.3), not (0.6, 0.2).
    std::fs::write(d.join("grid.ron"), grid("0.5, 0.6", "0.2, 0.3")).unwrap();
    let before = std::fs::read(d.join("t.csv")).unwrap();
    let out =
        serpens(d).args(["sweep", "grid.ron", "--quiet", "--csv", "t.csv", "--resume"]).output().unwrap();
    let (code, line) = failure(out);
    assert_eq!(code, 2, "{line}");
    assert!(line.contains("is run 1 with (0.6, 0.2), but this sweep's run 1 is (0.5, 0.3)"), "{line}");
    assert_eq!(std::fs::read(d.join("t.csv")).unwrap(), before, "the table is left as it was");
    // The same grid over an edited scene: the rows' identity is not this sweep's.
    std::fs::write(d.join("grid.ron"), grid("0.5, 0.6", "0.2")).unwrap();
    let edited = std::fs::read_to_string(d.join("s.ron")).unwrap().replace("weight: 80.0", "weight: 20.0");
    std::fs::write(d.join("s.ron"), edited).unwrap();
    let out =
        serpens(d).args(["sweep", "grid.ron", "--quiet", "--csv", "t.csv", "--resume"]).output().unwrap();
    let (code, line) = failure(out);
    assert_eq!(code, 2, "{line}");
    assert!(line.contains("line 2 (run 0) has identity") && line.contains("another scene"), "{line}");
    assert_eq!(std::fs::read(d.join("t.csv")).unwrap(), before, "the table is left as it was");
}
