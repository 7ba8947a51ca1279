//! Embedding serpens in other `bevy_ecs` apps: the plugin group on
//! `FixedUpdate` against the CLI's stepping loop, spawning from a system,
//! the messages, run-time changes by name, despawning a robot, and every
//! example run as a user runs it.

use std::path::{Path, PathBuf};
use std::process::Command;

use bevy_app::{App, FixedUpdate};
use bevy_ecs::system::RunSystemOnce;
use serpens::physics::{Joint, Link, LinkPose, Physics, PhysicsFault, RobotJoints, RobotLinks};
use serpens::prelude::*;
use serpens::telemetry::TelemetryPlugin;

mod common;

fn preset(name: &str) -> Scene {
    serpens::scene::presets::find(name).unwrap().scene().unwrap()
}

/// Every link's pose and every joint's state of `robot`, as bits.
fn body_bits(world: &World, robot: Entity) -> Vec<u64> {
    let links = world.get::<RobotLinks>(robot).unwrap().entities();
    let joints = world.get::<RobotJoints>(robot).unwrap().entities();
    let poses = links.iter().flat_map(|&l| {
        let p = world.get::<LinkPose>(l).unwrap();
        p.translation.into_iter().chain(p.rotation).chain(p.linear_velocity)
    });
    let states = joints.iter().flat_map(|&j| {
        let s = world.get::<JointState>(j).unwrap();
        [s.angle, s.velocity, s.torque, s.target]
    });
    poses.chain(states).map(f64::to_bits).collect()
}

/// An app with the plugin group (no viewer) stepping in `schedule`.
fn app_for(scene: &Scene, fixed: bool) -> App {
    let mut app = App::new();
    let plugins = SerpensPlugins::for_scene(scene);
    let plugins = if fixed { plugins.in_schedule(FixedUpdate) } else { plugins };
    app.add_plugins(plugins.build().disable::<TelemetryPlugin>());
    app
}

#[test]
fn the_plugin_group_on_fixed_update_is_bit_identical_to_the_cli_loop() {
    // Feedback included: the heading controller spawns transitions at run time.
    let scene = preset("sidewinding_heading_hold");
    let steps = 4 * 240;
    let mut sim = Simulation::new(&scene).unwrap();
    for _ in 0..steps {
        sim.step().unwrap();
    }
    let mut app = app_for(&scene, true);
    let spawned = spawn_scene(app.world_mut(), &scene).unwrap();
    for _ in 0..steps {
        // What bevy_time's fixed loop does once per timestep.
        app.world_mut().run_schedule(FixedUpdate);
        app.world_mut().clear_trackers();
    }
    let robot = spawned.robots[0].robot.unwrap();
    assert_eq!(app.world().resource::<SimClock>().steps(), steps);
    assert_eq!(body_bits(app.world(), robot), body_bits(sim.world(), sim.robot().unwrap()));
    let metrics = |w: &World, r: Entity| w.get::<RobotMetrics>(r).unwrap().com.map(f64::to_bits);
    assert_eq!(metrics(app.world(), robot), metrics(sim.world(), sim.robot().unwrap()));
}

#[test]
fn a_scene_spawned_from_a_system_runs_as_one_spawned_on_the_world() {
    let scene = preset("two_snakes");
    let mut on_world = app_for(&scene, false);
    let direct = spawn_scene(on_world.world_mut(), &scene).unwrap();
    let mut from_system = app_for(&scene, false);
    let queued = scene.clone();
    let commanded = from_system
        .world_mut()
        .run_system_once(move |mut commands: Commands| commands.spawn_scene(queued.clone()))
        .unwrap();
    assert_eq!(commanded.robots.len(), 2);
    assert_eq!(commanded.robots[1].name, direct.robots[1].name);
    for _ in 0..480 {
        on_world.update();
        from_system.update();
    }
    for (a, b) in direct.robots.iter().zip(&commanded.robots) {
        assert_eq!(
            body_bits(on_world.world(), a.robot.unwrap()),
            body_bits(from_system.world(), b.robot.unwrap())
        );
    }
}

