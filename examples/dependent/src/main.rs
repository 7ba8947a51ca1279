//! serpens used from a crate of its own, the README's two embedding
//! examples verbatim (between the ANCHOR comments): a scene in a
//! `bevy_app::App`, and a network built in code on a bare `World`.
//!
//! ```text
//! cargo run --manifest-path examples/dependent/Cargo.toml
//! ```
//!
//! Prints the robot's centre of mass after 10 s and the two rhythm neurons'
//! phase difference, and fails (exit code 1) if the robot did not move or
//! the network did not lock to its phase bias.

use std::process::ExitCode;

use serpens::prelude::*;

fn main() -> ExitCode {
    match (app(), bare_world()) {
        (Ok(com), Ok(lock)) => {
            println!("app: com after 10 s {:.4} {:.4} {:.4} m", com[0], com[1], com[2]);
            println!("bare world: yaw leads pitch by {lock:.4} rad (phase bias π/4 = 0.7854)");
            let moved = com[0].hypot(com[1]) > 0.3;
            let locked = (lock - std::f64::consts::FRAC_PI_4).abs() < 1e-3;
            if moved && locked {
                ExitCode::SUCCESS
            } else {
                eprintln!("error: the robot did not move 0.3 m or the network did not lock");
                ExitCode::FAILURE
            }
        }
        (Err(e), _) | (_, Err(e)) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// A preset scene in an `App`; the first robot's centre of mass after 10 s.
fn app() -> Result<[f64; 3], Box<dyn std::error::Error>> {
    // ANCHOR: app
    use bevy_app::App;
    use serpens::prelude::*;

    let scene = Scene::find("sidewinding")?; // a file, or a preset compiled into serpens (`serpens list`)
    let mut app = App::new();
    // dt and the schedule are set once, here; `.in_schedule(FixedUpdate)` moves every plugin.
    app.add_plugins(SerpensPlugins::for_scene(&scene));
    let spawned = spawn_scene(app.world_mut(), &scene)?; // or `commands.spawn_scene(scene)` in a system
    for _ in 0..2400 {
        app.update(); // one update = one step of dt: 10 s
    }
    let robot = spawned.robots[0].robot.unwrap();
    let com = app.world().get::<RobotMetrics>(robot).unwrap().com;
    // ANCHOR_END: app
    Ok(com)
}

/// A two-unit network on a bare `World`; yaw's rhythm phase minus pitch's.
fn bare_world() -> Result<f64, Box<dyn std::error::Error>> {
    // ANCHOR: bare_world
    use serpens::prelude::*;
    use std::f64::consts::PI;

    let spec = NetworkBuilder::new("snake")
        .unit(UnitBuilder::new("pitch", 6).amplitude(0.3).lag(PI / 3.0))
        .unit(UnitBuilder::new("yaw", 6).amplitude(0.6).lag(PI / 3.0))
        .rhythm_coupling("pitch", "yaw", 80.0, PI / 4.0) // yaw leads pitch by π/4
        .unit_transition(
            "yaw",
            UnitParameter::Amplitude,
            Transition {
                shape: TransitionShape::Sigmoid { steepness: None },
                start: 8.5,
                duration: 3.0,
                to: 0.4,
            },
        ) // 8.5 s after the network is spawned
        .build()?;

    let mut world = World::new();
    let mut schedule = Schedule::default();
    CpgPlugin::new(1.0 / 240.0).add_to(&mut world, &mut schedule);
    let snake = spawn_network(&mut world, &spec)?;
    for _ in 0..2400 {
        schedule.run(&mut world); // 10 s
        world.clear_trackers(); // what bevy_app does after each update
    }
    let state = NetworkSnapshot::read(&mut world, snake).unwrap();
    // ANCHOR_END: bare_world
    Ok(rhythm_lead(&state, "yaw", "pitch"))
}

/// `θ_a − θ_b` of two units' rhythm neurons, wrapped to (−π, π].
fn rhythm_lead(state: &NetworkSnapshot, a: &str, b: &str) -> f64 {
    let phase = |name: &str| state.units.iter().find(|u| u.name == name).map_or(f64::NAN, |u| u.rhythm_phase);
    let d = (phase(a) - phase(b)).rem_euclid(std::f64::consts::TAU);
    if d > std::f64::consts::PI { d - std::f64::consts::TAU } else { d }
}
