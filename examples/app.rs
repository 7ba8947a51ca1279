//! A `bevy_app::App` running a scene with `SerpensPlugins`: the scene's
//! robots spawned from a startup system with one call, one app update per
//! step, and the first robot's centre of mass at the end.
//!
//! ```text
//! cargo run --release --example app -- scenes/sidewinding.ron --duration 10
//! ```
//!
//! Prints `com X Y Z` (metres, world frame): the same numbers, bit for bit,
//! as the end of `serpens run SCENE --duration S`. SCENE is a file or a
//! preset's name (`serpens list`).

use std::path::PathBuf;
use std::process::ExitCode;

use bevy_app::App;
use serpens::prelude::*;
use serpens::scene::presets::{PresetKind, Source};
use serpens::sim::step_count;
use serpens::telemetry::TelemetryPlugin;

/// The robots of the scene, once spawned.
#[derive(Resource)]
struct Spawned(SceneEntities);

fn main() -> ExitCode {
    let (path, duration) = match arguments() {
        Ok(parsed) => parsed,
        Err(message) => {
            eprintln!("error: {message}\nusage: app SCENE [--duration S]");
            return ExitCode::from(2);
        }
    };
    let scene = match Scene::from_source(Source::find(&path, PresetKind::Scene)) {
        Ok(scene) => scene,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let dt = scene.simulation().dt;
    let duration = duration.unwrap_or(scene.simulation().duration);

    let mut app = App::new();
    // The scene's dt for every plugin; no viewer for this example.
    app.add_plugins(SerpensPlugins::for_scene(&scene).build().disable::<TelemetryPlugin>());
    app.add_systems(bevy_app::Startup, move |mut commands: Commands| {
        let spawned = commands.spawn_scene(scene.clone());
        commands.insert_resource(Spawned(spawned));
    });
    for _ in 0..step_count(duration, dt) {
        app.update();
        // A CPG or physics fault ends the app (ExitOnFaultPlugin).
        if let Some(exit) = app.should_exit() {
            return if exit.is_success() { ExitCode::SUCCESS } else { ExitCode::FAILURE };
        }
    }
    let world = app.world();
    let robot = world.resource::<Spawned>().0.robots[0].robot.expect("the plugins include the physics");
    let [x, y, z] = world.get::<RobotMetrics>(robot).expect("a spawned robot").com;
    println!("com {x} {y} {z}");
    ExitCode::SUCCESS
}

/// `SCENE [--duration S]`.
fn arguments() -> Result<(PathBuf, Option<f64>), String> {
    let mut args = std::env::args().skip(1);
    let mut scene = None;
    let mut duration = None;
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--duration" => {
                let value = args.next().ok_or("--duration needs a value in seconds")?;
                let seconds: f64 = value.parse().map_err(|_| format!("--duration {value}: not a number"))?;
                if !(seconds > 0.0 && seconds.is_finite()) {
                    return Err(format!("--duration {value}: must be > 0 s"));
                }
                duration = Some(seconds);
            }
            flag if flag.starts_with("--") => return Err(format!("unknown option {flag}")),
            _ if scene.is_some() => return Err(format!("unexpected argument {arg}")),
            _ => scene = Some(PathBuf::from(arg)),
        }
    }
    Ok((scene.ok_or("a scene (file or preset name) is needed")?, duration))
}
