//! `serpens export-mjcf`: the model parses (with MuJoCo when its Python
//! package is installed, as `.ci/run` does; else as XML) with the right
//! joints, limits and actuators.

use std::path::Path;
use std::process::Command;

/// `serpens export-mjcf SCENE -o XML`, which must succeed.
/// The output of the Python `probe` run on `xml` with `args`; `None` (the
/// test skips) when MuJoCo's Python package is missing, which
/// `SERPENS_REQUIRE_MUJOCO=1` makes a failure. The probe prints `no mujoco`
/// when it cannot import it.
fn mujoco_probe(probe: &str, xml: &Path, args: &[String]) -> Option<String> {
    let out =
        Command::new("python3").arg("-c").arg(probe).arg(xml).args(args).output().expect("python3 runs");
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{}: {}", xml.display(), String::from_utf8_lossy(&out.stderr));
    if text.trim() == "no mujoco" {
        let required = std::env::var("SERPENS_REQUIRE_MUJOCO").is_ok_and(|v| v == "1");
        assert!(!required, "SERPENS_REQUIRE_MUJOCO=1 but mujoco is not importable");
        eprintln!("skipped: MuJoCo's Python package is not installed");
        return None;
    }
    Some(text)
}

fn export(scene: &Path, xml: &Path) {
    let out = assert_cmd::Command::cargo_bin("serpens")
        .unwrap()
        .args(["export-mjcf"])
        .arg(scene)
        .arg("-o")
        .arg(xml)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn the_exported_model_loads_with_the_right_joints_and_limits() {
    let dir = tempfile::tempdir().unwrap();
    let xml = dir.path().join("robot.xml");
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/sidewinding.ron");
    export(&scene, &xml);
    let check = r#"
import sys, xml.etree.ElementTree as E
root = E.parse(sys.argv[1]).getroot()
hinges = [j for j in root.iter('joint') if j.get('type') == 'hinge']
acts = root.findall('./actuator/position')
print('xml', len(hinges), len(acts), hinges[0].get('range'), hinges[0].get('axis'), hinges[1].get('axis'), acts[0].get('kp'), acts[0].get('forcerange'))
try:
    import mujoco
except ImportError:
    sys.exit(0)
m = mujoco.MjModel.from_xml_path(sys.argv[1])
print('mujoco', m.njnt - 1, m.nu, m.nbody - 1, '%.4f' % m.jnt_range[1][1])
"#;
    let result = Command::new("python3").arg("-c").arg(check).arg(&xml).output().expect("python3 runs");
    let stdout = String::from_utf8_lossy(&result.stdout);
    assert!(result.status.success(), "{}\n{}", stdout, String::from_utf8_lossy(&result.stderr));
    assert!(
        stdout.contains("xml 12 12 -1.5707963267948966 1.5707963267948966 0 1 0 0 0 1 30 -3 3"),
        "{stdout}"
    );
    if stdout.contains("mujoco") {
        // 12 hinges besides the free root joint, 12 actuators, 13 links, ±π/2.
        assert!(stdout.contains("mujoco 12 12 13 1.5708"), "{stdout}");
    }
}

#[test]
fn a_hostile_scene_name_is_escaped_and_stays_a_literal_name() {
    let dir = tempfile::tempdir().unwrap();
    // (A `"` or `,` is refused at load: names become CSV columns.)
    let name = r#"a'/><include file='/etc/passwd'/><x y='&<>--"#;
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/sidewinding.ron"))
        .unwrap()
        .replacen("name: \"sidewinding\"", &format!("name: {name:?}"), 1);
    let scene = dir.path().join("hostile.ron");
    std::fs::write(&scene, text).unwrap();
    let xml = dir.path().join("robot.xml");
    export(&scene, &xml);
    let check = r#"
import sys, xml.etree.ElementTree as E
root = E.parse(sys.argv[1]).getroot()
assert root.get('model') == sys.argv[2], root.get('model')
assert not list(root.iter('include'))
try:
    import mujoco
except ImportError:
    sys.exit(0)
mujoco.MjModel.from_xml_path(sys.argv[1])
print('mujoco loads it')
"#;
    let result =
        Command::new("python3").arg("-c").arg(check).arg(&xml).arg(name).output().expect("python3 runs");
    assert!(result.status.success(), "{}", String::from_utf8_lossy(&result.stderr));
}

/// The terrain presets in MuJoCo: the exported ground has serpens' heights
/// (rays cast down in MuJoCo against `Surface::height_at`), and the robot
/// starts clear of it.
#[test]
fn the_terrain_is_exported_with_its_heights() {
    let dir = tempfile::tempdir().unwrap();
    let probe = r#"
import sys
try:
    import mujoco
except ImportError:
    print('no mujoco'); sys.exit(0)
import numpy as np
m = mujoco.MjModel.from_xml_path(sys.argv[1])
d = mujoco.MjData(m)
mujoco.mj_forward(m, d)
geomid = np.zeros(1, dtype=np.int32)
for p in sys.argv[2:]:
    x, y = map(float, p.split(','))
    dist = mujoco.mj_ray(m, d, np.array([x, y, 2.0]), np.array([0.0, 0.0, -1.0]), None, 1, -1, geomid)
    print('%r' % (2.0 - dist))
print('lowest link bottom %r' % float(min(d.geom_xpos[i][2] - m.geom_size[i][2] for i in range(m.ngeom) if m.geom_bodyid[i] > 0)))
"#;
    let points = [(0.3, 1.0), (-1.7, 2.3), (2.2, -1.9), (0.05, 3.4), (-3.1, -0.6), (1.1, 0.9)];
    for preset in ["terrain_rough", "terrain_slope", "terrain_pegs"] {
        let xml = dir.path().join(format!("{preset}.xml"));
        export(Path::new(preset), &xml);
        let args: Vec<String> = points.iter().map(|(x, y)| format!("{x},{y}")).collect();
        let Some(text) = mujoco_probe(probe, &xml, &args) else { return };
        let scene =
            serpens::scene::Scene::from_preset(serpens::scene::presets::find(preset).unwrap()).unwrap();
        let surface = &scene.terrain().surface;
        let mut lines = text.lines();
        for &(x, y) in &points {
            let mujoco: f64 = lines.next().unwrap().parse().unwrap();
            let serpens = surface.height_at(x, y);
            // The hfield's triangles split each cell along the other diagonal than bilinear interpolation.
            assert!(
                (mujoco - serpens).abs() < 2e-3,
                "{preset} at ({x}, {y}): MuJoCo {mujoco} m, serpens {serpens} m"
            );
        }
        let bottom: f64 = lines.next().unwrap().trim_start_matches("lowest link bottom ").parse().unwrap();
        let clearance = serpens::physics::start_clearance(scene.body(), Default::default(), scene.terrain());
        assert!((bottom - clearance - 1e-3).abs() < 1e-6, "{preset}: the robot starts at {bottom} m");
    }
}

/// MuJoCo combines two geoms' friction by the larger unless one has the
/// higher priority: every terrain geom has priority 1 and the smaller of the
/// links' friction and its own (an obstacle's, else the ground's), so that
/// MuJoCo's contacts have serpens' `Min` friction; its own coefficient is
/// its user datum (−1 where it has none), which the anisotropic replay reads.
#[test]
fn terrain_geoms_carry_their_own_friction_with_priority() {
    let dir = tempfile::tempdir().unwrap();
    let scene = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/sidewinding.ron"))
        .unwrap()
        .replacen(
            "    body: (",
            "    ground: (friction: 0.6, obstacles: [\n        Box(center: (1.0, 1.0), size: (0.2, 0.2, 0.05), friction: 0.2),\n        Cylinder(center: (-1.0, 1.0), radius: 0.02, height: 0.1),\n        Box(center: (2.0, 1.0), size: (0.2, 0.2, 0.05), friction: 1.5),\n    ]),\n    body: (",
            1,
        );
    let path = dir.path().join("frictions.ron");
    std::fs::write(&path, scene).unwrap();
    let xml = dir.path().join("frictions.xml");
    export(&path, &xml);
    let probe = r#"
import sys
try:
    import mujoco
except ImportError:
    print('no mujoco'); sys.exit(0)
m = mujoco.MjModel.from_xml_path(sys.argv[1])
for name in ['ground', 'obstacle0', 'obstacle1', 'obstacle2', 'link0']:
    g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name) if name != 'link0' else m.body_geomadr[1]
    print(name, repr(float(m.geom_friction[g][0])), int(m.geom_priority[g]), repr(float(m.geom_user[g][0])))
"#;
    let Some(text) = mujoco_probe(probe, &xml, &[]) else { return };
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines,
        [
            "ground 0.6 1 0.6",
            "obstacle0 0.2 1 0.2",
            "obstacle1 0.6 1 0.6",
            "obstacle2 0.8 1 1.5",
            "link0 0.8 0 0.0"
        ],
        "the smaller of the links' 0.8 and the geom's own, with priority; its own as user datum"
    );
    // Without a terrain friction the ground has none of its own: −1.
    let plain = dir.path().join("plain.xml");
    export(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/sidewinding.ron"), &plain);
    let Some(text) = mujoco_probe(probe, &plain, &[]) else { return };
    assert!(text.starts_with("ground 0.8 1 -1.0\n"), "{text}");
}

