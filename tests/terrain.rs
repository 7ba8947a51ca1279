//! Terrain: the physics of a slope and of a heightfield, scenes on terrain,
//! and bad terrain input.

use serpens::model::terrain::{Heightfield, Obstacle, Surface, Terrain};
use serpens::physics::Physics;
use serpens::physics::rapier::prelude::*;
use serpens::scene::Scene;

/// A world of `terrain` stepping at 240 Hz.
fn world(terrain: Terrain) -> Physics {
    let mut physics = Physics::new(1.0 / 240.0);
    physics.set_terrain(terrain);
    physics
}

/// How far a 10 cm box with friction `mu` slides down a slope of `angle` in 1 s.
fn slide(angle: f64, mu: f64) -> f32 {
    let mut p = world(Terrain { surface: Surface::Slope { angle, direction: 0.0 }, ..Default::default() });
    let (sin, cos) = (angle as f32).sin_cos();
    // Resting on the slope at x = 0: its centre 5 cm along the normal, turned with the slope.
    let body = p.world.bodies.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(-0.05 * sin, 0.0, 0.05 * cos + 1e-4))
            .rotation(Vector::new(0.0, -(angle as f32), 0.0)),
    );
    let collider = ColliderBuilder::cuboid(0.05, 0.05, 0.05).friction(mu as f32).mass(1.0).build();
    p.world.colliders.insert_with_parent(collider, body, &mut p.world.bodies);
    let start = p.world.bodies[body].translation().x;
    for _ in 0..240 {
        p.world.step();
    }
    start - p.world.bodies[body].translation().x
}

#[test]
fn a_box_rests_on_a_slope_below_its_friction_angle_and_slides_above_it() {
    // μ = 0.5: the friction angle is atan 0.5 = 0.4636 rad.
    let below = slide(0.40, 0.5);
    let above = slide(0.55, 0.5);
    assert!(below.abs() < 0.005, "below the friction angle it moved {below} m");
    // Sliding: a = g (sin a − μ cos a) = 0.99 m/s², 0.5 m in 1 s.
    assert!(above > 0.3, "above the friction angle it slid only {above} m");
}

/// How far a 10 cm box (friction 1) launched at 1 m/s along +x slides in
/// 1 s across a 5 cm high platform obstacle of `platform` friction, on
/// ground of `ground` friction.
fn slide_on_platform(platform: Option<f64>, ground: Option<f64>) -> f32 {
    let platform = Obstacle::Box { center: [1.0, 0.0], size: [3.0, 1.0, 0.05], yaw: 0.0, friction: platform };
    let mut p = world(Terrain { obstacles: vec![platform], friction: ground, ..Default::default() });
    let body = p.world.bodies.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(0.0, 0.0, 0.1 + 1e-4))
            .linvel(Vector::new(1.0, 0.0, 0.0)),
    );
    let collider = ColliderBuilder::cuboid(0.05, 0.05, 0.05).friction(1.0).mass(1.0).build();
    p.world.colliders.insert_with_parent(collider, body, &mut p.world.bodies);
    for _ in 0..240 {
        p.world.step();
    }
    p.world.bodies[body].translation().x
}

#[test]
fn an_obstacle_has_its_own_friction_or_else_the_grounds() {
    // μ = 0.5 stops 1 m/s within v²/(2 μ g) = 10.2 cm; frictionless, it glides 1 m.
    let own = slide_on_platform(Some(0.5), Some(0.0));
    let inherited = slide_on_platform(None, Some(0.5));
    let frictionless = slide_on_platform(Some(0.0), Some(0.5));
    assert!((own - 0.102).abs() < 0.02, "μ 0.5 of its own: {own} m");
    assert_eq!(own, inherited, "without one, the ground's friction");
    assert!((frictionless - 1.0).abs() < 0.02, "frictionless: {frictionless} m");
}