#[test]
fn a_cpg_fault_is_announced_once_and_ends_the_app() {
    let spec = NetworkBuilder::new("stiff").unit(UnitBuilder::new("u", 3).weight(1e6)).build().unwrap();
    let mut app = App::new();
    app.add_plugins(SerpensPlugins::new(0.01).build().disable::<TelemetryPlugin>());
    spawn_network(app.world_mut(), &spec).unwrap();
    app.update();
    app.update();
    let faults: Vec<CpgFaulted> = app.world_mut().resource_mut::<Messages<CpgFaulted>>().drain().collect();
    assert_eq!(faults.len(), 1, "announced once, not every step");
    assert!(matches!(faults[0].0.kind, CpgErrorKind::StepTooLarge { .. }), "{:?}", faults[0]);
    assert_eq!(app.should_exit(), Some(bevy_app::AppExit::from_code(1)));
}

#[test]
fn a_physics_fault_is_announced_with_its_robot_and_link() {
    let scene = preset("sidewinding");
    let mut app = app_for(&scene, false);
    let robot = spawn_scene(app.world_mut(), &scene).unwrap().robots[0].robot.unwrap();
    app.update();
    common::fling(app.world_mut(), robot, 4, 500.0);
    app.update();
    app.update();
    let faults: Vec<PhysicsFaulted> =
        app.world_mut().resource_mut::<Messages<PhysicsFaulted>>().drain().collect();
    assert_eq!(faults.len(), 1);
    assert_eq!(faults[0].0.robot, robot);
    assert!(faults[0].0.to_string().contains("exploded"), "{}", faults[0].0);
    assert!(app.should_exit().is_some_and(|e| e.is_error()));
}

#[test]
fn transitions_announce_their_start_and_their_end() {
    // A unit's frequency moves its RGL neuron and each of its 4 PGL neurons.
    let transition = Transition { shape: TransitionShape::Smootherstep, start: 0.5, duration: 1.0, to: 0.8 };
    let spec = NetworkBuilder::new("snake")
        .unit(UnitBuilder::new("yaw", 4).frequency(0.5))
        .unit_transition("yaw", UnitParameter::Frequency, transition)
        .build()
        .unwrap();
    let dt = 1.0 / 240.0;
    let mut sim = Simulation::from_network(&spec, dt).unwrap();
    let (mut started, mut ended) = (Vec::new(), Vec::new());
    for _ in 0..480 {
        sim.step().unwrap();
        let world = sim.world();
        started
            .extend(world.resource::<Messages<TransitionStarted>>().iter_current_update_messages().copied());
        ended.extend(world.resource::<Messages<TransitionEnded>>().iter_current_update_messages().copied());
    }
    assert_eq!(started.len(), 5);
    assert_eq!(ended.len(), 5);
    // The step that reaches past 0.5 s moves them; the first from 1.5 s on finds them over.
    assert!(started.iter().all(|m| (m.time - 0.5).abs() <= dt && m.to == 0.8), "{started:?}");
    assert!(ended.iter().all(|m| (m.time - 1.5).abs() <= dt), "{ended:?}");
    let targets: Vec<Entity> = started.iter().map(|m| m.target).collect();
    assert!(ended.iter().all(|m| targets.contains(&m.target)));
}

