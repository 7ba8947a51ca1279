//! Helpers shared by the integration tests: run a network in the ECS and
//! record it.
#![allow(dead_code)]

use serpens::prelude::*;

/// A network running in its own world.
pub struct Sim {
    pub world: World,
    pub schedule: Schedule,
    pub root: Entity,
}

impl Sim {
    pub fn new(spec: &NetworkSpec, dt: f64) -> Self {
        let mut world = World::new();
        let mut schedule = Schedule::default();
        CpgPlugin::new(dt).add_to(&mut world, &mut schedule);
        let root = spawn_network(&mut world, spec).expect("valid spec");
        Self { world, schedule, root }
    }

    pub fn time(&self) -> f64 {
        self.world.resource::<SimClock>().time()
    }

    pub fn step(&mut self) {
        self.schedule.run(&mut self.world);
        if let Some(e) = &self.world.resource::<CpgFault>().0 {
            panic!("CPG fault: {e}");
        }
    }

    /// Run until `t_end`, recording a snapshot after every step.
    pub fn record(&mut self, t_end: f64) -> Vec<(f64, NetworkSnapshot)> {
        let dt = self.world.resource::<SimClock>().dt();
        let mut out = Vec::new();
        while self.time() < t_end - 0.5 * dt {
            self.step();
            out.push((self.time(), self.snapshot()));
        }
        out
    }

    pub fn snapshot(&mut self) -> NetworkSnapshot {
        NetworkSnapshot::read(&mut self.world, self.root).expect("network exists")
    }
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
    use serpens::physics::{Joint, JointHandle, Link, Physics, Robot};
    let robot = world.get::<Robot>(robot).expect("a robot").clone();
    let joint = world.get::<Joint>(robot.joints[0]).expect("a joint").handle;
    let body = world.get::<Link>(robot.links[link]).expect("a link").body;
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
