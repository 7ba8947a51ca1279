//! The entity paths of a recording, in one place.
//!
//! | path | archetype | what |
//! |---|---|---|
//! | `cpg/rgl/theta` | `Scalars` | RGL phase `θ_R` of every unit (rad, unwrapped), one series per unit named `U` |
//! | `cpg/rgl/output` | `Scalars` | RGL output `ψ_R = sin θ_R` of every unit, series `U` |
//! | `cpg/pgl/U/output` | `Scalars` | PGL output `ψ_P = sin θ_P` of every joint of `U`, series `U.k` |
//! | `cpg/mnl/U/y` | `Scalars` | motoneuron output `y` (rad) of every joint of `U`, series `U.k` |
//! | `cpg/out/U` | `Scalars` | masked joint command `u` (rad) of every joint of `U`, series `U.k` |
//! | `cpg/transitions` | `TextLog` | a line when a transition starts and when it ends |
//! | `cpg/transitions/U` | `Scalars` | `1.15` while a transition moves a parameter of unit `U` (else no value): a bar above the ψ traces |
//! | `cpg/graph` | `GraphNodes` + `GraphEdges` | the network: a node per neuron (coloured by phase or output), an edge per coupling, drive and actuation, and a label node `w … ϕ …` beside every coupling's edge (ids `w0`, `w1`, …) |
//! | `robot/links/i` | `Boxes3D` (static) + `Transform3D` | link `i` from the head: its box, its pose |
//! | `robot/com` | `Points3D` + `LineStrips3D` | centre of mass, and its trail so far |
//! | `robot/contacts` | `Arrows3D` | with contacts on: every link contact point and the force on the link there (2 cm per N) |
//! | `robot/joints/U/angle` | `Scalars` | measured joint angle `q` (rad) of every joint of `U`, series `U.k` |
//! | `robot/joints/U/torque` | `Scalars` | torque on the link (N·m): the motor's, or a series-elastic joint's spring; series `U.k` |
//! | `robot/joints/U/motor` | `Scalars` | the motor angle `φ` (rad) of each series-elastic joint of `U`, series `U.k` |
//! | `metrics/speed` | `Scalars` | COM speed in the ground plane (m/s) |
//! | `metrics/heading` | `Scalars` | heading (deg, unwrapped) |
//! | `metrics/energy` | `Scalars` | mechanical energy so far (J) |
//! | `feedback/sensors/mean_heading` | `Scalars` | heading averaged over one gait cycle (deg), with feedback |
//! | `feedback/sensors/course` | `Scalars` | direction of the COM's motion over one cycle (deg), with feedback |
//! | `feedback/NAME/error` | `Scalars` | controller `NAME`'s error at its last update (deg) |
//! | `feedback/NAME/correction` | `Scalars` | its correction of the parameter it moves |
//! | `feedback/NAME/U/k/input` | `Scalars` | phase feedback `NAME`'s input `s = σ·F̄` to the PGL neuron of joint `k` of `U` (rad/s) |
//! | `ground`, `ground/grid`, `ground/metres` | `Boxes3D`, `LineStrips3D` | flat ground (also under steps and obstacles): the plane and a finite grid (0.1 m) around the robots' paths so far |
//! | `ground/surface` | `Mesh3D` (static) | a slope (with a 0.5 m grid, `ground/grid`) or a heightfield (coloured by height) |
//! | `ground/steps`, `ground/boxes`, `ground/pegs` | `Boxes3D`, `Cylinders3D` (static) | steps, box obstacles, pegs |
//!
//! With more than one network in the world, each network's paths start with
//! its name (`<network>/cpg/…`, `<network>/robot/…`, `<network>/metrics/…`).
//! Names are single path parts: a unit called `a/b` stays one part.

use rerun::{EntityPath, EntityPathPart};

/// A path from its parts, each taken literally (no `/` splitting).
pub fn path<S: AsRef<str>>(prefix: &[String], parts: &[S]) -> EntityPath {
    EntityPath::new(
        prefix
            .iter()
            .map(|p| EntityPathPart::new(p.as_str()))
            .chain(parts.iter().map(|p| EntityPathPart::new(p.as_ref())))
            .collect(),
    )
}

/// `cpg/rgl/theta`.
pub fn rgl_theta(prefix: &[String]) -> EntityPath {
    path(prefix, &["cpg", "rgl", "theta"])
}

/// `cpg/rgl/output`.
pub fn rgl_output(prefix: &[String]) -> EntityPath {
    path(prefix, &["cpg", "rgl", "output"])
}

/// `cpg/pgl/U/output`.
pub fn pgl_output(prefix: &[String], unit: &str) -> EntityPath {
    path(prefix, &["cpg", "pgl", unit, "output"])
}

/// `cpg/mnl/U/y`.
pub fn mnl_y(prefix: &[String], unit: &str) -> EntityPath {
    path(prefix, &["cpg", "mnl", unit, "y"])
}

/// `cpg/out/U`.
pub fn command(prefix: &[String], unit: &str) -> EntityPath {
    path(prefix, &["cpg", "out", unit])
}

/// `cpg/transitions`.
pub fn transitions(prefix: &[String]) -> EntityPath {
    path(prefix, &["cpg", "transitions"])
}

/// `cpg/transitions/U`.
pub fn transition_window(prefix: &[String], unit: &str) -> EntityPath {
    path(prefix, &["cpg", "transitions", unit])
}

/// `cpg/graph`.
pub fn graph(prefix: &[String]) -> EntityPath {
    path(prefix, &["cpg", "graph"])
}

/// `ground`.
pub fn ground() -> EntityPath {
    path::<&str>(&[], &["ground"])
}

/// `robot/links/i`.
pub fn link(prefix: &[String], index: usize) -> EntityPath {
    path(prefix, &["robot", "links", &index.to_string()])
}

/// `robot/com`.
pub fn com(prefix: &[String]) -> EntityPath {
    path(prefix, &["robot", "com"])
}

/// `robot/contacts`.
pub fn contacts(prefix: &[String]) -> EntityPath {
    path(prefix, &["robot", "contacts"])
}

/// `robot/joints/U/angle`.
pub fn joint_angles(prefix: &[String], unit: &str) -> EntityPath {
    path(prefix, &["robot", "joints", unit, "angle"])
}

/// `robot/joints/U/torque`.
pub fn joint_torques(prefix: &[String], unit: &str) -> EntityPath {
    path(prefix, &["robot", "joints", unit, "torque"])
}

/// `robot/joints/U/motor`.
pub fn joint_motors(prefix: &[String], unit: &str) -> EntityPath {
    path(prefix, &["robot", "joints", unit, "motor"])
}

/// `metrics/NAME`.
pub fn metric(prefix: &[String], name: &str) -> EntityPath {
    path(prefix, &["metrics", name])
}

/// `feedback/sensors/NAME`.
pub fn sensor(prefix: &[String], name: &str) -> EntityPath {
    path(prefix, &["feedback", "sensors", name])
}

/// `feedback/CONTROLLER/NAME`.
pub fn feedback(prefix: &[String], controller: &str, name: &str) -> EntityPath {
    path(prefix, &["feedback", controller, name])
}

/// `feedback/NAME/U/k/input`.
pub fn phase_feedback_input(prefix: &[String], feedback: &str, unit: &str, k: usize) -> EntityPath {
    path(prefix, &["feedback", feedback, unit, &k.to_string(), "input"])
}
