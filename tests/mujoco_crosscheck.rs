//! serpens against MuJoCo on the exported model, driven by the same joint
//! commands (`benches/mujoco_compare.py gaits`): the gait metrics of serpens'
//! defaults agree with converged MuJoCo (its elliptic, Coulomb friction cone
//! at dt/16) within the tolerances measured (README, "The same robot in
//! MuJoCo"). Needs Python with `mujoco` (`.ci/run` installs it and sets
//! `SERPENS_REQUIRE_MUJOCO=1`, which makes its absence a failure); elsewhere
//! the test says it skipped. Lateral undulation, whose anisotropic cone
//! MuJoCo's soft contacts do not hold (README), is checked against the
//! quasi-static Coulomb model of slithering instead
//! (`benches/coulomb_slithering.py`, NumPy only).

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
    let dir = tempfile::tempdir().unwrap();
    let table = dir.path().join("gaits.csv");
    let files: Vec<String> = scenes.iter().map(|s| format!("scenes/{s}.ron")).collect();
    let mut args = vec!["gaits"];
    args.extend(files.iter().map(String::as_str));
    args.extend(["--mujoco-cone", "elliptic", "--mujoco-substeps", "16", "--csv", table.to_str().unwrap()]);
    bench_script("mujoco_compare.py", &args);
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

/// `python3 benches/SCRIPT --serpens <this build's serpens> ARGS…` from the workspace
/// root; its standard output, which must come with success.
fn bench_script(script: &str, args: &[&str]) -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = Command::new("python3")
        .arg(root.join("benches").join(script))
        .arg("--serpens")
        .arg(env!("CARGO_BIN_EXE_serpens"))
        .args(args)
        .current_dir(root)
        .output()
        .expect("python3 runs");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{script}: {stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    stdout
}

/// Lateral undulation on snake-scale friction (μ⊥ 2.0, μ∥ 0.1) goes as fast as the
/// quasi-static Coulomb model of slithering predicts for its commands (measured 194.2 against
/// 185.7 mm/s, 1.046; MuJoCo with the same cone: 102–112 mm/s).
#[test]
fn lateral_undulation_slithers_as_coulomb_predicts() {
    if !mujoco_available() {
        eprintln!("skipped: Python's `mujoco` (and its NumPy) is not installed");
        return;
    }
    let stdout = bench_script("coulomb_slithering.py", &["scenes/lateral_undulation.ron"]);
    let ratio: f64 = stdout.trim().rsplit(' ').next().and_then(|r| r.parse().ok()).expect("a ratio");
    assert!((ratio - 1.0).abs() <= 0.05, "serpens / quasi-static Coulomb: {stdout}");
}

/// The replay's own tools are what they claim (`mujoco_compare.py selfcheck`): its cut-open
/// MuJoCo step is `mj_step` bit for bit, and the anisotropic cone it gives MuJoCo's contact
/// solver decelerates a link at `μ∥g` along and `μ⊥g` across its axis at two headings.
#[test]
fn the_replay_gives_mujoco_the_anisotropic_cone() {
    if !mujoco_available() {
        eprintln!("skipped: Python's `mujoco` is not installed (pip install mujoco==4.0.1)");
        return;
    }
    let stdout = bench_script("mujoco_compare.py", &["selfcheck"]);
    assert!(stdout.contains("selfcheck ok"), "{stdout}");
}
#[test]
fn the_3d_gaits_agree_with_mujoco_on_the_same_commands() {
    if !mujoco_available() {
        eprintln!("skipped: Python's `mujoco` is not installed (pip install mujoco==4.0.1)");
        return;
    }
    let gaits = [
        "sidewinding",
        "lateral_rolling",
        "spinning",
        "sidewinding_2x10",
        "three_units",
        "rolling_to_sidewinding",
    ];
    let results = compare(&gaits);
    let get = |name: &str, run: &str, k: usize| {
        results.iter().find(|(n, r, _)| n == name && r == run).unwrap().2[k]
    };
    // Measured with the default physics against MuJoCo's elliptic cone at dt/16:
    // speeds 1.000, 1.035, 1.023, 0.966, 0.969; spinning's turn rate 1.002.
    for name in gaits.iter().filter(|n| **n != "spinning") {
        let ratio = get(name, "serpens", 0) / get(name, "mujoco_16", 0);
        assert!((ratio - 1.0).abs() <= 0.05, "{name}: speed serpens / converged MuJoCo = {ratio:.3}");
    }
    let turn = get("spinning", "serpens", 1) / get("spinning", "mujoco_16", 1);
    assert!((turn - 1.0).abs() <= 0.03, "spinning: turn rate serpens / converged MuJoCo = {turn:.3}");
    // Heading rates (°/s): 0.73 vs 1.30 and 0.06 vs −0.24.
    for name in ["sidewinding", "sidewinding_2x10"] {
        let (ours, theirs) = (get(name, "serpens", 1), get(name, "mujoco_16", 1));
        assert!(
            (ours - theirs).abs() <= 1.0,
            "{name}: heading rate {ours:.2} °/s, converged MuJoCo {theirs:.2} °/s"
        );
    }
}

/// The swimming preset in MuJoCo's fluid (the export's `density`, `viscosity`
/// and, for the buoyancy MuJoCo's model lacks, each link's `gravcomp`): the
/// same law, so the same speed within 5 % (measured 76.2 mm/s against
/// 73.7 mm/s at dt/16: 1.034).
#[test]
fn swimming_agrees_with_mujocos_fluid_model() {
    if !mujoco_available() {
        eprintln!("skipped: Python's `mujoco` is not installed (pip install mujoco==4.0.1)");
        return;
    }
    let results = compare(&["swimming"]);
    let speed = |run: &str| results.iter().find(|(_, r, _)| r == run).unwrap().2[0];
    let ratio = speed("serpens") / speed("mujoco_16");
    assert!(speed("serpens") > 0.05, "swims at {} m/s", speed("serpens"));
    assert!((ratio - 1.0).abs() <= 0.05, "swimming: speed serpens / converged MuJoCo = {ratio:.3}");
}
