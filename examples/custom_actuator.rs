//! Your own actuator back-end in place of rapier: the CPG plugin alone
//! (`SerpensPlugins` with the physics disabled), and a first-order servo
//! model per joint that reads the final joint commands in
//! `SimSystems::Actuate`, where the physics plugin's motors would run.
//!
//! ```text
//! cargo run --release --example custom_actuator
//! ```
//!
//! Each servo follows `q̇ = (u − q)/T`, stepped exactly over `dt`:
//! `q ← u + (q − u)·e^{−dt/T}` (the command held over the step). With
//! `T = 50 ms` and a 0.3 Hz gait the servo lags the command by `atan(2πfT)`.

use bevy_app::App;
use serpens::prelude::*;
use serpens::telemetry::TelemetryPlugin;

/// A first-order servo on a motoneuron: its angle `q` (rad) and time constant `T` (s).
#[derive(Component)]
struct Servo {
    angle: f64,
    time_constant: f64,
}

/// Our actuator back-end: every servo tracks its motoneuron's command.
fn drive_servos(clock: Res<SimClock>, mut servos: Query<(&MotorCommand, &mut Servo)>) {
    for (command, mut servo) in &mut servos {
        let decay = (-clock.dt() / servo.time_constant).exp();
        servo.angle = command.position + (servo.angle - command.position) * decay;
    }
}

/// Give every motoneuron a servo once its network is spawned.
fn attach_servos(mut commands: Commands, motoneurons: Query<Entity, (With<Motoneuron>, Without<Servo>)>) {
    for motoneuron in &motoneurons {
        commands.entity(motoneuron).insert(Servo { angle: 0.0, time_constant: 0.05 });
    }
}

/// The largest `|u − q|` over the last cycle, per joint.
#[derive(Resource, Default)]
struct Lag(Vec<f64>);

fn measure(clock: Res<SimClock>, servos: Query<(&Motoneuron, &MotorCommand, &Servo)>, mut lag: ResMut<Lag>) {
    if clock.time() < 20.0 - 1.0 / 0.3 {
        return;
    }
    for (m, command, servo) in &servos {
        let slot = m.unit * 6 + m.joint;
        let len = lag.0.len().max(slot + 1);
        lag.0.resize(len, 0.0);
        lag.0[slot] = lag.0[slot].max((command.position - servo.angle).abs());
    }
}

fn main() {
    let spec = NetworkBuilder::new("snake")
        .unit(UnitBuilder::new("pitch", 6).amplitude(0.3).lag(1.05))
        .unit(UnitBuilder::new("yaw", 6).amplitude(0.6).lag(1.05))
        .rhythm_coupling("pitch", "yaw", 80.0, 0.8)
        .build()
        .expect("a valid network");
    let mut app = App::new();
    app.add_plugins(
        SerpensPlugins::new(1.0 / 240.0)
            .build()
            .disable::<PhysicsPlugin>()
            .disable::<FeedbackPlugin>()
            .disable::<TelemetryPlugin>(),
    );
    app.init_resource::<Lag>();
    app.add_systems(bevy_app::Startup, move |mut commands: Commands| {
        commands.spawn_network(spec.clone());
    });
    app.add_systems(
        bevy_app::Update,
        (
            attach_servos.before(SimSystems::Actuate),
            drive_servos.in_set(SimSystems::Actuate),
            measure.after(SimSystems::Actuate),
        ),
    );
    for _ in 0..(20 * 240) {
        app.update();
    }
    let lag = &app.world().resource::<Lag>().0;
    let expected = 0.6 * (std::f64::consts::TAU * 0.3 * 0.05).atan().sin();
    println!("servo lag over the last cycle, |u − q| (rad):");
    println!("  pitch joints: {}", lag[..6].iter().map(|e| format!("{e:.4}")).collect::<Vec<_>>().join(" "));
    println!("  yaw joints:   {}", lag[6..].iter().map(|e| format!("{e:.4}")).collect::<Vec<_>>().join(" "));
    println!("a 0.6 rad sine through T = 50 ms lags by at most about {expected:.4} rad");
}
