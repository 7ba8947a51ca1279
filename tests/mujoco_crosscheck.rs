//! serpens against MuJoCo on the exported model, driven by the same joint
//! commands (`benches/mujoco_compare.py gaits`): the gait metrics agree within
//! the tolerances measured for the default physics (README, "The same robot
//! in MuJoCo"). Needs Python with `mujoco` (`.ci/run` installs it and sets
//! `SERPENS_REQUIRE_MUJOCO=1`, which makes its absence a failure); elsewhere
//! the test says it skipped.

use std::path::Path;
use std::process::Command;

fn mujoco_available() -> bool {
    let ok = Command::new("python3").args(["-c", "import mujoco"]).output().is_ok_and(|o| o.status.success());
    if !ok && std::env::var_os("SERPENS_REQUIRE_MUJOCO").is_some() {
        panic!("SERPENS_REQUIRE_MUJOCO is set but Python's `mujoco` cannot be imported");
    }
    ok
}

/// Per scene and run (`serpens`, `mujoco`): speed (m/s) and heading rate (°/s).
fn compare(scenes: &[&str]) -> Vec<(String, String, [f64; 2])> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let table = dir.path().join("gaits.csv");
    let mut cmd = Command::new("python3");
    cmd.arg(root.join("benches/mujoco_compare.py"))
        .arg("--serpens")
        .arg(env!("CARGO_BIN_EXE_serpens"))
        .arg("gaits")
        .args(scenes.iter().map(|s| root.join("scenes").join(format!("{s}.ron"))))
        .arg("--csv")
        .arg(&table);
    let out = cmd.output().expect("python3 runs");
    assert!(
        out.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::read_to_string(&table)
        .unwrap()
        .lines()
        .skip(1)
        .map(|line| {
            let f: Vec<&str> = line.split(',').collect();
            (f[0].to_string(), f[1].to_string(), [f[2].parse().unwrap(), f[3].parse().unwrap()])
        })
        .collect()
}

#[test]
fn the_3d_gaits_agree_with_mujoco_on_the_same_commands() {
    if !mujoco_available() {
        eprintln!("skipped: Python's `mujoco` is not installed (pip install mujoco==4.0.1)");
        return;
    }
    let results = compare(&["sidewinding", "lateral_rolling", "spinning"]);
    let ratio = |name: &str, k: usize| {
        let get = |run: &str| results.iter().find(|(n, r, _)| n == name && r == run).unwrap().2[k];
        get("serpens") / get("mujoco")
    };
    // Measured with the default physics: 0.99, 1.10 and 1.00 (turn rate).
    let sidewinding = ratio("sidewinding", 0);
    assert!((sidewinding - 1.0).abs() <= 0.10, "sidewinding speed serpens / MuJoCo = {sidewinding}");
    let rolling = ratio("lateral_rolling", 0);
    assert!((rolling - 1.0).abs() <= 0.15, "lateral rolling speed serpens / MuJoCo = {rolling}");
    let spinning = ratio("spinning", 1);
    assert!((spinning - 1.0).abs() <= 0.05, "spinning turn rate serpens / MuJoCo = {spinning}");
}
