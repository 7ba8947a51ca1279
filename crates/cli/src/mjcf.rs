//! `serpens export-mjcf`: a scene's robot as a MuJoCo model (MJCF), so the
//! same joint commands can be replayed in MuJoCo.
//!
//! The chain becomes nested bodies from the head (`link0`, with a free
//! joint) to the tail; joint `j` is a hinge named `<unit>_<k>` (the CSV's
//! `out.<unit>.<k>` is its command) about its unit's axis at the face between
//! link `j` and `j + 1`, limited to `±joint_limit`; each joint has a position
//! actuator with the motor's stiffness (`kp`), damping (`kv`) and torque
//! limit (`forcerange`). The ground is a plane with the isotropic friction
//! coefficient; gravity −9.81 along z; the timestep is the scene's `dt`.
//! MuJoCo filters parent–child contacts, as serpens does for adjacent links.
//! Anisotropic friction has no MJCF equivalent and is left out (a comment in
//! the file says so).

use std::fmt::Write;

use serpens_scene::Scene;

/// The MJCF document of `scene`'s robot.
pub fn mjcf(scene: &Scene) -> String {
    let body = scene.body();
    let net = scene.network();
    let (l, w, h) = (body.link.length, body.link.width, body.link.height);
    let mu = body.friction.coefficient;
    let mut x = String::new();
    let _ = writeln!(
        x,
        "<!-- {} exported by serpens export-mjcf: {} links, {} hinge joints. -->",
        xml_comment(&scene.name),
        body.link_count(),
        body.joints.len()
    );
    if let Some(a) = body.friction.anisotropic {
        let _ = writeln!(
            x,
            "<!-- The scene's anisotropic friction (normal {}, tangential {}) has no MJCF equivalent: isotropic {} is used. -->",
            a.normal, a.tangential, mu
        );
    }
    let _ = writeln!(x, "<mujoco model=\"{}\">", xml_attribute(&scene.name));
    let _ = writeln!(x, "  <compiler angle=\"radian\"/>");
    let _ = writeln!(
        x,
        "  <option timestep=\"{}\" gravity=\"0 0 -9.81\" integrator=\"implicitfast\"/>",
        scene.simulation().dt
    );
    let _ = writeln!(x, "  <default>");
    let _ = writeln!(
        x,
        "    <geom type=\"box\" size=\"{} {} {}\" mass=\"{}\" friction=\"{mu} 0.005 0.0001\"/>",
        l / 2.0,
        w / 2.0,
        h / 2.0,
        body.link.mass
    );
    let _ = writeln!(x, "  </default>");
    let _ = writeln!(x, "  <worldbody>");
    let _ = writeln!(
        x,
        "    <geom name=\"ground\" type=\"plane\" size=\"50 50 0.1\" friction=\"{mu} 0.005 0.0001\"/>"
    );
    let names: Vec<String> = body
        .joints
        .iter()
        .map(|j| xml_attribute(&format!("{}_{}", net.units[j.unit].name, j.index)))
        .collect();
    let mut indent = "    ".to_string();
    let _ = writeln!(x, "{indent}<body name=\"link0\" pos=\"0 0 {}\">", h / 2.0 + 1e-3);
    let _ = writeln!(x, "{indent}  <freejoint name=\"root\"/>");
    let _ = writeln!(x, "{indent}  <geom name=\"link0\"/>");
    for (j, joint) in body.joints.iter().enumerate() {
        indent.push_str("  ");
        let [ax, ay, az] = joint.axis;
        let _ = writeln!(x, "{indent}<body name=\"link{}\" pos=\"{} 0 0\">", j + 1, -l);
        let _ = writeln!(
            x,
            "{indent}  <joint name=\"{}\" type=\"hinge\" axis=\"{ax} {ay} {az}\" pos=\"{} 0 0\" limited=\"true\" range=\"{} {}\"/>",
            names[j],
            l / 2.0,
            -body.joint_limit,
            body.joint_limit
        );
        let _ = writeln!(x, "{indent}  <geom name=\"link{}\"/>", j + 1);
    }
    for _ in 0..body.link_count() {
        let _ = writeln!(x, "{indent}</body>");
        indent.truncate(indent.len().saturating_sub(2));
    }
    let _ = writeln!(x, "  </worldbody>");
    let _ = writeln!(x, "  <actuator>");
    let m = body.motor;
    for name in &names {
        let _ = writeln!(
            x,
            "    <position name=\"{name}\" joint=\"{name}\" kp=\"{}\" kv=\"{}\" forcelimited=\"true\" forcerange=\"{} {}\"/>",
            m.stiffness, m.damping, -m.max_torque, m.max_torque
        );
    }
    let _ = writeln!(x, "  </actuator>");
    let _ = writeln!(x, "</mujoco>");
    x
}

/// `text` as an XML attribute value between double quotes: `& < > " '` escaped.
fn xml_attribute(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// `text` inside an XML comment, which may not contain `--` (nor end in `-`).
fn xml_comment(text: &str) -> String {
    let mut out = text.to_string();
    while out.contains("--") {
        out = out.replace("--", "- -");
    }
    if out.ends_with('-') {
        out.push(' ');
    }
    out
}
