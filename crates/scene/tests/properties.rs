//! Property tests of the scene loader: generated valid scenes load with the
//! topology they describe; corrupted scenes never panic.

use proptest::prelude::*;
use serpens_scene::Scene;

/// A valid unit: `(joints, amplitude, lag, frequency, axis)`.
fn unit() -> impl Strategy<Value = (usize, f64, f64, f64, u8)> {
    (1usize..9, -1.0f64..1.0, -3.0f64..3.0, 0.0f64..1.5, 0u8..3)
}

fn scene_text(
    units: &[(usize, f64, f64, f64, u8)],
    coupled: bool,
    transition: Option<(usize, f64)>,
) -> String {
    let mut s = String::from("(\n    simulation: (duration: 1.0, physics: false),\n    units: [\n");
    for (i, (joints, amplitude, lag, frequency, axis)) in units.iter().enumerate() {
        let axis = ["Pitch", "Yaw", "Vector(0.0, 0.6, 0.8)"][*axis as usize];
        s += &format!(
            "        (name: \"u{i}\", axis: {axis}, joints: {joints}, amplitude: {amplitude:?}, lag: {lag:?}, frequency: {frequency:?}),\n"
        );
    }
    s += "    ],\n";
    if coupled {
        s += "    couplings: [";
        for i in 1..units.len() {
            s += &format!("(between: (\"u{}\", \"u{i}\"), weight: 40.0, phase_bias: 0.5), ", i - 1);
        }
        s += "],\n";
    }
    if let Some((u, to)) = transition {
        s += &format!(
            "    transitions: [(target: Unit(\"u{}\", Amplitude), to: {to:?}, start: 0.5, duration: 0.3)],\n",
            u % units.len()
        );
    }
    s + ")\n"
}

/// Cases per property: 256, or `SERPENS_FUZZ_CASES` (the long fuzz run of the README).
fn cases() -> u32 {
    std::env::var("SERPENS_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(256)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn generated_valid_scenes_load(
        units in prop::collection::vec(unit(), 1..5),
        coupled in any::<bool>(),
        transition in prop::option::of((0usize..8, -1.0f64..1.0)),
    ) {
        let text = scene_text(&units, coupled, transition);
        let scene = Scene::parse(&text, "generated.ron").map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        let joints: usize = units.iter().map(|u| u.0).sum();
        prop_assert_eq!(scene.network().joint_count(), joints);
        prop_assert_eq!(scene.body().joints.len(), joints);
        prop_assert_eq!(scene.network().rhythm_couplings.len(), units.len() - 1);
        prop_assert_eq!(scene.network().transitions.len(), usize::from(transition.is_some()));
    }

    #[test]
    fn corrupted_scenes_never_panic(
        preset in 0usize..10,
        edits in prop::collection::vec((any::<prop::sample::Index>(), 0usize..12, any::<char>(), 0u8..3), 1..6),
    ) {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
        let mut files: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "ron"))
            .collect();
        files.sort();
        let mut text: Vec<char> = std::fs::read_to_string(&files[preset % files.len()]).unwrap().chars().collect();
        for (at, len, c, kind) in edits {
            let i = at.index(text.len().max(1)).min(text.len());
            match kind {
                0 => { text.drain(i..(i + len).min(text.len())); }
                1 => text.insert(i, c),
                _ => if i < text.len() { text[i] = c },
            }
        }
        let text: String = text.into_iter().collect();
        // Either a scene or an error that says where: never a panic.
        match Scene::parse(&text, "corrupted.ron") {
            Ok(scene) => prop_assert!(scene.network().joint_count() > 0),
            Err(e) => prop_assert!(!e.errors.is_empty() && e.to_string().starts_with("corrupted.ron")),
        }
    }
}
