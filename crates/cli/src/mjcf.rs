//! `serpens export-mjcf`: a scene's robot as a MuJoCo model (MJCF), so the
//! same joint commands can be replayed in MuJoCo.
//!
//! The chain becomes nested bodies from the head (`link0`, with a free
//! joint) to the tail; joint `j` is a hinge named `<unit>_<k>` (the CSV's
//! `out.<unit>.<k>` is its command) about its unit's axis at the face between
//! link `j` and `j + 1`, limited to `±joint_limit`; each joint has a position
//! actuator with the motor's stiffness (`kp`), damping (`kv`) and torque
//! limit (`forcerange`). The ground is the scene's terrain: a plane (flat,
//! or tilted by its `zaxis` for a slope), boxes for steps and box obstacles,
//! vertical cylinders for pegs, an `hfield` for a heightfield (its elevation
//! data inline, highest y first, normalised by MuJoCo to `[0, size z]` above
//! the geom's position, which is the lowest height), each with the smaller of
//! the links' friction and its own (an obstacle's, else the terrain's) and
//! `priority="1"`, so that MuJoCo's contacts take the terrain geom's friction
//! instead of the larger of the two (serpens combines them by `Min`); the
//! robot starts as high above the terrain as in serpens. Gravity −9.81 along
//! z; the timestep is the scene's `dt`.
//! MuJoCo filters parent–child contacts, as serpens does for adjacent links.
//! Anisotropic friction has no MJCF equivalent and is left out (a comment in
//! the file says so); so that a replay can rebuild it, every terrain geom
//! carries its own coefficient in serpens as its user datum (`user`, −1 where
//! it has none and the links' coefficients decide). Water that fills the
//! scene becomes MuJoCo's fluid (`density`, `viscosity`, `wind` for its
//! current): MuJoCo's inertia-box model is serpens' water law with drag
//! coefficients 1, each link's box its equivalent inertia box; it has no
//! buoyancy, which each link body gets as its gravity compensation
//! (`gravcomp = ρV/m`, the lift of the immersed box at its centre). Other media
//! (water or mud in a region, friction patches) have no MJCF equivalent and
//! are left out, each with a comment.

use std::fmt::Write;

use serpens_model::media::{Medium, MediumRegion, Region, Water};
use serpens_model::terrain::{Obstacle, Surface, Terrain};
use serpens_scene::Scene;