#[test]
fn a_heightfield_holds_the_heights_it_encodes() {
    let heights = vec![
        0.00, 0.02, 0.04, 0.06, //
        0.10, 0.12, 0.14, 0.16, //
        0.20, 0.22, 0.24, 0.26,
    ];
    let field = Heightfield { rows: 3, columns: 4, cell: 0.5, origin: [-0.75, -0.5], heights };
    let mut p = world(Terrain { surface: Surface::Heightfield(field.clone()), ..Default::default() });
    // A small ball dropped onto each grid point rests at its height (+ its radius).
    let mut balls = Vec::new();
    for r in 0..field.rows {
        for c in 0..field.columns {
            let (x, y) = (field.origin[0] + c as f64 * field.cell, field.origin[1] + r as f64 * field.cell);
            // Inside the grid: the edges' points sit on the border.
            let (x, y) = (x.clamp(-0.74, 0.74), y.clamp(-0.49, 0.49));
            let body = p.world.bodies.insert(
                RigidBodyBuilder::dynamic().translation(Vector::new(x as f32, y as f32, 0.4)).locked_axes(
                    LockedAxes::TRANSLATION_LOCKED_X
                        | LockedAxes::TRANSLATION_LOCKED_Y
                        | LockedAxes::ROTATION_LOCKED,
                ),
            );
            let ball = ColliderBuilder::ball(0.005).build();
            p.world.colliders.insert_with_parent(ball, body, &mut p.world.bodies);
            balls.push((body, field.clone(), x, y));
        }
    }
    for _ in 0..480 {
        p.world.step();
    }
    let surface = Surface::Heightfield(field);
    for (body, _, x, y) in balls {
        let z = p.world.bodies[body].translation().z as f64 - 0.005;
        let expected = surface.height_at(x, y);
        assert!(
            (z - expected).abs() < 0.003,
            "at ({x}, {y}): the ground is at {z} m, the grid says {expected} m"
        );
    }
}

fn scene_text(ground: &str) -> String {
    format!(
        r#"(
    simulation: (duration: 6.0),
    units: [
        (name: "pitch", axis: Pitch, joints: 6, amplitude: 0.3, lag: 1.0471975511965976),
        (name: "yaw", axis: Yaw, joints: 6, amplitude: 0.6, lag: 1.0471975511965976),
    ],
    couplings: [(between: ("pitch", "yaw"), phase_bias: 0.7853981633974483)],
    ground: {ground},
)"#
    )
}

#[test]
fn a_snake_placed_on_a_platform_starts_on_top_of_it_and_sidewinds_off_it() {
    // A 5 cm box under the whole body (it extends from the head at x = 0 back to −0.91 m).
    let ground = "(obstacles: [Box(center: (-0.45, 0.0), size: (1.2, 0.6, 0.05))])";
    let scene = Scene::parse(&scene_text(ground), "platform.ron").unwrap_or_else(|e| panic!("{e}"));
    let mut sim = serpens::sim::Simulation::new(&scene).unwrap();
    let com_z = |sim: &serpens::sim::Simulation| sim.metrics(scene.body().length(), 0.3).unwrap().com[2];
    sim.step().unwrap();
    // Links 5 cm high rest on the platform's top: their centres 2.5 cm above it.
    let start = com_z(&sim);
    assert!((start - 0.076).abs() < 0.002, "the body starts at z = {start} m");
    for _ in 0..(0.5 / scene.simulation().dt) as usize {
        sim.step().unwrap();
    }
    let resting = com_z(&sim);
    assert!((resting - 0.075).abs() < 0.003, "after 0.5 s the body is at z = {resting} m");
    // Sidewinding along +y takes it off the 30 cm half-width within 6 s, down
    // to the ground: its lifted waves keep the COM ≈ 5.4 cm up on flat
    // ground, ≈ 10 cm on the platform.
    for _ in 0..(5.5 / scene.simulation().dt) as usize {
        sim.step().unwrap();
    }
    let m = sim.metrics(scene.body().length(), 0.3).unwrap();
    assert!(m.com[1].abs() > 0.35 && m.com[2] < 0.075, "COM at {:?}", m.com);
}

