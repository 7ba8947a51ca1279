//! The paper's numerical analyses of the CPG (its Figures 6 and 7), run in
//! the ECS.

mod common;

use std::f64::consts::{FRAC_PI_2, FRAC_PI_3, FRAC_PI_4, FRAC_PI_6};

use common::*;
use serpens::prelude::*;

const DT: f64 = 1.0 / 240.0;

/// The Figure 8 network with every weight `w` and the given gains.
fn network(w: f64, gains: DmpGains) -> NetworkBuilder {
    let unit = |name: &str, lag: f64, constant: f64| {
        UnitBuilder::new(name, 2)
            .weight(w)
            .lag(lag)
            .gains(gains)
            .joint_desired(0, DesiredFunction::constant(constant))
            .joint_desired(1, DesiredFunction::sine(FRAC_PI_6, 0.0))
    };
    NetworkBuilder::new("fig6")
        .unit(unit("unit1", -FRAC_PI_4, FRAC_PI_4))
        .unit(unit("unit2", -FRAC_PI_3, FRAC_PI_3))
        .rhythm_coupling("unit1", "unit2", w, FRAC_PI_4)
}

fn at_5s(to: f64) -> Transition {
    Transition { shape: TransitionShape::Sigmoid { steepness: None }, start: 5.0, duration: 1.0, to }
}

fn run(spec: &NetworkSpec, seconds: f64) -> Vec<(f64, NetworkSnapshot)> {
    common::record(&mut common::network_sim(spec, DT), seconds)
}

fn at(rec: &[(f64, NetworkSnapshot)], t: f64) -> &NetworkSnapshot {
    &rec.iter().find(|(s, _)| *s >= t - 1e-9).expect("time recorded").1
}

#[test]
fn rhythm_phase_bias_moves_both_pattern_groups_together() {
    let spec = network(80.0, DmpGains::default())
        .coupling_transition("unit1", "unit2", CouplingParameter::PhaseBias, at_5s(FRAC_PI_2))
        .build()
        .unwrap();
    let rec = run(&spec, 20.0);
    for (t, lead) in [(4.0, FRAC_PI_4), (20.0, FRAC_PI_2)] {
        let s = at(&rec, t);
        let (u1, u2) = (&s.units[0], &s.units[1]);
        assert!((u2.rhythm_phase - u1.rhythm_phase - lead).abs() < 1e-4, "RGL lead at {t}");
        // The groups follow their rhythm neurons: unit 2's joints lead unit 1's by the same amount.
        assert!((u2.pattern_phases[0] - u1.pattern_phases[0] - lead).abs() < 1e-4, "PGL groups at {t}");
        // Intragroup differences are left alone.
        assert!((u1.pattern_phases[1] - u1.pattern_phases[0] - FRAC_PI_4).abs() < 1e-4);
        assert!((u2.pattern_phases[1] - u2.pattern_phases[0] - FRAC_PI_3).abs() < 1e-4);
    }
}

#[test]
fn doubling_the_intrinsic_frequency_doubles_the_rhythm() {
    let spec = network(80.0, DmpGains::default())
        .unit_transition("unit1", UnitParameter::Frequency, at_5s(0.6))
        .unit_transition("unit2", UnitParameter::Frequency, at_5s(0.6))
        .build()
        .unwrap();
    let rec = run(&spec, 20.0);
    for u in 0..2 {
        let rgl: Vec<(f64, f64)> = rec.iter().map(|(t, s)| (*t, s.units[u].rhythm_phase)).collect();
        let pgl: Vec<(f64, f64)> = rec.iter().map(|(t, s)| (*t, s.units[u].pattern_phases[1])).collect();
        for trace in [rgl, pgl] {
            let before = frequency(&trace, 2.0, 4.0);
            let after = frequency(&trace, 15.0, 20.0);
            assert!((before - 0.3).abs() < 1e-6, "{before}");
            assert!((after / before - 2.0).abs() < 1e-6, "{after} / {before}");
        }
    }
}

