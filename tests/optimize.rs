//! `serpens optimize`: a quick search improves on its start, gives the same
//! log whatever the thread count, resumes after SIGTERM to the uninterrupted
//! log, writes a best scene that runs, and refuses bad files with their field.

use std::path::{Path, PathBuf};

use assert_cmd::Command;

/// A 4-parameter search of the sidewinding speed: `generations` of 6
/// candidates, 3 s runs (the objective is measured over 2 … 3 s).
fn optimization(dir: &Path, generations: usize) -> PathBuf {
    std::fs::copy(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/sidewinding.ron"), dir.join("s.ron"))
        .unwrap();
    let path = dir.join("quick.ron");
    std::fs::write(
        &path,
        format!(
            r#"(
    scenes: ["s.ron"],
    duration: 3.0,
    axes: [
        (target: Unit("yaw", Amplitude), range: (0.3, 1.0)),
        (target: Unit("pitch", Amplitude), range: (0.1, 0.5)),
        (target: Coupling("pitch", "yaw", PhaseBias), range: (0.0, 1.6)),
        // The scene's π/3 mapped to [0, 1] and back is one ulp off: the
        // start must be evaluated at the scene's own value.
        (target: Unit("pitch", Lag), range: (0.3, 1.6)),
    ],
    objective: [(Speed, 1.0)],
    generations: {generations},
    population: 6,
    sigma: 0.3,
    seed: 7,
)"#
        ),
    )
    .unwrap();
    path
}

fn serpens(dir: &Path) -> Command {
    let mut command = Command::cargo_bin("serpens").unwrap();
    command.current_dir(dir);
    command
}

/// `serpens optimize quick.ron --out OUT ARGS`, which must succeed; its stdout.
fn optimize(dir: &Path, out: &str, args: &[&str]) -> String {
    let output = serpens(dir).args(["optimize", "quick.ron", "--out", out]).args(args).output().unwrap();
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    String::from_utf8(output.stdout).unwrap()
}

/// The score column of a log, by evaluation.
fn scores(log: &str) -> Vec<f64> {
    let mut lines = log.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let column = header.iter().position(|c| *c == "score").unwrap();
    lines.map(|l| l.split(',').nth(column).unwrap().parse().unwrap()).collect()
}

#[test]
fn a_quick_search_improves_on_its_start_with_the_same_log_on_one_and_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    optimization(d, 3);
    let summary = optimize(d, "one", &["--threads", "1"]);
    optimize(d, "two", &["--threads", "2", "--quiet"]);
    let log = std::fs::read_to_string(d.join("one/log.csv")).unwrap();
    assert_eq!(
        log,
        std::fs::read_to_string(d.join("two/log.csv")).unwrap(),
        "thread count changed the search"
    );
    let header = log.lines().next().unwrap();
    assert_eq!(
        header,
        "evaluation,generation,candidate,yaw.Amplitude,pitch.Amplitude,pitch-yaw.PhaseBias,pitch.Lag,sidewinding.speed,score,identity,status"
    );
    let scores = scores(&log);
    assert_eq!(scores.len(), 1 + 3 * 6, "the start and 3 generations of 6");
    let best = scores.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    assert!(scores[0] > 0.03, "the preset sidewinds: {}", scores[0]);
    assert!(best > scores[0] * 1.02, "best {best} vs start {}", scores[0]);
    // The start is the scene's own parameters, bit for bit: its score is the
    // speed of the scene run as it is (a sweep of one run that changes nothing).
    let start: Vec<&str> = log.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(&start[..7], ["0", "0", "0", "0.6", "0.3", "0.7853981633974483", "1.0471975511965976"]);
    std::fs::write(
        d.join("same.ron"),
        r#"(scene: "s.ron", duration: 3.0, axes: [(target: Mask(Midpoint), values: [1.0])])"#,
    )
    .unwrap();
    let sweep = serpens(d).args(["sweep", "same.ron", "--quiet"]).output().unwrap();
    let table = String::from_utf8(sweep.stdout).unwrap();
    let speed: f64 = table.lines().nth(1).unwrap().split(',').nth(2).unwrap().parse().unwrap();
    assert_eq!(speed.to_bits(), scores[0].to_bits(), "{table}");
    assert!(
        summary.contains("score: start") && summary.contains("best scene: one/best_sidewinding.ron"),
        "{summary}"
    );
    // Each scene's objective terms, start → best (the best's speed is its score here).
    let speed_line =
        summary.lines().find(|l| l.trim_start().starts_with("sidewinding: speed")).expect(&summary);
    assert!(speed_line.ends_with(&format!("{best:.4}")), "{summary}");
    assert!(d.join("one/progress.png").exists());

    // The best scene runs, with the best parameters set: its speed is the logged best.
    let best_scene = std::fs::read_to_string(d.join("one/best_sidewinding.ron")).unwrap();
    assert!(best_scene.starts_with("// best_sidewinding — "), "{best_scene}");
    let run =
        serpens(d).args(["run", "one/best_sidewinding.ron", "--duration", "3", "--no-rrd"]).output().unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let scene = serpens::scene::Scene::load(d.join("one/best_sidewinding.ron")).unwrap();
    let yaw = serpens::model::network::TransitionTarget::Unit {
        unit: 1,
        parameter: serpens::model::network::UnitParameter::Amplitude,
    };
    let best_row =
        log.lines().skip(1).find(|l| l.split(',').nth(8).unwrap().parse::<f64>().unwrap() == best).unwrap();
    let best_yaw: f64 = best_row.split(',').nth(3).unwrap().parse().unwrap();
    assert_eq!(scene.network().parameter(yaw), Some(best_yaw));
}