#[test]
fn a_snake_sidewinds_on_every_kind_of_ground() {
    for ground in [
        "(surface: Slope(angle: 0.05, direction: 1.5707963267948966))",
        "(surface: Steps(height: 0.01, depth: 0.4, count: 3, start: 0.3, direction: 1.5707963267948966))",
        "(surface: Rough(seed: 3, amplitude: 0.01, wavelength: 0.4, size: (4.0, 4.0)))",
        "(obstacles: [Pegs(origin: (-1.0, 0.4), rows: 2, columns: 6, spacing: 0.3, radius: 0.02, height: 0.08)], friction: 0.8)",
    ] {
        let scene = Scene::parse(&scene_text(ground), "terrain.ron").unwrap_or_else(|e| panic!("{e}"));
        let mut sim = serpens::sim::Simulation::new(&scene).unwrap();
        for _ in 0..(6.0 / scene.simulation().dt) as usize {
            sim.step().unwrap_or_else(|e| panic!("{ground}: {e}"));
        }
        let m = sim.metrics(scene.body().length(), 0.3).unwrap();
        assert!(m.speed > 0.02, "{ground}: {} m/s", m.speed);
    }
}

#[test]
fn bad_terrain_is_refused_with_its_field_path() {
    let dir = tempfile::tempdir().unwrap();
    let load = |ground: &str, files: &[(&str, &str)]| {
        for (name, text) in files {
            std::fs::write(dir.path().join(name), text).unwrap();
        }
        let path = dir.path().join("t.ron");
        std::fs::write(&path, scene_text(ground)).unwrap();
        Scene::load(&path).map(|_| ()).unwrap_err().to_string()
    };
    let e = load("(surface: Slope(angle: 1.4))", &[]);
    assert!(e.contains("ground.surface.angle: must be 0 … 1.2 rad, got 1.4"), "{e}");
    let e = load(
        "(surface: Rough(seed: 1, amplitude: 0.01, wavelength: 0.5, size: (1000.0, 1000.0), cell: 0.01))",
        &[],
    );
    assert!(e.contains("ground.surface.cell: 1000 × 1000 m at 0.01 m is 10000200001 points"), "{e}");
    let e = load(r#"(surface: Heights(file: "missing.csv", cell: 0.1))"#, &[]);
    assert!(e.contains("ground.surface.file:") && e.contains("missing.csv: cannot read"), "{e}");
    let e = load(r#"(surface: Heights(file: "g.csv", cell: 0.1))"#, &[("g.csv", "0,0,0\n0,NaN,0\n")]);
    assert!(e.contains("g.csv: line 2, column 2: a height must be finite, got NaN"), "{e}");
    // Finite heights that overflow once scaled are refused, never written as `inf`.
    let e = load(
        r#"(surface: Heights(file: "g.csv", cell: 0.1, scale: 1e300))"#,
        &[("g.csv", "0,0,0\n0,1e10,0\n")],
    );
    assert!(
        e.contains("ground.surface.file:") && e.contains("g.csv: row 2, column 2: the height times `scale`"),
        "{e}"
    );
    let e = load(r#"(surface: Heights(file: "g.csv", cell: 0.1))"#, &[("g.csv", "0,0,0\n0,0\n")]);
    assert!(e.contains("line 2 has 2 heights, the first row 3: the grid must be rectangular"), "{e}");
    let e = load(r#"(surface: Heights(file: "g.csv", cell: 0.1))"#, &[("g.csv", "0,0,0\n")]);
    assert!(e.contains("1 × 3 heights; a heightfield needs at least 2 × 2"), "{e}");
    let e =
        load("(obstacles: [Cylinder(center: (0.0, 0.0), radius: 0.02, height: 0.1, friction: -0.3)])", &[]);
    assert!(e.contains("ground.obstacles[0].friction: must be ≥ 0, got -0.3"), "{e}");
    let e = load(
        "(obstacles: [Pegs(origin: (0.0, 0.0), rows: 200, columns: 200, spacing: 0.1, radius: 0.06, height: 0.1)])",
        &[],
    );
    assert!(
        e.contains("ground.obstacles[0].spacing: must exceed the pegs' diameter (0.12 m), got 0.1 m"),
        "{e}"
    );
    assert!(e.contains("ground.obstacles: 40000 obstacles; a ground may have at most 10000"), "{e}");
    // A heights file from a file that holds one.
    let ok = dir.path().join("ok.ron");
    std::fs::write(dir.path().join("ok.csv"), "0,0.01,0\n0.01,0.02,0.01\n0,0.01,0\n").unwrap();
    std::fs::write(&ok, scene_text(r#"(surface: Heights(file: "ok.csv", cell: 0.5, scale: 2.0))"#)).unwrap();
    let scene = Scene::load(&ok).unwrap();
    let Surface::Heightfield(field) = &scene.terrain().surface else { panic!("a heightfield") };
    assert_eq!((field.rows, field.columns, field.at(1, 1)), (3, 3, 0.04));
    assert_eq!(field.extent(), [-0.5, -0.5, 0.5, 0.5]);
}

/// A PNG of `width × height` 16-bit gray `values` (row 0 the image's top), or of `color`.
fn png(width: u32, height: u32, color: png::ColorType, depth: png::BitDepth, data: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, width, height);
    encoder.set_color(color);
    encoder.set_depth(depth);
    encoder.write_header().unwrap().write_image_data(data).unwrap();
    out
}

#[test]
fn a_grayscale_png_gives_the_heights_it_encodes() {
    let dir = tempfile::tempdir().unwrap();
    // 3 × 2 pixels, 16 bits: the top row 0, ½, 1; the bottom row ¼ and 0 twice.
    let values: [u16; 6] = [0, 32768, 65535, 16384, 0, 0];
    let data: Vec<u8> = values.iter().flat_map(|v| v.to_be_bytes()).collect();
    std::fs::write(
        dir.path().join("g.png"),
        png(3, 2, png::ColorType::Grayscale, png::BitDepth::Sixteen, &data),
    )
    .unwrap();
    let path = dir.path().join("t.ron");
    std::fs::write(&path, scene_text(r#"(surface: Heights(file: "g.png", cell: 0.5, scale: 0.1))"#)).unwrap();
    let scene = Scene::load(&path).unwrap();
    let Surface::Heightfield(field) = &scene.terrain().surface else { panic!("a heightfield") };
    assert_eq!((field.rows, field.columns), (2, 3));
    // Row 0 is the lowest y: the image's bottom row.
    assert_eq!(field.at(0, 0), 0.1 * 16384.0 / 65535.0);
    assert_eq!([field.at(1, 0), field.at(1, 2)], [0.0, 0.1]);
    assert!((field.at(1, 1) - 0.05).abs() < 1e-5);
    // The highest point, white, is at the top-right of the image: the +x, +y corner.
    assert_eq!(scene.terrain().surface.height_at(0.5, 0.25), 0.1);

    let write = |name: &str, bytes: &[u8]| std::fs::write(dir.path().join(name), bytes).unwrap();
    let refused = |file: &str| {
        std::fs::write(&path, scene_text(&format!(r#"(surface: Heights(file: "{file}", cell: 0.5))"#)))
            .unwrap();
        Scene::load(&path).map(|_| ()).unwrap_err().to_string()
    };
    write("rgb.png", &png(2, 2, png::ColorType::Rgb, png::BitDepth::Eight, &[0; 12]));
    let e = refused("rgb.png");
    assert!(
        e.contains("ground.surface.file:")
            && e.contains("rgb.png: a heightfield image must be grayscale, this one is Rgb"),
        "{e}"
    );
    write("text.png", b"0,0\n0,0\n");
    let e = refused("text.png");
    assert!(e.contains("text.png: not a readable PNG image"), "{e}");
    write("one.png", &png(1, 3, png::ColorType::Grayscale, png::BitDepth::Eight, &[0; 3]));
    let e = refused("one.png");
    assert!(e.contains("one.png: 3 × 1 heights; a heightfield needs at least 2 × 2"), "{e}");
}

/// Progress along the course, the goal line, cost of transport and slip,
/// checked against the robot's own state at the start of the steady window
/// and at the end (the runs are deterministic, so a run stopped at 2 s is
/// the longer run's first 2 s).
#[test]
fn the_terrain_metrics_follow_their_definitions() {
    let course = "course: (direction: 1.5707963267948966, goal: 0.4),";
    let text = scene_text("(surface: Flat)").replacen("ground:", &format!("{course}\n    ground:"), 1);
    let scene = Scene::parse(&text, "course.ron").unwrap();
    let mut sim = serpens::sim::Simulation::new(&scene).unwrap();
    let metrics = |sim: &serpens::sim::Simulation| {
        sim.world().get::<serpens::physics::RobotMetrics>(sim.robot().unwrap()).unwrap().clone()
    };
    let start = metrics(&sim).com;
    let (mut crossed, mut steady, mut before) = (None, None, 0.0);
    while sim.time() < 6.0 - 1e-9 {
        sim.step().unwrap();
        let m = metrics(&sim);
        if crossed.is_none() && m.com[1] - start[1] >= 0.4 {
            crossed = Some(sim.time());
        }
        // The window starts with the first step at or after 2 s: its COM,
        // and the energy spent before that step.
        if steady.is_none() && sim.time() >= serpens::physics::STEADY_AFTER {
            steady = Some((m.com, before));
        }
        before = m.energy;
    }
    let m = sim.metrics(scene.body().length(), 0.3).unwrap();
    let end = metrics(&sim);
    assert_eq!(m.progress, Some(end.com[1] - start[1]));
    assert!(m.progress.unwrap() > 0.4, "the sidewinder moves along +y: {:?}", m.progress);
    assert_eq!(m.goal_time, crossed);
    assert!(m.progress_speed.is_some_and(|v| (v - m.velocity[1]).abs() < 1e-12));
    // The energy of the steady window over the weight and the displacement.
    let (c0, e0) = steady.unwrap();
    assert!((end.weight - 0.15 * 13.0 * 9.81).abs() < 1e-5, "13 links of 0.15 kg: {} N", end.weight);
    let distance = (end.com[0] - c0[0]).hypot(end.com[1] - c0[1]);
    let expected = (end.energy - e0) / (end.weight * distance);
    assert!(
        (m.cost_of_transport - expected).abs() < 1e-12 * expected,
        "{} vs {expected}",
        m.cost_of_transport
    );
    assert!(m.cost_of_transport > 0.1 && m.cost_of_transport < 10.0, "{}", m.cost_of_transport);
    // Slip: sidewinding places its contacts and lifts them (little slip);
    // lateral undulation on wheel-like friction slides along its whole body.
    assert!(m.slip < 0.35, "sidewinding slip {}", m.slip);
    let undulation =
        Scene::load(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/lateral_undulation.ron"))
            .unwrap();
    let mut sim = serpens::sim::Simulation::new(&undulation).unwrap();
    while sim.time() < 6.0 - 1e-9 {
        sim.step().unwrap();
    }
    let u = sim.metrics(undulation.body().length(), 0.3).unwrap();
    assert!(u.slip > 0.8, "lateral undulation slip {}", u.slip);
    assert!(u.progress.is_none() && u.goal_time.is_none(), "no course, no progress");
}

/// The unactuated robot (its motors holding it straight) on a slope of
/// `angle` falling towards heading `fall` (rad), ground friction `mu`: its
/// centre of mass at 1, 1.5 and 2 s.
fn robot_on_slope(angle: f64, fall: f64, mu: f64) -> [[f64; 3]; 3] {
    robot_on_slope_with(angle, fall, mu, "")
}

/// [`robot_on_slope`] with the scene's `media: [media]`.
fn robot_on_slope_with(angle: f64, fall: f64, mu: f64, media: &str) -> [[f64; 3]; 3] {
    // The plane rises along `direction`, so it falls along `direction + π`.
    let direction = fall + std::f64::consts::PI;
    let text = format!(
        r#"(
    name: "slope",
    simulation: (dt: 0.004166666666666667, duration: 2.0, physics: true),
    units: [
        (name: "pitch", axis: Pitch, joints: 6, amplitude: 0.0),
        (name: "yaw", axis: Yaw, joints: 6, amplitude: 0.0),
    ],
    couplings: [(between: ("pitch", "yaw"), weight: 80.0, phase_bias: 0.7853981633974483)],
    body: (
        order: ["pitch", "yaw", "pitch", "yaw", "pitch", "yaw", "pitch", "yaw", "pitch", "yaw", "pitch", "yaw"],
        link: (length: 0.07, width: 0.05, height: 0.05, mass: 0.15),
        friction: (coefficient: 0.8),
    ),
    ground: (surface: Slope(angle: {angle}, direction: {direction}), friction: {mu}),
    media: [{media}],
)"#
    );
    let scene = Scene::parse(&text, "slope.ron").unwrap();
    let mut sim = serpens::sim::Simulation::new(&scene).unwrap();
    let com = |sim: &serpens::sim::Simulation| {
        sim.world().get::<serpens::physics::RobotMetrics>(sim.robot().unwrap()).unwrap().com
    };
    let mut samples = [[0.0; 3]; 3];
    for (sample, until) in samples.iter_mut().zip([1.0, 1.5, 2.0]) {
        while sim.time() < until - 1e-9 {
            sim.step().unwrap();
        }
        *sample = com(&sim);
    }
    samples
}

#[test]
fn the_robot_slides_down_the_fall_line_as_coulomb_says_at_any_heading() {
    let (angle, mu) = (0.25_f64, 0.15);
    let coulomb = 9.81 * (angle.sin() - mu * angle.cos());
    for degrees in [0.0_f64, 30.0, 45.0, 60.0] {
        let (acceleration, off) = robot_slide(angle, degrees.to_radians(), mu, "");
        assert!(
            (acceleration / coulomb - 1.0).abs() < 0.01,
            "fall line at {degrees}°: {acceleration:.4} m/s², Coulomb {coulomb:.4}"
        );
        assert!(off.abs() < 1.0, "fall line at {degrees}°: it slid {off:.2}° off the fall line");
    }
    // Above the friction angle it holds (μ = 0.3 > tan 0.25 = 0.255).
    let [a, _, c] = robot_on_slope(angle, 45f64.to_radians(), 0.3);
    let moved = ((c[0] - a[0]).powi(2) + (c[1] - a[1]).powi(2)).sqrt();
    assert!(moved < 0.002, "μ above tan θ: it moved {moved} m in 1 s");
}

/// The acceleration of [`robot_on_slope_with`]'s slide (m/s²; from
/// `s(t) = s₀ + v₀t + ½at²` sampled every 0.5 s, along the slope, not its
/// ground projection) and how far off the fall line it went (°).
fn robot_slide(angle: f64, fall: f64, mu: f64, media: &str) -> (f64, f64) {
    let [a, b, c] = robot_on_slope_with(angle, fall, mu, media);
    let d2 = |i: usize| (c[i] - 2.0 * b[i] + a[i]) / 0.25;
    let acceleration = (d2(0).powi(2) + d2(1).powi(2) + d2(2).powi(2)).sqrt();
    let off = (c[1] - a[1]).atan2(c[0] - a[0]) - fall;
    (acceleration, off.sin().atan2(off.cos()).to_degrees())
}

/// A patch of the ground with its own friction: where the robot lies in it,
/// it slides at `g(sin θ − μ cos θ)` of the patch's μ on a slope whose own
/// friction holds it; a patch with two coefficients gives the robot's axis
/// the first and its side the second.
#[test]
fn a_friction_patch_sets_the_slide_of_what_lies_in_it() {
    let (angle, ground) = (0.25_f64, 0.3);
    let patch = |friction: &str| {
        format!("(region: Box(min: (-3.0, -3.0, -3.0), max: (3.0, 3.0, 3.0)), medium: Friction({friction}))")
    };
    let coulomb = |mu: f64| 9.81 * (angle.sin() - mu * angle.cos());
    for degrees in [0.0_f64, 45.0] {
        let (a, off) = robot_slide(angle, degrees.to_radians(), ground, &patch("coefficient: 0.15"));
        assert!(
            (a / coulomb(0.15) - 1.0).abs() < 0.01,
            "at {degrees}°: {a:.4} m/s², Coulomb {:.4}",
            coulomb(0.15)
        );
        assert!(off.abs() < 1.0, "at {degrees}°: {off:.2}° off the fall line");
    }
    // A patch elsewhere leaves the slope's friction: it holds.
    let far =
        "(region: Box(min: (10.0, 10.0, -1.0), max: (11.0, 11.0, 1.0)), medium: Friction(coefficient: 0.0))";
    let (a, _) = robot_slide(angle, 0.0, ground, far);
    assert!(a < 0.01, "a patch elsewhere: {a} m/s²");
    // Along the robot (it heads +x, the fall line is +x) μ 0.15; across it (fall line +y) μ 0.8: it holds.
    let scales = patch("coefficient: 0.15, across: 0.8");
    let (a, _) = robot_slide(angle, 0.0, ground, &scales);
    assert!((a / coulomb(0.15) - 1.0).abs() < 0.01, "along: {a:.4} m/s², Coulomb {:.4}", coulomb(0.15));
    let (a, _) = robot_slide(angle, std::f64::consts::FRAC_PI_2, ground, &scales);
    assert!(a < 0.01, "across: {a} m/s²");
}
