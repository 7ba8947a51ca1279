//! Every error path of the command line gives exit 2 (bad input) or 1 (a run
//! that failed) with one clear `error:` line, no panic, and no partial output.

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
        (vec!["run".into(), "adir.ron".into()], 2, "error: adir.ron: is a directory, not a scene file"),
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
    assert!(
        err.contains("warning: wide.ron: units[0] (`yaw`) joint 0: the desired motion reaches 1.9000 rad, beyond the joint limit ±1.5708 rad"),
        "{err}"
    );
}

#[test]
fn ctrl_c_keeps_a_csv_of_whole_rows() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("long.csv");
    let child = std::process::Command::new(assert_cmd::cargo::cargo_bin("serpens"))
        .arg("run")
        .arg(preset("sidewinding.ron"))
        .args(["--duration", "100000", "--quiet", "--no-rrd", "--csv"])
        .arg(&csv)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let status = std::process::Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(status.success());
    let out = child.wait_with_output().unwrap();
    let (code, line) = failure(out);
    assert_eq!(code, 130, "{line}");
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
