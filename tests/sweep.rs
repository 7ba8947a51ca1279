//! `serpens sweep`: the same table whatever the thread count; shards cover
//! the sweep exactly once.

use std::path::Path;

use assert_cmd::Command;

fn sweep_file(dir: &Path) -> std::path::PathBuf {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/sidewinding.ron");
    let path = dir.join("eight.ron");
    std::fs::write(
        &path,
        format!(
            r#"(
    scene: "{}",
    duration: 4.0,
    axes: [
        (target: Unit("yaw", Amplitude), values: [0.4, 0.6]),
        (target: Unit("pitch", Lag), values: [0.8, 1.0471975511965976]),
        (target: Coupling("pitch", "yaw", PhaseBias), values: [0.5, 0.8]),
    ],
)"#,
            scene.display()
        ),
    )
    .unwrap();
    path
}

fn table(args: &[&str], sweep: &Path) -> String {
    let out = Command::cargo_bin("serpens")
        .unwrap()
        .arg("sweep")
        .arg(sweep)
        .args(args)
        .arg("--quiet")
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn a_sweep_gives_the_same_table_with_one_and_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = sweep_file(dir.path());
    let one = table(&["--threads", "1"], &sweep);
    let two = table(&["--threads", "2"], &sweep);
    assert_eq!(one, two);
    let lines: Vec<&str> = one.lines().collect();
    assert_eq!(lines.len(), 1 + 8);
    assert!(lines[0].starts_with("run,yaw.Amplitude,pitch.Lag,pitch-yaw.PhaseBias,speed,"), "{}", lines[0]);
    assert!(lines[1..].iter().all(|l| l.ends_with(",ok")));
    // Grid order: the first axis varies slowest.
    assert!(lines[1].starts_with("0,0.4,0.8,0.5,") && lines[8].starts_with("7,0.6,1.0471975511965976,0.8,"));
    // The runs differ: the sweep really moves the robot differently.
    let speeds: Vec<f64> = lines[1..].iter().map(|l| l.split(',').nth(4).unwrap().parse().unwrap()).collect();
    assert!(speeds.iter().any(|&s| (s - speeds[0]).abs() > 1e-3));
}

#[test]
fn shards_cover_the_sweep_exactly_once() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = sweep_file(dir.path());
    let full = table(&[], &sweep);
    let mut rows: Vec<String> = (0..3)
        .flat_map(|i| {
            table(&["--shard", &format!("{i}/3")], &sweep)
                .lines()
                .skip(1)
                .map(String::from)
                .collect::<Vec<_>>()
        })
        .collect();
    rows.sort_by_key(|r| r.split(',').next().unwrap().parse::<usize>().unwrap());
    let expected: Vec<String> = full.lines().skip(1).map(String::from).collect();
    assert_eq!(rows, expected);
    let out = Command::cargo_bin("serpens")
        .unwrap()
        .arg("sweep")
        .arg(&sweep)
        .args(["--shard", "3/3"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--shard must be I/N with 0 ≤ I < N"));
}

#[test]
fn a_sweep_of_a_scene_of_several_robots_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/two_snakes.ron");
    let sweep = dir.path().join("two.ron");
    let axes = r#"[(target: Unit("yaw", Amplitude), values: [0.4])]"#;
    std::fs::write(&sweep, format!("(scene: \"{}\", axes: {axes})", scene.display())).unwrap();
    let out = Command::cargo_bin("serpens").unwrap().arg("sweep").arg(&sweep).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("scene: ") && err.contains("places 2 robots; a sweep varies a scene of one robot"),
        "{err}"
    );
}