/// Water that fills the scene is MuJoCo's fluid (density, viscosity, its
/// current as `wind`) with each link's buoyancy as its gravity compensation;
/// media MuJoCo cannot hold are left out with a warning and a comment; every
/// preset with media exports and loads.
#[test]
fn water_everywhere_is_mujocos_fluid_and_other_media_are_named_as_left_out() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene = std::fs::read_to_string(root.join("scenes/swimming.ron")).unwrap().replace(
        "viscosity: 0.001))]",
        "viscosity: 0.002, current: (0.1, -0.2, 0.0))), (region: Box(min: (0.0, 0.0, 0.0), max: (1.0, 1.0, 0.1)), medium: Mud())]",
    );
    let path = dir.path().join("water.ron");
    std::fs::write(&path, scene).unwrap();
    let xml = dir.path().join("water.xml");
    let out = assert_cmd::Command::cargo_bin("serpens")
        .unwrap()
        .arg("export-mjcf")
        .arg(&path)
        .arg("-o")
        .arg(&xml)
        .output()
        .unwrap();
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("media[1] (mud) has no MJCF equivalent"), "{err}");
    let text = std::fs::read_to_string(&xml).unwrap();
    assert!(text.contains("<!-- media[1] (mud box (0, 0, 0) … (1, 1, 0.1) m)"), "{text}");
    let probe = r#"