#[test]
fn a_units_lag_changes_only_that_group_never_the_rhythm_layer() {
    let base = network(80.0, DmpGains::default()).build().unwrap();
    let changed = network(80.0, DmpGains::default())
        .unit_transition("unit2", UnitParameter::Lag, at_5s(-FRAC_PI_6))
        .build()
        .unwrap();
    let (a, b) = (run(&base, 20.0), run(&changed, 20.0));
    for ((_, sa), (_, sb)) in a.iter().zip(&b) {
        // PGL never acts on RGL; unit 1 is untouched: identical to the bit.
        assert_eq!(sa.units[0].rhythm_phase, sb.units[0].rhythm_phase);
        assert_eq!(sa.units[1].rhythm_phase, sb.units[1].rhythm_phase);
        assert_eq!(sa.units[0].pattern_phases, sb.units[0].pattern_phases);
    }
    let last = &b.last().unwrap().1;
    let lead = last.units[1].pattern_phases[1] - last.units[1].pattern_phases[0];
    assert!((lead - FRAC_PI_6).abs() < 1e-6, "unit 2 lead {lead}");
}

#[test]
fn weak_coupling_locks_measurably_slower() {
    let lock_time = |w: f64| {
        let rec = run(&network(w, DmpGains::default()).build().unwrap(), 20.0);
        let rgl: Vec<(f64, f64)> =
            rec.iter().map(|(t, s)| (*t, s.units[1].rhythm_phase - s.units[0].rhythm_phase)).collect();
        let pgl: Vec<(f64, f64)> = rec
            .iter()
            .map(|(t, s)| (*t, s.units[1].pattern_phases[1] - s.units[1].pattern_phases[0]))
            .collect();
        settle_time(&rgl, FRAC_PI_4, 1e-3).max(settle_time(&pgl, FRAC_PI_3, 1e-3))
    };
    let (strong, weak) = (lock_time(80.0), lock_time(5.0));
    assert!(strong < 0.5, "w = 80 locks in {strong} s");
    assert!(weak > 5.0 * strong, "w = 5 locks in {weak} s, w = 80 in {strong} s");
}

/// Time after which motoneuron 1 (`π/6 sin θ_P2`) tracks within `tol`.
fn tracking_time(alpha: f64) -> f64 {
    let gains = DmpGains { tau: 1.0, alpha, mode: DmpMode::Tracking };
    let rec = run(&network(80.0, gains).build().unwrap(), 20.0);
    let err: Vec<(f64, f64)> = rec
        .iter()
        .map(|(t, s)| (*t, s.units[0].outputs[1] - FRAC_PI_6 * s.units[0].pattern_phases[1].sin()))
        .collect();
    settle_time(&err, 0.0, 1e-4)
}

#[test]
fn a_smaller_gain_converges_slower() {
    let (fast, slow) = (tracking_time(8.0), tracking_time(4.0));
    // The error decays like t·e^{−αt/(2τ)}: halving α roughly doubles the time.
    assert!(slow > 1.6 * fast, "α = 4: {slow} s, α = 8: {fast} s");
}

#[test]
fn filter_mode_attenuates_by_the_critically_damped_gain() {
    let gains = DmpGains { tau: 1.0, alpha: 8.0, mode: DmpMode::Filter };
    let rec = run(&network(80.0, gains).build().unwrap(), 30.0);
    let period = 1.0 / 0.3;
    let peak = rec
        .iter()
        .filter(|(t, _)| *t >= 30.0 - 2.0 * period)
        .map(|(_, s)| s.units[0].outputs[1].abs())
        .fold(0.0, f64::max);
    let expected = FRAC_PI_6 * gains.filter_gain(std::f64::consts::TAU * 0.3);
    assert!((peak / expected - 1.0).abs() < 0.01, "amplitude {peak}, expected {expected}");
    // Tracking would have reached the full amplitude: filtering is visible.
    assert!(peak < 0.9 * FRAC_PI_6);
}

#[test]
fn a_constant_desired_function_gives_a_constant_output() {
    let rec = run(&network(80.0, DmpGains::default()).build().unwrap(), 20.0);
    let ys = rec.iter().filter(|(t, _)| *t >= 10.0).map(|(_, s)| s.units[1].outputs[0]);
    let (lo, hi) = ys.fold((f64::MAX, f64::MIN), |(lo, hi), y| (lo.min(y), hi.max(y)));
    assert!(hi - lo < 1e-9, "spread {}", hi - lo);
    assert!((hi - FRAC_PI_3).abs() < 1e-9);
}