/// What of `media` MuJoCo can take: water that fills the scene (the first
/// fluid region `Everywhere`, for MuJoCo's inertia-box fluid model, which is
/// serpens' water law with drag coefficients 1), and the indices of the
/// regions it cannot (every other fluid region and every friction patch).
pub fn mujoco_fluid(media: &[MediumRegion]) -> (Option<Water>, Vec<usize>) {
    let first_fluid = media.iter().position(|m| m.medium.is_fluid());
    let water = first_fluid.and_then(|r| match (media[r].region, media[r].medium) {
        (Region::Everywhere, Medium::Water(w)) => Some(w),
        _ => None,
    });
    let exported = water.and(first_fluid);
    (water, (0..media.len()).filter(|&r| Some(r) != exported).collect())
}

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
    let _ = writeln!(x, "  <size nuser_geom=\"1\"/>");
    let (water, left_out) = mujoco_fluid(&scene.terrain().media);
    for r in &left_out {
        let m = &scene.terrain().media[*r];
        let _ = writeln!(
            x,
            "<!-- media[{r}] ({} {}) has no MJCF equivalent (MuJoCo's fluid fills the whole scene; it has no friction regions): left out. -->",
            m.medium.kind(),
            m.region
        );
    }
    // MuJoCo's fluid model has no buoyancy: the water's lift `ρ V g` on each
    // (wholly immersed) link is its gravity compensation, `ρ V / m` of its weight.
    let buoyancy = water.map_or(String::new(), |water| {
        format!(" gravcomp=\"{}\"", water.density * l * w * h / body.link.mass)
    });
    let fluid = match water {
        Some(w) => {
            if w.drag != [1.0; 3] {
                let _ = writeln!(
                    x,
                    "<!-- The water's drag coefficients {:?} are 1 in MuJoCo's inertia-box model. -->",
                    w.drag
                );
            }
            let [u, v, z] = w.current;
            format!(" density=\"{}\" viscosity=\"{}\" wind=\"{u} {v} {z}\"", w.density, w.viscosity)
        }
        None => String::new(),
    };
    let _ = writeln!(
        x,
        "  <option timestep=\"{}\" gravity=\"0 0 -9.81\" integrator=\"implicitfast\"{fluid}/>",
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
    let terrain = scene.terrain();
    if let Surface::Heightfield(field) = &terrain.surface {
        let (low, high) = field.range();
        let [x0, y0, x1, y1] = field.extent();
        // MuJoCo's first row is at the highest y: the grid's rows, last first.
        let elevation: Vec<String> = (0..field.rows)
            .rev()
            .flat_map(|r| (0..field.columns).map(move |c| field.at(r, c).to_string()))
            .collect();
        let _ = writeln!(x, "  <asset>");
        let _ = writeln!(
            x,
            "    <hfield name=\"terrain\" nrow=\"{}\" ncol=\"{}\" size=\"{} {} {} 0.1\" elevation=\"{}\"/>",
            field.rows,
            field.columns,
            (x1 - x0) / 2.0,
            (y1 - y0) / 2.0,
            (high - low).max(1e-6),
            elevation.join(" ")
        );
        let _ = writeln!(x, "  </asset>");
    }
    let _ = writeln!(x, "  <worldbody>");
    let _ = x.write_str(&terrain_geoms(terrain, mu));
    let names: Vec<String> = body
        .joints
        .iter()
        .map(|j| xml_attribute(&format!("{}_{}", net.units[j.unit].name, j.index)))
        .collect();
    let mut indent = "    ".to_string();
    let lift = serpens_physics::start_clearance(body, serpens_physics::Placement::default(), terrain);
    let _ = writeln!(x, "{indent}<body name=\"link0\" pos=\"0 0 {}\"{buoyancy}>", lift + h / 2.0 + 1e-3);
    let _ = writeln!(x, "{indent}  <freejoint name=\"root\"/>");
    let _ = writeln!(x, "{indent}  <geom name=\"link0\"/>");
    for (j, joint) in body.joints.iter().enumerate() {
        indent.push_str("  ");
        let [ax, ay, az] = joint.axis;
        let _ = writeln!(x, "{indent}<body name=\"link{}\" pos=\"{} 0 0\"{buoyancy}>", j + 1, -l);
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

/// The terrain's geoms in the world body (see the module docs); `link_mu`
/// is the links' friction.
fn terrain_geoms(terrain: &Terrain, link_mu: f64) -> String {
    let mut x = String::new();
    let contact = |own: Option<f64>| {
        let own = own.or(terrain.friction);
        let mu = own.map_or(link_mu, |f| f.min(link_mu));
        format!("friction=\"{mu} 0.005 0.0001\" priority=\"1\" user=\"{}\"", own.unwrap_or(-1.0))
    };
    let friction = contact(None);
    let plane = |x: &mut String, zaxis: Option<[f64; 3]>| {
        let tilt = zaxis.map_or(String::new(), |[a, b, c]| format!(" zaxis=\"{a} {b} {c}\""));
        let _ = writeln!(x, "    <geom name=\"ground\" type=\"plane\" size=\"50 50 0.1\"{tilt} {friction}/>");
    };
    let standing_box = |x: &mut String,
                        name: String,
                        [cx, cy]: [f64; 2],
                        [l, w, h]: [f64; 3],
                        yaw: f64,
                        own| {
        let _ = writeln!(
            x,
            "    <geom name=\"{name}\" type=\"box\" pos=\"{cx} {cy} {}\" size=\"{} {} {}\" euler=\"0 0 {yaw}\" {}/>",
            h / 2.0,
            l / 2.0,
            w / 2.0,
            h / 2.0,
            contact(own)
        );
    };
    match &terrain.surface {
        Surface::Flat => plane(&mut x, None),
        Surface::Slope { angle, direction } => {
            let (sa, ca) = angle.sin_cos();
            let (sd, cd) = direction.sin_cos();
            plane(&mut x, Some([-sa * cd, -sa * sd, ca]));
        }
        steps @ Surface::Steps { .. } => {
            plane(&mut x, None);
            for (k, (centre, size, yaw)) in steps.step_boxes().into_iter().enumerate() {
                standing_box(&mut x, format!("step{k}"), centre, size, yaw, None);
            }
        }
        Surface::Heightfield(field) => {
            let (low, _) = field.range();
            let [x0, y0, x1, y1] = field.extent();
            let _ = writeln!(
                x,
                "    <geom name=\"ground\" type=\"hfield\" hfield=\"terrain\" pos=\"{} {} {low}\" {friction}/>",
                (x0 + x1) / 2.0,
                (y0 + y1) / 2.0
            );
        }
    }
    for (i, o) in terrain.obstacles.iter().enumerate() {
        match *o {
            Obstacle::Box { center, size, yaw, friction } => {
                standing_box(&mut x, format!("obstacle{i}"), center, size, yaw, friction)
            }
            Obstacle::Cylinder { center: [cx, cy], radius, height, friction } => {
                let _ = writeln!(
                    x,
                    "    <geom name=\"obstacle{i}\" type=\"cylinder\" pos=\"{cx} {cy} {}\" size=\"{radius} {}\" {}/>",
                    height / 2.0,
                    height / 2.0,
                    contact(friction)
                );
            }
        }
    }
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
