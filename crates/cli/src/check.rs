//! `serpens check`: a scene validated and its network printed: units,
//! couplings, transitions, feedback and the phase lags it settles to.

use super::*;

pub(crate) fn check(path: &std::path::Path) -> Result<(), Failure> {
    let scene = load(path, false)?;
    let mut out = String::new();
    macro_rules! outln {
        ($out:ident, $($arg:tt)*) => { let _ = writeln!($out, $($arg)*); };
    }
    let sim = scene.simulation();
    let max_dt = scene.robots().iter().map(|r| r.network.max_stable_dt()).fold(f64::INFINITY, f64::min);
    outln!(out, "scene `{}` ({})", scene.name, scene.origin);
    outln!(
        out,
        "simulation: dt {:.6} s (RK4, stable up to {max_dt:.6} s), duration {} s, physics {}, seed {}",
        sim.dt,
        sim.duration,
        if sim.physics { "on" } else { "off" },
        sim.seed
    );
    let several = scene.robots().len() > 1;
    if several {
        outln!(
            out,
            "{} robots, {}colliding with each other",
            scene.robots().len(),
            if sim.robot_collisions { "" } else { "not " }
        );
    }
    for robot in scene.robots() {
        let (spec, body) = (&robot.network, &robot.body);
        if several {
            let [x, y] = robot.origin;
            outln!(
                out,
                "\nrobot `{}` at ({x}, {y}) m, heading {:.1}°:",
                robot.name,
                robot.heading.to_degrees()
            );
        }
        let joints = spec.joint_count();
        let units = spec.units.len();
        let couplings: usize = spec.graph().neurons.iter().map(|n| n.couplings.len()).sum();
        outln!(
            out,
            "network: {units} units, {} interneurons ({units} RGL + {joints} PGL), {joints} motoneurons, {couplings} couplings",
            units + joints
        );
        outln!(out, "\nunits:");
        for (u, unit) in spec.units.iter().enumerate() {
            let axis = body.joints.iter().find(|j| j.unit == u).map_or([0.0; 3], |j| j.axis);
            let j0 = &unit.joints[0];
            outln!(
                out,
                "  {:<10} {:>2} joints  axis ({:.3}, {:.3}, {:.3})  f {:.3} Hz  w {}  Δ {:.4} rad  A {:.4}  γ {:.4}  τ {} α {} {:?}",
                unit.name,
                unit.joints.len(),
                axis[0],
                axis[1],
                axis[2],
                unit.frequency,
                unit.weight,
                unit.lag,
                j0.desired.amplitude,
                j0.desired.offset,
                j0.gains.tau,
                j0.gains.alpha,
                j0.gains.mode
            );
            for (k, joint) in unit.joints.iter().enumerate() {
                if let Some(line) = joint_differences(unit, k, joint) {
                    outln!(out, "    [{k}] {line}");
                }
            }
        }
        let mask = spec.mask;
        outln!(out, "\nstart-up mask: σ({} (t − {} s))", mask.steepness, mask.midpoint);
        outln!(out, "\nrhythm couplings:");
        if spec.rhythm_couplings.is_empty() {
            outln!(out, "  none");
        }
        for c in &spec.rhythm_couplings {
            let (a, b) = (&spec.units[c.a].name, &spec.units[c.b].name);
            outln!(out, "  {a} ↔ {b}  w {}  ϕ {:.4} rad ({b} leads {a})", c.weight, c.phase_bias);
        }
        let order: Vec<String> =
            body.joints.iter().map(|j| format!("{}[{}]", spec.units[j.unit].name, j.index)).collect();
        outln!(out, "\nbody: {} joints, head → tail: {}", body.joints.len(), order.join(" "));
        outln!(
            out,
            "  links {} × {} × {} m, {} kg; {:?} joints; motors k {} d {} max {} N·m; limit ±{:.4} rad; friction {}{}",
            body.link.length,
            body.link.width,
            body.link.height,
            body.link.mass,
            body.joint_model,
            body.motor.stiffness,
            body.motor.damping,
            body.motor.max_torque,
            body.joint_limit,
            body.friction.coefficient,
            body.friction.anisotropic.map_or(String::new(), |a| format!(
                " (anisotropic: normal {}, tangential {})",
                a.normal, a.tangential
            ))
        );
        outln!(
            out,
            "  solver: {} substep(s) of {} Gauss–Seidel sweep(s) per step",
            body.solver_iterations,
            body.pgs_iterations
        );
        if !spec.feedback.is_empty() || !spec.phase_feedback.is_empty() {
            outln!(out, "\nfeedback:");
        }
        for f in &spec.feedback {
            let l = &f.law;
            outln!(
                out,
                "  {:<12} {:?} → {}  kp {} ki {}  [{}, {}]  every {} s from {} s",
                f.name,
                f.signal,
                target_name(spec, f.output),
                l.kp,
                l.ki,
                l.min,
                l.max,
                f.period,
                f.start
            );
        }
        for f in &spec.phase_feedback {
            let units: Vec<&str> = f.units.iter().map(|&u| spec.units[u].name.as_str()).collect();
            outln!(
                out,
                "  {:<12} {:?} → PGL phases of {}  σ {}  low-pass {} s from {} s",
                f.name,
                f.signal,
                units.join(", "),
                f.sigma,
                f.time_constant,
                f.start
            );
        }
        outln!(out, "\ntransitions:");
        if spec.transitions.is_empty() {
            outln!(out, "  none");
        }
        for t in &spec.transitions {
            let target = target_name(spec, t.target);
            let tr = &t.transition;
            outln!(
                out,
                "  {target:<28} → {}  from {} s over {} s ({:?})",
                tr.to,
                tr.start,
                tr.duration,
                tr.shape
            );
        }
    }
    outln!(out, "\nok");
    emit(&out);
    Ok(())
}

