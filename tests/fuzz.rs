//! Fuzzing beyond the scene loader (whose own properties live in
//! `crates/scene/tests/properties.rs`): `plot`'s CSV input, the command
//! line's arguments and the tables `sweep --resume` is offered. Whatever they
//! are given: no panic, a documented exit code, an `error:` line when it
//! fails; a resumed sweep ends with its own table or refuses.
//!
//! ```sh
//! SERPENS_FUZZ_CASES=10000 cargo test --release --test fuzz
//! ```

use std::path::Path;
use std::sync::OnceLock;

use proptest::prelude::*;

/// Cases per property: 48, or `SERPENS_FUZZ_CASES`.
fn cases() -> u32 {
    std::env::var("SERPENS_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(48)
}

/// A real run's CSV (2 s of sidewinding with physics), made once.
fn run_csv() -> &'static str {
    static CSV: OnceLock<String> = OnceLock::new();
    CSV.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/sidewinding.ron");
        let out = assert_cmd::Command::cargo_bin("serpens")
            .unwrap()
            .current_dir(dir.path())
            .arg("run")
            .arg(scene)
            .args(["--duration", "2", "--no-rrd", "--quiet", "--csv", "r.csv", "--sample-hz", "20"])
            .output()
            .unwrap();
        assert!(out.status.success());
        std::fs::read_to_string(dir.path().join("r.csv")).unwrap()
    })
}

/// Cells a hostile or broken CSV may hold.
fn cell() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("1e308".to_string()),
        Just("-1e308".to_string()),
        Just("NaN".to_string()),
        Just("inf".to_string()),
        Just("".to_string()),
        Just("x".to_string()),
        any::<f64>().prop_map(|v| v.to_string()),
        "[a-z.,\"]{0,6}",
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn plot_parses_and_draws_any_csv_without_panicking(
        edits in prop::collection::vec((0usize..4000, 0usize..40, cell()), 0..12),
        cut in 0usize..100_000,
        width in 200u32..500,
        height in 150u32..400,
    ) {
        // A real CSV with cells replaced, lines cut short or dropped.
        let mut lines: Vec<Vec<String>> =
            run_csv().lines().map(|l| l.split(',').map(String::from).collect()).collect();
        for (line, column, value) in edits {
            let n = lines.len();
            let row = &mut lines[line % n];
            let c = column % row.len().max(1);
            if let Some(cell) = row.get_mut(c) {
                *cell = value;
            }
        }
        let text: String = lines.iter().map(|r| r.join(",") + "\n").collect();
        let text = &text[..text.len().min(cut.max(1)).min(text.len())];
        let text = match text.char_indices().last() {
            Some(_) if text.is_char_boundary(text.len()) => text,
            _ => "",
        };
        if let Ok(table) = serpens_plot::RunTable::parse(text) {
            let _ = serpens_plot::render_png(&table, "fuzz", width, height);
        }
    }
}

/// Arguments the command line may be given.
fn argument() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("run".to_string()),
        Just("check".to_string()),
        Just("plot".to_string()),
        Just("sweep".to_string()),
        Just("export-mjcf".to_string()),
        Just("s.ron".to_string()),
        Just("r.csv".to_string()),
        Just("-o".to_string()),
        Just("out.png".to_string()),
        Just("--csv".to_string()),
        Just("--rrd".to_string()),
        Just("--no-rrd".to_string()),
        Just("--sample-hz".to_string()),
        Just("--threads".to_string()),
        Just("--shard".to_string()),
        Just("--width".to_string()),
        Just("--robot".to_string()),
        Just("--resume".to_string()),
        Just("-".to_string()),
        Just("/dev/null".to_string()),
        Just("1e308".to_string()),
        Just("-1".to_string()),
        Just("NaN".to_string()),
        Just("0".to_string()),
        Just("3/2".to_string()),
        "[ -~]{0,8}",
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn the_command_line_never_panics(args in prop::collection::vec(argument(), 0..7)) {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/figure8.ron");
        std::fs::copy(scene, d.join("s.ron")).unwrap();
        std::fs::write(d.join("r.csv"), run_csv()).unwrap();
        // Runs stay short: every `run` gets a small duration of its own.
        let mut full = args.clone();
        if full.first().is_some_and(|a| a == "run") {
            full.extend(["--duration".to_string(), "0.05".to_string()]);
        }
        let out = assert_cmd::Command::cargo_bin("serpens")
            .unwrap()
            .current_dir(d)
            .args(&full)
            .timeout(std::time::Duration::from_secs(60))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        prop_assert!(!stderr.contains("panicked") && !stderr.contains("RUST_BACKTRACE"), "{full:?}: {stderr}");
        let code = out.status.code();
        prop_assert!(matches!(code, Some(0..=2)), "{full:?}: exit {code:?}: {stderr}");
        if code != Some(0) {
            prop_assert!(stderr.lines().any(|l| l.starts_with("error:") || l.starts_with("error: ")) || stderr.contains("Usage"), "{full:?}: {stderr}");
        }
    }
}

