//! A parameter changed at run time, by name: the sidewinding preset in a
//! `bevy_app::App`, and at t = 8 s a system doubles both units' frequency
//! (0.3 → 0.6 Hz over 2 s, the paper's sigmoid). Every transition's start
//! and end arrives as a message; the COM speed is measured before and after.
//!
//! ```text
//! cargo run --release --example runtime_change
//! ```

use bevy_app::{App, Update};
use serpens::prelude::*;
use serpens::telemetry::TelemetryPlugin;

/// The network of the spawned scene.
#[derive(Resource)]
struct Snake(SceneEntities);

/// At 8 s: both units to 0.6 Hz over 2 s, starting now.
fn speed_up(clock: Res<SimClock>, snake: Res<Snake>, mut commands: Commands, mut done: Local<bool>) {
    if *done || clock.time() < 8.0 {
        return;
    }
    *done = true;
    let network = snake.0.robots[0].network;
    for unit in ["pitch", "yaw"] {
        let frequency = NamedParameter::Unit(unit.into(), UnitParameter::Frequency);
        commands.entity(network).queue(ChangeParameter::new(frequency, 0.6, 2.0).start(Start::Now));
    }
}

/// Count the transitions' starts and ends (one per neuron whose frequency moves).
fn announce(
    mut started: MessageReader<TransitionStarted>,
    mut ended: MessageReader<TransitionEnded>,
    mut seen: Local<[usize; 2]>,
) {
    for m in started.read() {
        if seen[0] == 0 {
            println!("t = {:.3} s: transitions start (to {} Hz)", m.time, m.to);
        }
        seen[0] += 1;
    }
    for m in ended.read() {
        seen[1] += 1;
        if seen[1] == seen[0] {
            println!("t = {:.3} s: all {} transitions are over", m.time, seen[1]);
        }
    }
}

fn main() {
    let scene =
        serpens::scene::presets::find("sidewinding").and_then(|p| p.scene().ok()).expect("the preset loads");
    let mut app = App::new();
    app.add_plugins(SerpensPlugins::for_scene(&scene).build().disable::<TelemetryPlugin>());
    let spawned = spawn_scene(app.world_mut(), &scene).expect("the preset spawns");
    let robot = spawned.robots[0].robot.expect("with physics");
    app.insert_resource(Snake(spawned));
    app.add_systems(Update, (speed_up.after(FeedbackSystems::Control), announce));
    let com = |app: &App| app.world().get::<RobotMetrics>(robot).expect("a robot").com;
    let steps = |seconds: f64| (seconds * 240.0).round() as usize;
    let run = |app: &mut App, seconds: f64| (0..steps(seconds)).for_each(|_| app.update());
    run(&mut app, 4.0);
    let a = com(&app);
    run(&mut app, 4.0);
    let b = com(&app);
    run(&mut app, 4.0);
    let c = com(&app);
    run(&mut app, 4.0);
    let d = com(&app);
    let speed = |p: [f64; 3], q: [f64; 3]| 1e3 * (q[0] - p[0]).hypot(q[1] - p[1]) / 4.0;
    println!("COM speed 4–8 s at 0.3 Hz: {:.1} mm/s", speed(a, b));
    println!("COM speed 12–16 s at 0.6 Hz: {:.1} mm/s (after the change)", speed(c, d));
}