/// `yaw.Amplitude`, `yaw[3].Lag`, `pitch↔yaw.PhaseBias`, `mask.Midpoint`.
pub(crate) fn target_name(spec: &serpens_model::network::NetworkSpec, target: TransitionTarget) -> String {
    match target {
        TransitionTarget::Unit { unit, parameter } => format!("{}.{parameter:?}", spec.units[unit].name),
        TransitionTarget::Joint { unit, joint, parameter } => {
            format!("{}[{joint}].{parameter:?}", spec.units[unit].name)
        }
        TransitionTarget::Coupling { coupling, parameter } => {
            let c = &spec.rhythm_couplings[coupling];
            format!("{}↔{}.{parameter:?}", spec.units[c.a].name, spec.units[c.b].name)
        }
        TransitionTarget::Mask { parameter } => format!("mask.{parameter:?}"),
    }
}

/// What joint `k` of `unit` sets differently from the unit's first joint (and
/// from the unit's chain), for `check`; `None` if nothing.
pub(crate) fn joint_differences(
    unit: &serpens_model::network::UnitSpec,
    k: usize,
    joint: &serpens_model::network::JointSpec,
) -> Option<String> {
    let j0 = &unit.joints[0];
    let mut parts = Vec::new();
    if joint.frequency != j0.frequency {
        parts.push(format!("f {:.3} Hz", joint.frequency));
    }
    if k > 0 && (joint.weight.is_some() || joint.lag.is_some()) {
        let (w, lag) = unit.pair(k);
        parts.push(format!("pair with [{}]: w {w}  Δ {lag:.4} rad", k - 1));
    }
    if joint.desired != j0.desired {
        let d = &joint.desired;
        parts.push(format!("A {:.4}  γ {:.4}  harmonics {:?}", d.amplitude, d.offset, d.harmonics));
    }
    if joint.gains != j0.gains {
        parts.push(format!("τ {} α {} {:?}", joint.gains.tau, joint.gains.alpha, joint.gains.mode));
    }
    if joint.initial_y != 0.0 || joint.initial_z != 0.0 {
        parts.push(format!("y(0) {}  z(0) {}", joint.initial_y, joint.initial_z));
    }
    (!parts.is_empty()).then(|| parts.join("  "))
}