#[test]
fn a_change_by_name_at_run_time_is_the_transition_the_spec_declares() {
    let unit = |b: NetworkBuilder| {
        b.unit(UnitBuilder::new("pitch", 3).amplitude(0.3).lag(1.0))
            .unit(UnitBuilder::new("yaw", 3).amplitude(0.6).lag(1.0))
            .rhythm_coupling("pitch", "yaw", 80.0, 0.8)
    };
    // A smootherstep acts from its start (a sigmoid's tail acts before it,
    // so a change issued later cannot have acted then).
    let transition = Transition { shape: TransitionShape::Smootherstep, start: 3.0, duration: 2.0, to: 0.6 };
    let declared = unit(NetworkBuilder::new("snake"))
        .unit_transition("yaw", UnitParameter::Frequency, transition)
        .build()
        .unwrap();
    let plain = unit(NetworkBuilder::new("snake")).build().unwrap();
    let phases = |sim: &mut Simulation| -> Vec<u64> {
        let s = sim.snapshot();
        s.units
            .iter()
            .flat_map(|u| std::iter::once(u.rhythm_phase).chain(u.pattern_phases.clone()))
            .map(f64::to_bits)
            .collect()
    };
    let mut reference = Simulation::from_network(&declared, 1.0 / 240.0).unwrap();
    reference.run(8.0).unwrap();
    let frequency = NamedParameter::Unit("yaw".into(), UnitParameter::Frequency);
    for start in [Start::At(3.0), Start::In(2.0)] {
        let mut sim = Simulation::from_network(&plain, 1.0 / 240.0).unwrap();
        sim.run(1.0).unwrap();
        let root = sim.network(0);
        let change = ChangeParameter::new(frequency.clone(), 0.6, 2.0)
            .shape(TransitionShape::Smootherstep)
            .start(start);
        assert_eq!(change.apply_to(sim.world_mut(), root).unwrap().len(), 1 + 3);
        sim.run(7.0).unwrap();
        assert_eq!(phases(&mut sim), phases(&mut reference), "{start:?}");
    }
    // A name the network does not have says which.
    let mut sim = Simulation::from_network(&plain, 1.0 / 240.0).unwrap();
    let root = sim.network(0);
    let tail = NamedParameter::Unit("tail".into(), UnitParameter::Frequency);
    let err = ChangeParameter::new(tail, 0.6, 2.0).apply_to(sim.world_mut(), root).unwrap_err();
    assert_eq!(err.to_string(), "network `snake`: unknown unit `tail`");
    let joint = NamedParameter::Joint("yaw".into(), 7, JointParameter::Amplitude);
    let err = ChangeParameter::new(joint, 0.6, 2.0).apply_to(sim.world_mut(), root).unwrap_err();
    assert_eq!(err.to_string(), "network `snake`: unit `yaw` has no joint 7");
}

#[test]
fn a_joint_is_found_by_its_unit_name_and_index_from_a_system() {
    let scene = preset("sidewinding");
    let mut app = app_for(&scene, false);
    let network = spawn_scene(app.world_mut(), &scene).unwrap().robots[0].network;
    for _ in 0..240 {
        app.update();
    }
    let (command, state) = app
        .world_mut()
        .run_system_once(move |lookup: JointLookup| {
            (lookup.command(network, "yaw", 3).unwrap(), lookup.state(network, "yaw", 3).unwrap())
        })
        .unwrap();
    let world = app.world();
    let motoneuron = world.get::<NetworkLayout>(network).unwrap().motoneuron("yaw", 3).unwrap();
    assert_eq!(command, *world.get::<MotorCommand>(motoneuron).unwrap());
    assert_eq!(state.target, command.position, "the motor tracked this step's command");
    assert!(world.get::<Joint>(serpens::physics::joint_of(world, network, "yaw", 3).unwrap()).is_some());
}