/// A 6-run sweep without physics (`grid.ron` over `s.ron`) and the tables
/// `--resume` may be offered: its own, finished; the same grid over an
/// edited scene (another identity); another grid of the same header.
struct ResumeTables {
    scene: String,
    grid: String,
    own: String,
    other_scene: String,
    other_grid: String,
}

fn resume_tables() -> &'static ResumeTables {
    static TABLES: OnceLock<ResumeTables> = OnceLock::new();
    TABLES.get_or_init(|| {
        let scene = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/sidewinding.ron"))
            .unwrap();
        let grid = |yaw: &str| {
            format!(
                r#"(scene: "s.ron", duration: 2.5, physics: false, axes: [(target: Unit("yaw", Amplitude), values: [{yaw}]), (target: Unit("pitch", Amplitude), values: [0.2, 0.3])])"#
            )
        };
        let table = |scene: &str, grid: &str| {
            let dir = tempfile::tempdir().unwrap();
            std::fs::write(dir.path().join("s.ron"), scene).unwrap();
            std::fs::write(dir.path().join("grid.ron"), grid).unwrap();
            let out = assert_cmd::Command::cargo_bin("serpens")
                .unwrap()
                .current_dir(dir.path())
                .args(["sweep", "grid.ron", "--quiet", "--csv", "t.csv"])
                .output()
                .unwrap();
            assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
            std::fs::read_to_string(dir.path().join("t.csv")).unwrap()
        };
        let own_grid = grid("0.5, 0.6, 0.7");
        ResumeTables {
            own: table(&scene, &own_grid),
            other_scene: table(&scene.replace("weight: 80.0", "weight: 20.0"), &own_grid),
            other_grid: table(&scene, &grid("0.5, 0.65, 0.7")),
            scene,
            grid: own_grid,
        }
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() })]

    /// Any table made of this sweep's rows, other sweeps' rows and garbage:
    /// `--resume` either ends with exactly the uninterrupted table or
    /// refuses (exit 2, an `error: --resume:` line, the table untouched).
    /// (Rows whose results were edited by hand are not in the mix: nothing
    /// in a row tells edited results from computed ones.)
    #[test]
    fn a_resumed_sweep_keeps_only_its_own_rows(
        header in prop_oneof![3 => Just(0usize), 1 => Just(1usize), 1 => Just(2usize)],
        rows in prop::collection::vec((0usize..4, 0usize..6), 0..9),
        cut in prop::option::of(1usize..40),
    ) {
        let t = resume_tables();
        let lines = |table: &str| table.lines().map(String::from).collect::<Vec<String>>();
        let (own, other_scene, other_grid) = (lines(&t.own), lines(&t.other_scene), lines(&t.other_grid));
        let mut text = match header {
            0 => own[0].clone(),
            1 => own[0].replace(",identity", ""),
            _ => "run,yaw.Amplitude,status".to_string(),
        } + "\n";
        for (source, run) in rows {
            let row = match source {
                0 => own[1 + run].clone(),
                1 => other_scene[1 + run].clone(),
                2 => other_grid[1 + run].clone(),
                _ => format!("{run},x"),
            };
            text += &(row + "\n");
        }
        if let Some(cut) = cut {
            text.truncate(text.len().saturating_sub(cut));
        }
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::write(d.join("s.ron"), &t.scene).unwrap();
        std::fs::write(d.join("grid.ron"), &t.grid).unwrap();
        std::fs::write(d.join("t.csv"), &text).unwrap();
        let out = assert_cmd::Command::cargo_bin("serpens")
            .unwrap()
            .current_dir(d)
            .args(["sweep", "grid.ron", "--quiet", "--csv", "t.csv", "--resume"])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        let table = std::fs::read_to_string(d.join("t.csv")).unwrap();
        match out.status.code() {
            Some(0) => prop_assert_eq!(&table, &t.own, "resumed from {:?}", text),
            Some(2) => {
                prop_assert!(stderr.lines().any(|l| l.starts_with("error: --resume:")), "{stderr}");
                prop_assert_eq!(&table, &text, "a refused table is left as it was");
            }
            code => prop_assert!(false, "exit {code:?}: {stderr}"),
        }
    }
}