import sys
try:
    import mujoco
except ImportError:
    print('no mujoco'); sys.exit(0)
m = mujoco.MjModel.from_xml_path(sys.argv[1])
print(repr(float(m.opt.density)), repr(float(m.opt.viscosity)), [float(w) for w in m.opt.wind])
print(sorted(set(round(float(g), 9) for g in m.body_gravcomp[1:])))
"#;
    let Some(text) = mujoco_probe(probe, &xml, &[]) else { return };
    assert_eq!(
        text.lines().collect::<Vec<_>>(),
        ["1000.0 0.002 [0.1, -0.2, 0.0]", "[1.0]"],
        "ρV/m = 1 for 0.175 kg links"
    );
    for preset in ["swimming", "shore", "mud_patch"] {
        let xml = dir.path().join(format!("{preset}.xml"));
        export(&root.join(format!("scenes/{preset}.ron")), &xml);
        let load = "import sys\ntry:\n    import mujoco\nexcept ImportError:\n    print('no mujoco'); sys.exit(0)\nprint(mujoco.MjModel.from_xml_path(sys.argv[1]).nbody)";
        let Some(bodies) = mujoco_probe(load, &xml, &[]) else { return };
        assert_eq!(bodies.trim(), "14", "{preset}: the world and 13 links");
    }
}
