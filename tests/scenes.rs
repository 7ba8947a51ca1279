//! Scene files: every preset loads and spawns the expected entities; every
//! bad scene in `tests/bad_scenes/` is refused with the error its header
//! comment expects (`// expect: …`, `{file}` standing for its path).

use std::path::{Path, PathBuf};

use serpens::prelude::*;
use serpens::scene::Scene;

fn files(dir: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(dir);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    files.sort();
    files
}

/// Spawn every robot's network of a scene and count the entities of each kind.
fn counts(scene: &Scene) -> Counts {
    let mut world = World::new();
    let mut schedule = Schedule::default();
    CpgPlugin::new(scene.simulation().dt).add_to(&mut world, &mut schedule);
    for robot in scene.robots() {
        spawn_network(&mut world, &robot.network).unwrap();
    }
    schedule.run(&mut world);
    assert!(world.resource::<CpgFault>().0.is_none());
    let count = |f: fn(&EntityRef) -> bool| world.iter_entities().filter(|e| f(e)).count();
    (
        count(|e| e.contains::<RhythmNeuron>()),
        count(|e| e.contains::<PatternNeuron>()),
        count(|e| e.contains::<Motoneuron>()),
        count(|e| e.contains::<ParameterTransition>()),
    )
}

/// RGL, PGL, MNL and transition entities.
type Counts = (usize, usize, usize, usize);

#[test]
fn every_preset_loads_and_spawns_its_network() {
    let expected: &[(&str, Counts, usize)] = &[
        // name, (RGL, PGL, MNL, transition entities), body joints
        ("circular_travelling_wave", (2, 12, 12, 0), 12),
        ("figure8", (2, 4, 4, 0), 4),
        ("lateral_rolling", (2, 12, 12, 0), 12),
        ("lateral_undulation", (2, 12, 12, 0), 12),
        ("lateral_undulation_torque_feedback", (2, 12, 12, 0), 12),
        ("mud_patch", (2, 12, 12, 0), 12),
        // 2 amplitudes × 6 motoneurons, 2 lags × 10 chain edges, 1 phase bias × 2 edges.
        ("rolling_to_sidewinding", (2, 12, 12, 12 + 20 + 2), 12),
        ("shore", (2, 12, 12, 0), 12),
        ("sidewinding", (2, 12, 12, 0), 12),
        ("sidewinding_2x10", (2, 20, 20, 0), 20),
        ("sidewinding_heading_hold", (2, 12, 12, 0), 12),
        ("sidewinding_to_target", (2, 12, 12, 0), 12),
        ("spinning", (2, 12, 12, 0), 12),
        ("swimming", (2, 12, 12, 0), 12),
        ("terrain_pegs", (2, 12, 12, 0), 12),
        ("terrain_rough", (2, 12, 12, 0), 12),
        ("terrain_slope", (2, 12, 12, 0), 12),
        ("three_units", (3, 12, 12, 0), 12),
        // Two robots of 2 units and 12 joints each (the first robot's body).
        ("two_snakes", (4, 24, 24, 0), 12),
        ("vertical_undulation", (2, 12, 12, 0), 12),
    ];
    let presets = files("scenes");
    assert_eq!(presets.len(), expected.len(), "a preset without an expectation, or a missing preset");
    for (path, (name, entities, joints)) in presets.iter().zip(expected) {
        let scene = Scene::load(path).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(&scene.name, name);
        assert_eq!(counts(&scene), *entities, "{name}");
        assert_eq!(scene.body().joints.len(), *joints, "{name}");
        let header = std::fs::read_to_string(path).unwrap();
        assert!(header.starts_with(&format!("// {name} — ")), "{name}: header comment");
        assert!(header.contains("Expect"), "{name}: says what to expect");
    }
}

#[test]
fn the_serpenoid_preset_has_the_amplitude_its_comment_says() {
    let scene =
        Scene::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/sidewinding_2x10.ron")).unwrap();
    let pitch = &scene.network().units[0];
    assert!((pitch.joints[0].desired.amplitude - 0.3).abs() < 1e-3);
    assert!((pitch.lag - std::f64::consts::PI / 5.0).abs() < 1e-12);
}

#[test]
fn every_bad_scene_is_refused_with_its_error() {
    let bad = files("tests/bad_scenes");
    assert!(bad.len() >= 20);
    for path in bad {
        let text = std::fs::read_to_string(&path).unwrap();
        let expected: Vec<String> = text
            .lines()
            .filter_map(|l| l.strip_prefix("// expect: "))
            .map(|e| e.replace("{file}", &path.display().to_string()))
            .collect();
        assert!(!expected.is_empty(), "{}: no `// expect:` line", path.display());
        let err = Scene::load(&path).expect_err(&format!("{} should be refused", path.display())).to_string();
        for e in &expected {
            assert!(err.contains(e.as_str()), "{}:\n  expected `{e}`\n  got:\n{err}", path.display());
        }
        // One problem, one line, and no problem the file does not expect.
        for line in err.lines() {
            assert!(
                expected.iter().any(|e| line.contains(e.as_str())),
                "{}: an unexpected problem:\n{line}",
                path.display()
            );
        }
    }
}

#[test]
fn a_joint_override_inherits_every_field_it_leaves_out_from_its_unit() {
    let unit = r#"(name: "u", joints: 3, frequency: 0.5, amplitude: 0.4, offset: 0.1,
        harmonics: [(order: 2, sin: 0.05)], motoneuron: (tau: 0.7, alpha: 20.0, mode: Filter),
        overrides: {OVERRIDES})"#;
    let network = |overrides: &str| {
        let text = format!("(units: [{}])", unit.replace("OVERRIDES", overrides));
        Scene::parse(&text, "inherit.ron").unwrap().network().clone()
    };
    let plain = network("");
    let unit_joint = plain.units[0].joints[1].clone();
    assert_eq!(unit_joint.gains, DmpGains { tau: 0.7, alpha: 20.0, mode: DmpMode::Filter });
    // Each field alone: the others stay the unit's.
    type Change = fn(&mut serpens::model::network::JointSpec);
    let cases: [(&str, Change); 8] = [
        ("motoneuron: (tau: 0.5)", |j| j.gains.tau = 0.5),
        ("motoneuron: (alpha: 6.0)", |j| j.gains.alpha = 6.0),
        ("motoneuron: (mode: Tracking)", |j| j.gains.mode = DmpMode::Tracking),
        ("amplitude: 0.2", |j| j.desired.amplitude = 0.2),
        ("offset: -0.3", |j| j.desired.offset = -0.3),
        ("harmonics: []", |j| j.desired.harmonics.clear()),
        ("frequency: 0.8", |j| j.frequency = 0.8),
        ("initial_phase: 1.5", |j| j.initial_phase = 1.5),
    ];
    for (field, change) in cases {
        let overridden = network(&format!("1: ({field})"));
        let mut expected = unit_joint.clone();
        change(&mut expected);
        assert_eq!(overridden.units[0].joints[1], expected, "override `{field}`");
        // The other joints are untouched.
        assert_eq!(overridden.units[0].joints[0], plain.units[0].joints[0], "override `{field}`");
    }
}