#[test]
fn a_search_stopped_by_sigterm_and_resumed_gives_the_uninterrupted_log() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    optimization(d, 4);
    optimize(d, "full", &["--threads", "1", "--quiet"]);
    let full = std::fs::read_to_string(d.join("full/log.csv")).unwrap();
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("serpens"))
        .current_dir(d)
        .args(["optimize", "quick.ron", "--out", "part", "--threads", "1", "--quiet"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Eight evaluations out (into the hidden temporary file): SIGTERM.
    let partial = || {
        std::fs::read_dir(d.join("part"))
            .ok()?
            .filter_map(|e| e.ok())
            .map(|e| e.path())
            .find(|p| p.file_name().unwrap().to_string_lossy().starts_with(".log.csv.partial-"))
    };
    let started = std::time::Instant::now();
    while partial().is_none_or(|p| std::fs::read_to_string(p).unwrap().matches('\n').count() < 9) {
        assert!(started.elapsed() < std::time::Duration::from_secs(300), "no evaluations logged");
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let kill = std::process::Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap();
    assert!(kill.success());
    let status = child.wait().unwrap();
    let mut stderr = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut stderr).unwrap();
    assert_eq!(status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("`--resume` continues"), "{stderr}");
    let part = std::fs::read_to_string(d.join("part/log.csv")).unwrap();
    let rows = part.lines().count() - 1;
    assert!((8..1 + 4 * 6).contains(&rows), "{rows} evaluations before SIGTERM");
    assert!(full.starts_with(&part), "the interrupted log is the start of the full one");
    assert!(!d.join("part/best_sidewinding.ron").exists(), "no best scene from an unfinished search");
    optimize(d, "part", &["--threads", "2", "--quiet", "--resume"]);
    assert_eq!(std::fs::read_to_string(d.join("part/log.csv")).unwrap(), full);
    assert_eq!(
        std::fs::read(d.join("part/best_sidewinding.ron")).unwrap(),
        std::fs::read(d.join("full/best_sidewinding.ron")).unwrap()
    );
    // The log of another search (another seed) is not resumed from.
    let other = std::fs::read_to_string(d.join("quick.ron")).unwrap().replace("seed: 7", "seed: 8");
    std::fs::write(d.join("quick.ron"), other).unwrap();
    let out =
        serpens(d).args(["optimize", "quick.ron", "--out", "part", "--resume", "--quiet"]).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("of other parameters than this search's"), "{stderr}");
    // Nor the log of the same search over another scene: its identity differs.
    let seven = std::fs::read_to_string(d.join("quick.ron")).unwrap().replace("seed: 8", "seed: 7");
    std::fs::write(d.join("quick.ron"), seven).unwrap();
    let icy =
        std::fs::read_to_string(d.join("s.ron")).unwrap().replace("coefficient: 0.8", "coefficient: 0.3");
    std::fs::write(d.join("s.ron"), icy).unwrap();
    let before = std::fs::read(d.join("part/log.csv")).unwrap();
    let out =
        serpens(d).args(["optimize", "quick.ron", "--out", "part", "--resume", "--quiet"]).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("line 2 (run 0) has identity") && stderr.contains("another scene"), "{stderr}");
    assert_eq!(std::fs::read(d.join("part/log.csv")).unwrap(), before, "the log is left as it was");
}

