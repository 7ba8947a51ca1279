//! The paper's Figure 8 network, run in the ECS for 20 s.

mod common;

use std::f64::consts::{FRAC_PI_3, FRAC_PI_4, FRAC_PI_6};

use common::*;
use serpens::model::network::figure8;

#[test]
fn figure8_locks_to_the_papers_phase_differences() {
    let mut sim = common::network_sim(&figure8(), 1.0 / 240.0);
    let rec = common::record(&mut sim, 20.0);
    let (_, last) = rec.last().unwrap();
    let (u1, u2) = (&last.units[0], &last.units[1]);
    let tol = 1e-6;
    assert!((u2.rhythm_phase - u1.rhythm_phase - FRAC_PI_4).abs() < tol, "RGL lead");
    assert!((u1.pattern_phases[1] - u1.pattern_phases[0] - FRAC_PI_4).abs() < tol, "unit1 PGL lead");
    assert!((u2.pattern_phases[1] - u2.pattern_phases[0] - FRAC_PI_3).abs() < tol, "unit2 PGL lead");
    for u in [u1, u2] {
        assert!((u.pattern_phases[0] - u.rhythm_phase).abs() < tol, "{}: first PGL locked to RGL", u.name);
    }
    // Every neuron runs at 0.3 Hz once locked.
    let trace: Vec<(f64, f64)> = rec.iter().map(|(t, s)| (*t, s.units[1].pattern_phases[1])).collect();
    assert!((frequency(&trace, 15.0, 20.0) - 0.3).abs() < 1e-6);
    let trace: Vec<(f64, f64)> = rec.iter().map(|(t, s)| (*t, s.units[0].rhythm_phase)).collect();
    assert!((frequency(&trace, 15.0, 20.0) - 0.3).abs() < 1e-6);
    // Tracking mode: y → y_des = π/4, π/6 sin θ_P2, π/3, π/6 sin θ_P4.
    let desired = [
        FRAC_PI_4,
        FRAC_PI_6 * u1.pattern_phases[1].sin(),
        FRAC_PI_3,
        FRAC_PI_6 * u2.pattern_phases[1].sin(),
    ];
    let outputs = [u1.outputs[0], u1.outputs[1], u2.outputs[0], u2.outputs[1]];
    for (k, (y, yd)) in outputs.iter().zip(desired).enumerate() {
        assert!((y - yd).abs() < 1e-6, "motoneuron {k}: y = {y}, y_des = {yd}");
    }
    // The mask has long faded in: u = y.
    assert!((u1.commands[1] - u1.outputs[1]).abs() < 1e-12);
}

#[test]
fn startup_mask_holds_the_commands_back_during_locking() {
    let mut sim = common::network_sim(&figure8(), 1.0 / 240.0);
    let rec = common::record(&mut sim, 2.0);
    let at = |t: f64| &rec.iter().find(|(s, _)| *s >= t).unwrap().1;
    // σ(10·(0.2 − 1)) ≈ 3.4e-4: the commands are almost nothing at 0.2 s.
    let early = at(0.2);
    assert!(early.units[0].commands[0].abs() < 1e-3 * early.units[0].outputs[0].abs().max(1.0));
    // At μ = 1 s the command is half the output.
    let mid = at(1.0);
    assert!((mid.units[1].commands[0] - 0.5 * mid.units[1].outputs[0]).abs() < 1e-9);
}