#[test]
fn despawning_a_robot_despawns_its_links_joints_and_network_and_its_rapier_bodies() {
    let scene = preset("two_snakes");
    let mut app = app_for(&scene, false);
    let spawned = spawn_scene(app.world_mut(), &scene).unwrap();
    for _ in 0..24 {
        app.update();
    }
    let (gone, kept) = (&spawned.robots[0], &spawned.robots[1]);
    let robot = gone.robot.unwrap();
    let world = app.world_mut();
    let links = world.get::<RobotLinks>(robot).unwrap().entities().to_vec();
    let joints = world.get::<RobotJoints>(robot).unwrap().entities().to_vec();
    let bodies_before = world.resource::<Physics>().world.bodies.len();
    let members = world.get::<NetworkMembers>(gone.network).unwrap().entities().to_vec();
    world.despawn(robot);
    for entity in links.iter().chain(&joints).chain(&members).chain([&gone.network]) {
        assert!(world.get_entity(*entity).is_err(), "{entity} outlived its robot");
    }
    assert_eq!(world.resource::<Physics>().world.bodies.len(), bodies_before - links.len());
    assert!(
        world.query::<&Link>().iter(world).all(|l| world
            .resource::<Physics>()
            .world
            .bodies
            .get(l.body)
            .is_some())
    );
    // The other robot goes on.
    for _ in 0..24 {
        app.update();
    }
    assert!(app.world().resource::<PhysicsFault>().0.is_none());
    assert!(app.world().resource::<CpgFault>().0.is_none());
    assert!(app.world().get::<RobotMetrics>(kept.robot.unwrap()).is_some());
}

#[test]
#[should_panic(expected = "PhysicsPlugin needs the step added before it: CpgPlugin (or SimSchedulePlugin")]
fn a_plugin_without_the_step_says_what_is_missing() {
    App::new().add_plugins(PhysicsPlugin);
}

// ---------------------------------------------------------------------------
// The examples, run as built by `cargo test`.
// ---------------------------------------------------------------------------

/// An example's binary, built beside the test binaries.
fn example(name: &str) -> PathBuf {
    let deps = std::env::current_exe().unwrap().parent().unwrap().to_path_buf();
    let path = deps.parent().unwrap().join("examples").join(name);
    assert!(path.exists(), "{} is built by `cargo test`", path.display());
    path
}

fn run_example(name: &str, args: &[&str]) -> String {
    let out =
        Command::new(example(name)).args(args).current_dir(env!("CARGO_MANIFEST_DIR")).output().unwrap();
    assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn the_app_example_ends_where_serpens_run_ends() {
    let out = run_example("app", &["scenes/sidewinding.ron", "--duration", "3"]);
    let com: Vec<f64> =
        out.trim().strip_prefix("com ").unwrap().split(' ').map(|v| v.parse().unwrap()).collect();
    let scene =
        serpens::scene::Scene::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/sidewinding.ron"))
            .unwrap();
    let mut sim = Simulation::new(&scene).unwrap();
    sim.run(3.0).unwrap();
    let expected = sim.world().get::<RobotMetrics>(sim.robot().unwrap()).unwrap().com;
    assert_eq!(com.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), expected.map(f64::to_bits), "{out}");
    // And as the CLI's CSV shows it.
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("run.csv");
    let cli = Command::new(env!("CARGO_BIN_EXE_serpens"))
        .args(["run", "scenes/sidewinding.ron", "--duration", "3", "--no-rrd", "--quiet", "--csv"])
        .arg(&csv)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(cli.status.success());
    let text = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let last: Vec<f64> = text.lines().last().unwrap().split(',').map(|v| v.parse().unwrap()).collect();
    let x = header.iter().position(|c| *c == "com.x").unwrap();
    assert_eq!(last[x..x + 3].iter().map(|v| v.to_bits()).collect::<Vec<_>>(), expected.map(f64::to_bits));
}

