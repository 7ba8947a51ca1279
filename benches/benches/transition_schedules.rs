//! The cost of scheduled transitions that do not act yet: one CPG step of a
//! 12-joint network with 0, 2 000 or 20 000 amplitude transitions scheduled
//! far in the future (every one its own parameter's schedule or all on one),
//! against the same network without any. Waiting schedules sit in a queue
//! ordered by when they start, so the step should cost the same.
//!
//! ```text
//! cargo bench -p serpens_benches --bench transition_schedules
//! ```

use divan::Bencher;
use serpens::prelude::*;

fn main() {
    divan::main();
}

const DT: f64 = 1.0 / 240.0;

/// Sidewinding's CPG with `count` transitions starting after 1000 s,
/// spread over the 12 amplitudes (`spread`) or all on the first joint.
fn network(count: usize, spread: bool) -> NetworkSpec {
    let mut b = NetworkBuilder::new("bench")
        .unit(UnitBuilder::new("pitch", 6).amplitude(0.3).lag(1.05))
        .unit(UnitBuilder::new("yaw", 6).amplitude(0.6).lag(1.05))
        .rhythm_coupling("pitch", "yaw", 80.0, 0.785);
    for i in 0..count {
        let (unit, joint) = if spread { (["pitch", "yaw"][i % 2], (i / 2) % 6) } else { ("pitch", 0) };
        let transition = Transition {
            shape: TransitionShape::Smootherstep,
            start: 1000.0 + i as f64,
            duration: 0.5,
            to: 0.3 + 1e-6 * i as f64,
        };
        b = b.joint_transition(unit, joint, JointParameter::Amplitude, transition);
    }
    b.build().expect("valid")
}

#[divan::bench(args = [(0, true), (2_000, true), (20_000, true), (20_000, false)])]
fn ecs_step(bencher: Bencher, (count, spread): (usize, bool)) {
    let mut world = World::new();
    let mut schedule = Schedule::default();
    CpgPlugin::new(DT).add_to(&mut world, &mut schedule);
    spawn_network(&mut world, &network(count, spread)).unwrap();
    for _ in 0..240 {
        schedule.run(&mut world);
    }
    bencher.bench_local(|| schedule.run(&mut world));
}