#[test]
fn bad_optimization_files_are_refused_with_their_field() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let good = std::fs::read_to_string(optimization(d, 2)).unwrap();
    let cases = [
        ("range: (0.3, 1.0)", "range: (1.0, 0.3)", "axes[0].range: must have lo < hi, got (1, 0.3)"),
        ("Unit(\"yaw\", Amplitude)", "Unit(\"roll\", Amplitude)", "axes[0].target: unknown unit `roll` (in "),
        // A target that exists but cannot move is refused as a transition's is.
        (
            "Unit(\"yaw\", Amplitude)",
            "Joint(\"yaw\", 0, Lag)",
            "axes[0].target: joint 0 has no previous joint in its unit",
        ),
        ("(Speed, 1.0)", "(Speed, 0.0)", "objective[0].1: a weight must be a finite number ≠ 0"),
        ("population: 6", "population: 1", "population: must be 2 … 10000, got 1"),
        ("sigma: 0.3", "sigma: 2.0", "sigma: must be > 0 and ≤ 1"),
        ("duration: 3.0", "duration: 1.5", "the objective is measured after 2 s; a run must last longer"),
        ("scenes: [\"s.ron\"]", "scenes: []", "scenes: an optimization needs at least one scene"),
        ("objective: [(Speed, 1.0)]", "objective: [(Fastest, 1.0)]", "Unexpected variant named `Fastest`"),
    ];
    for (from, to, expected) in cases {
        assert!(good.contains(from), "{from}");
        std::fs::write(d.join("bad.ron"), good.replace(from, to)).unwrap();
        let out = serpens(d).args(["optimize", "bad.ron", "--out", "bad", "--quiet"]).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{to}: {stderr}");
        assert!(stderr.starts_with("error: ") && stderr.contains(expected), "{to}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert!(!d.join("bad/log.csv").exists(), "{to}: a log of a refused search");
    }
}

/// Every output is checked before the search runs, and the best scenes'
/// names built from a scene's name stay one file in `--out`, whatever the
/// name (`..`, `/`, 300 characters).
#[test]
fn outputs_are_checked_before_the_search_and_odd_scene_names_stay_in_the_output_directory() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let quick = optimization(d, 1);
    // An output directory that is a file: refused at once, nothing evaluated.
    std::fs::write(d.join("taken"), "").unwrap();
    let started = std::time::Instant::now();
    let out = serpens(d).arg("optimize").arg(&quick).args(["--out", "taken", "--quiet"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(started.elapsed().as_secs() < 5, "refused only after {:?}", started.elapsed());
    // A best scene's path taken by a directory: refused before the search
    // (it used to run the whole search and then fail to write), nothing left.
    std::fs::create_dir_all(d.join("out2/best_sidewinding.ron")).unwrap();
    let started = std::time::Instant::now();
    let out = serpens(d).arg("optimize").arg(&quick).args(["--out", "out2", "--quiet"]).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("best_sidewinding.ron"), "{stderr}");
    assert!(started.elapsed().as_secs() < 5, "refused only after {:?}", started.elapsed());
    assert_eq!(std::fs::read_dir(d.join("out2")).unwrap().count(), 1, "only the directory that was there");
    let text = std::fs::read_to_string(d.join("s.ron")).unwrap();
    for name in ["../../escape", &"n".repeat(300)] {
        std::fs::write(d.join("s.ron"), text.replace("name: \"sidewinding\"", &format!("name: \"{name}\"")))
            .unwrap();
        let out_dir = d.join("out");
        let _ = std::fs::remove_dir_all(&out_dir);
        let out = serpens(d).arg("optimize").arg(&quick).args(["--out", "out", "--quiet"]).output().unwrap();
        assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
        let mut files: Vec<String> = std::fs::read_dir(&out_dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        files.sort();
        assert_eq!(files.len(), 3, "{files:?}");
        assert!(files.iter().any(|f| f.starts_with("best_") && f.ends_with(".ron")), "{files:?}");
        assert!(!d.parent().unwrap().join("escape.ron").exists());
    }
}