#[test]
fn the_app_example_refuses_bad_arguments_with_exit_2() {
    let out = Command::new(example("app")).args(["no_such_scene"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).starts_with("error: "));
    let out = Command::new(example("app")).args(["sidewinding", "--duration", "-1"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--duration -1: must be > 0 s"));
}

#[test]
fn the_bare_world_example_tracks_every_joint() {
    let out = run_example("bare_world", &[]);
    let errors: Vec<f64> = out
        .lines()
        .filter(|l| l.starts_with("  "))
        .map(|l| l.split_whitespace().nth(1).unwrap().parse().unwrap())
        .collect();
    assert_eq!(errors.len(), 11, "{out}");
    assert!(errors.iter().all(|e| *e < 0.3), "{out}");
    assert!(out.contains("speed "), "{out}");
}

#[test]
fn the_custom_actuator_example_lags_as_a_first_order_servo() {
    let out = run_example("custom_actuator", &[]);
    let yaw = out.lines().find(|l| l.contains("yaw joints:")).unwrap();
    let lags: Vec<f64> =
        yaw.split(':').nth(1).unwrap().split_whitespace().map(|v| v.parse().unwrap()).collect();
    // 0.6 rad at 0.3 Hz through T = 50 ms: |u − q| peaks near 0.6·sin(atan(2π·0.3·0.05)) = 0.056.
    assert!(lags.iter().all(|l| (l - 0.056).abs() < 0.01), "{out}");
}

#[test]
fn the_runtime_change_example_speeds_the_snake_up() {
    let out = run_example("runtime_change", &[]);
    assert!(out.contains("t = 8.000 s: transitions start (to 0.6 Hz)"), "{out}");
    assert!(out.contains("all 14 transitions are over"), "{out}");
    let speed = |label: &str| -> f64 {
        let line = out.lines().find(|l| l.contains(label)).unwrap();
        line.split(": ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap()
    };
    assert!(speed("12–16 s") > 1.5 * speed("4–8 s"), "{out}");
}

/// The lines between `ANCHOR: name` and `ANCHOR_END: name` of `text`,
/// without their common indentation.
fn anchored(text: &str, name: &str) -> String {
    let start = text.find(&format!("ANCHOR: {name}\n")).unwrap_or_else(|| panic!("no ANCHOR: {name}"));
    let body = &text[text[start..].find('\n').unwrap() + start + 1..];
    let end = body.find(&format!("ANCHOR_END: {name}")).unwrap();
    let lines: Vec<&str> = body[..body[..end].rfind('\n').unwrap() + 1].lines().collect();
    let indent = lines.iter().filter(|l| !l.trim().is_empty()).map(|l| l.len() - l.trim_start().len()).min();
    lines.iter().map(|l| format!("{}\n", l.get(indent.unwrap_or(0)..).unwrap_or(""))).collect()
}

#[test]
fn the_readmes_embedding_lines_are_the_dependent_crates_that_ci_builds() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let read = |p: &str| std::fs::read_to_string(root.join(p)).unwrap();
    let (readme, cargo, main) =
        (read("README.md"), read("examples/dependent/Cargo.toml"), read("examples/dependent/src/main.rs"));
    for (file, text, name, fence) in [
        ("Cargo.toml", &cargo, "cargo", "```toml\n"),
        ("src/main.rs", &main, "app", "```rust\n"),
        ("src/main.rs", &main, "bare_world", "```rust\n"),
    ] {
        let block = format!("{fence}{}```\n", anchored(text, name));
        assert!(
            readme.contains(&block),
            "README.md lacks examples/dependent/{file}'s `{name}` lines verbatim:\n{block}"
        );
    }
    // Outside the workspace: its own root, not a member of this one.
    assert!(cargo.contains("\n[workspace]\n"));
}

/// A second scene in a world: at a placement of its own (not on top of the
/// first robot, which is refused), on the same terrain (another terrain
/// under robots already there is refused, not silently swapped).
#[test]
fn a_second_scene_is_placed_beside_the_first_and_never_swaps_the_terrain() {
    let scene = preset("sidewinding");
    let mut world = World::new();
    let mut schedule = Schedule::default();
    CpgPlugin::new(scene.simulation().dt).add_to(&mut world, &mut schedule);
    PhysicsPlugin.add_to(&mut world, &mut schedule);
    let first = spawn_scene(&mut world, &scene).unwrap();
    let entities = world.entities().len();
    let refused = spawn_scene(&mut world, &scene).unwrap_err();
    assert!(matches!(refused, SpawnError::Overlap { .. }), "{refused}");
    assert!(refused.to_string().contains("would start inside a robot already in the world"), "{refused}");
    assert_eq!(world.entities().len(), entities, "nothing of the refused scene stays");
    let beside = Placement { origin: [0.0, 1.0], heading: std::f64::consts::FRAC_PI_2 };
    let second = spawn_scene_at(&mut world, &scene, beside).unwrap();
    let head =
        |spawned: &SceneEntities| head_pose(&world, spawned.robots[0].robot.unwrap()).unwrap().translation;
    assert!(head(&first)[1].abs() < 1e-6 && (head(&second)[1] - 1.0).abs() < 1e-6);
    let slope = preset("terrain_slope");
    let far = Placement { origin: [5.0, 5.0], heading: 0.0 };
    assert_eq!(spawn_scene_at(&mut world, &slope, far).unwrap_err(), SpawnError::TerrainConflict);
    assert_eq!(world.resource::<Physics>().terrain(), scene.terrain(), "the first scene's ground stays");
}

/// `FixedUpdate` with bevy_app alone never runs (it needs bevy_time's
/// `TimePlugin`): the app says so once after `NEVER_STEPPED_AFTER` updates,
/// instead of staying silent; in `Update` it steps and says nothing.
#[test]
fn a_schedule_that_never_runs_is_reported() {
    let scene = preset("sidewinding");
    let said = |fixed: bool| {
        let mut app = app_for(&scene, fixed);
        spawn_scene(app.world_mut(), &scene).unwrap();
        let mut messages = Vec::new();
        for _ in 0..serpens::NEVER_STEPPED_AFTER + 10 {
            app.update();
            let mut reader = app.world_mut().resource_mut::<Messages<NeverStepped>>();
            messages.extend(reader.drain());
        }
        (messages, app.world().resource::<SimClock>().steps())
    };
    let (messages, steps) = said(true);
    assert_eq!((messages, steps), (vec![NeverStepped(serpens::NEVER_STEPPED_AFTER)], 0));
    let (messages, steps) = said(false);
    assert_eq!((messages.len(), steps), (0, u64::from(serpens::NEVER_STEPPED_AFTER) + 10));
}

/// Coupled units lock to a common frequency: a change of one unit's alone
/// pulls the pair only part of the way, while `ChangeEveryUnit` reaches the
/// frequency it sets.
#[test]
fn a_frequency_change_of_every_unit_reaches_its_target_where_one_units_does_not() {
    let spec = preset("sidewinding").network().clone();
    let rates = |every: bool| {
        let mut world = World::new();
        let mut schedule = Schedule::default();
        CpgPlugin::new(1.0 / 240.0).add_to(&mut world, &mut schedule);
        let root = spawn_network(&mut world, &spec).unwrap();
        if every {
            ChangeEveryUnit::new(UnitParameter::Frequency, 0.6, 1.0).apply_to(&mut world, root).unwrap();
        } else {
            let yaw = NamedParameter::Unit("yaw".into(), UnitParameter::Frequency);
            ChangeParameter::new(yaw, 0.6, 1.0).apply_to(&mut world, root).unwrap();
        }
        let phases = |world: &mut World| -> Vec<f64> {
            NetworkSnapshot::read(world, root).unwrap().units.iter().map(|u| u.rhythm_phase).collect()
        };
        for _ in 0..(8 * 240) {
            schedule.run(&mut world);
        }
        let before = phases(&mut world);
        for _ in 0..(2 * 240) {
            schedule.run(&mut world);
        }
        let after = phases(&mut world);
        after.iter().zip(&before).map(|(a, b)| (a - b) / (2.0 * std::f64::consts::TAU)).collect::<Vec<f64>>()
    };
    for rate in rates(true) {
        assert!((rate - 0.6).abs() < 1e-3, "every unit changed: {rate} Hz, not 0.6");
    }
    for rate in rates(false) {
        assert!((0.35..0.55).contains(&rate), "one unit changed: the pair locks in between, {rate} Hz");
    }
}
