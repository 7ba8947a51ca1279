//! `serpens export-mjcf`: the model parses (with MuJoCo when its Python
//! package is installed, as `.ci/run` does; else as XML) with the right
//! joints, limits and actuators.

use std::path::Path;
use std::process::Command;

/// `serpens export-mjcf SCENE -o XML`, which must succeed.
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
    let name = r#"a"/><include file="/etc/passwd"/><x y="&<'--"#;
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
