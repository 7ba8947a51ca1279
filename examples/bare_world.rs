//! serpens on a bare `bevy_ecs` `World` + `Schedule`, without `bevy_app`:
//! a three-unit snake (a yaw neck steering the head, then a pitch-yaw
//! body) built in code, a robot from the body builder, and a system of our
//! own that reads every joint's command and measured angle by name.
//!
//! ```text
//! cargo run --release --example bare_world
//! ```

use serpens::model::body::{BodySpec, PITCH_AXIS, YAW_AXIS};
use serpens::prelude::*;

/// The worst command-tracking error `|u − q|` seen after the start-up, per joint.
#[derive(Resource, Default)]
struct WorstTracking(Vec<(String, f64)>);

/// Our own system, after the physics: every joint's command `u` and angle `q`.
fn track(
    lookup: JointLookup,
    clock: Res<SimClock>,
    networks: Query<(Entity, &NetworkLayout)>,
    mut worst: ResMut<WorstTracking>,
) {
    if clock.time() < 4.0 {
        return;
    }
    for (network, layout) in &networks {
        for unit in &layout.units {
            for k in 0..unit.motoneurons.len() {
                let (Some(u), Some(q)) =
                    (lookup.command(network, &unit.name, k), lookup.state(network, &unit.name, k))
                else {
                    continue;
                };
                let name = format!("{}[{k}]", unit.name);
                let error = (u.position - q.angle).abs();
                match worst.0.iter_mut().find(|(n, _)| *n == name) {
                    Some((_, e)) => *e = e.max(error),
                    None => worst.0.push((name, error)),
                }
            }
        }
    }
}

fn main() {
    let spec = NetworkBuilder::new("three units")
        .unit(UnitBuilder::new("neck", 1).amplitude(0.2).offset(0.1))
        .unit(UnitBuilder::new("pitch", 5).amplitude(0.3).lag(1.05))
        .unit(UnitBuilder::new("yaw", 5).amplitude(0.6).lag(1.05))
        .rhythm_coupling("pitch", "yaw", 80.0, 0.8)
        .rhythm_coupling("yaw", "neck", 80.0, 0.0)
        .build()
        .expect("a valid network");
    // The neck's joint first, then pitch and yaw alternating.
    let body = BodySpec::interleaved(&[1, 5, 5], &[YAW_AXIS, PITCH_AXIS, YAW_AXIS]);

    let dt = 1.0 / 240.0;
    let (mut world, mut schedule) = (World::new(), Schedule::default());
    CpgPlugin::new(dt).add_to(&mut world, &mut schedule);
    PhysicsPlugin.add_to(&mut world, &mut schedule);
    FeedbackPlugin.add_to(&mut world, &mut schedule);
    world.init_resource::<WorstTracking>();
    schedule.add_systems(track.after(PhysicsSystems::Writeback));

    let network = spawn_network(&mut world, &spec).expect("a valid network");
    let robot = spawn_robot(&mut world, network, &body);
    for _ in 0..(12.0 / dt) as usize {
        schedule.run(&mut world);
        world.clear_trackers();
        if let Some(fault) = &world.resource::<CpgFault>().0 {
            eprintln!("error: the CPG stopped {fault}");
            std::process::exit(1);
        }
    }
    let metrics = world.get::<RobotMetrics>(robot).expect("a robot");
    let [x, y, _] = metrics.com;
    let summary = metrics.summary(body.length(), 0.3);
    let time = world.resource::<SimClock>().time();
    println!("after {time:.1} s: COM ({x:.3}, {y:.3}) m, speed {:.1} mm/s", 1e3 * summary.speed);
    println!("worst tracking |u − q| after 4 s (rad):");
    for (joint, error) in &world.resource::<WorstTracking>().0 {
        println!("  {joint:9} {error:.3}");
    }
}
