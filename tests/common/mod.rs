//! Helpers shared by the integration tests: run a network in the ECS and
//! record it, read a trace, fling a robot.
#![allow(dead_code)]

use serpens::prelude::*;

/// A network without a body in its own world (the library's stepping loop).
pub fn network_sim(spec: &NetworkSpec, dt: f64) -> Simulation {
    Simulation::from_network(spec, dt).expect("valid spec")
}

/// Run until `t_end`, recording a snapshot after every step; a CPG fault panics.
pub fn record(sim: &mut Simulation, t_end: f64) -> Vec<(f64, NetworkSnapshot)> {
    let dt = sim.world().resource::<SimClock>().dt();
    let mut out = Vec::new();
    while sim.time() < t_end - 0.5 * dt {
        sim.step().unwrap_or_else(|e| panic!("{e}"));
        out.push((sim.time(), sim.snapshot()));
    }
    out
}

/// Frequency (Hz) of a phase over the window `[t0, t1]` of a recording.
pub fn frequency(trace: &[(f64, f64)], t0: f64, t1: f64) -> f64 {
    let at = |t: f64| trace.iter().find(|(s, _)| *s >= t).expect("time in trace");
    let (a, b) = (at(t0), at(t1));
    (b.1 - a.1) / (b.0 - a.0) / std::f64::consts::TAU
}

/// First time after which `|signal − target|` stays below `tol`.
pub fn settle_time(trace: &[(f64, f64)], target: f64, tol: f64) -> f64 {
    let mut last_bad = 0.0;
    for &(t, v) in trace {
        if (v - target).abs() >= tol {
            last_bad = t;
        }
    }
    last_bad
}

/// Fling a robot at `speed` m/s along +x, far beyond anything physical: its
/// multibody's root velocity (the links of a multibody move with it), or, for
/// impulse joints, the velocity of its link `link`.
pub fn fling(world: &mut World, robot: Entity, link: usize, speed: f32) {
    use serpens::physics::{Joint, JointHandle, Link, Physics, RobotJoints, RobotLinks};
    let joint = world.get::<RobotJoints>(robot).expect("a robot").entities()[0];
    let joint = world.get::<Joint>(joint).expect("a joint").handle;
    let link = world.get::<RobotLinks>(robot).expect("a robot").entities()[link];
    let body = world.get::<Link>(link).expect("a link").body;
    let mut physics = world.resource_mut::<Physics>();
    match joint {
        JointHandle::Multibody(h) => {
            let (multibody, _) = physics.world.multibody_joints.get_mut(h).expect("its multibody");
            multibody.generalized_velocity_mut()[0] = speed;
        }
        JointHandle::Impulse(_) => {
            let velocity = serpens::physics::rapier::math::Vector::new(speed, 0.0, 0.0);
            physics.world.bodies.get_mut(body).expect("its body").set_linvel(velocity, true);
        }
    }
}
