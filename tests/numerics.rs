//! Numerics of the CPG: RK4's order, smooth transitions, stability and
//! divergence guards.

mod common;

use std::f64::consts::FRAC_PI_3;

use serpens::model::network::figure8;
use serpens::prelude::*;

const DT: f64 = 1.0 / 240.0;

/// Whole-state error of the flat reference path at `t_end` against a fine step.
fn flat_state(spec: &NetworkSpec, dt: f64, t_end: f64) -> Vec<f64> {
    let mut cpg = FlatCpg::new(spec, dt);
    let steps = (t_end / dt).round() as usize;
    for _ in 0..steps {
        cpg.step().unwrap();
    }
    cpg.cpg.state.clone()
}

#[test]
fn rk4_is_fourth_order_on_the_whole_cpg() {
    let spec = figure8();
    let reference = flat_state(&spec, 1.0 / 12800.0, 1.0);
    let error = |dt: f64| {
        flat_state(&spec, dt, 1.0).iter().zip(&reference).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)
    };
    let (coarse, fine) = (error(1.0 / 400.0), error(1.0 / 800.0));
    let ratio = coarse / fine;
    assert!((13.0..19.0).contains(&ratio), "error {coarse:e} → {fine:e}: ratio {ratio}");
}

/// One unit of four joints playing a wave, with a transition of `parameter`.
fn wave(parameter: UnitParameter, shape: TransitionShape, to: f64) -> NetworkSpec {
    NetworkBuilder::new("wave")
        .unit(UnitBuilder::new("u", 4).amplitude(0.5).lag(FRAC_PI_3))
        .unit_transition("u", parameter, Transition { shape, start: 5.0, duration: 2.0, to })
        .build()
        .unwrap()
}

/// Largest per-step change of `ÿ` (second difference of `y` over `dt²`) and
/// of `y` itself, for joint 2, over `[3 s, 12 s]`.
fn roughness(spec: &NetworkSpec) -> (f64, f64) {
    let rec = common::record(&mut common::network_sim(spec, DT), 12.0);
    let ys: Vec<(f64, f64)> = rec.iter().map(|(t, s)| (*t, s.units[0].outputs[2])).collect();
    let acc: Vec<f64> = ys.windows(3).map(|w| (w[2].1 - 2.0 * w[1].1 + w[0].1) / (DT * DT)).collect();
    let window = |i: usize| ys[i].0 >= 3.0;
    let jerk_step =
        (1..acc.len()).filter(|&i| window(i)).map(|i| (acc[i] - acc[i - 1]).abs()).fold(0.0, f64::max);
    let y_step =
        (1..ys.len()).filter(|&i| window(i)).map(|i| (ys[i].1 - ys[i - 1].1).abs()).fold(0.0, f64::max);
    (jerk_step, y_step)
}

#[test]
fn smooth_transitions_keep_the_output_and_two_derivatives_continuous() {
    let cases = [
        (UnitParameter::Amplitude, 0.8),
        (UnitParameter::Offset, 0.3),
        (UnitParameter::Frequency, 0.6),
        (UnitParameter::Lag, FRAC_PI_3 / 2.0),
    ];
    for shape in [TransitionShape::Sigmoid { steepness: None }, TransitionShape::Smootherstep] {
        for (parameter, to) in cases {
            let (jerk_step, y_step) = roughness(&wave(parameter, shape, to));
            // A smooth ÿ changes by (jerk · dt) per step: a few hundredths here.
            assert!(jerk_step < 0.25, "{shape:?} {parameter:?}: ÿ jumps by {jerk_step} rad/s² in one step");
            assert!(y_step < 0.02, "{shape:?} {parameter:?}: y jumps by {y_step}");
        }
    }
}

#[test]
fn a_step_change_in_tracking_mode_still_gives_a_continuous_output() {
    for (parameter, to) in [(UnitParameter::Amplitude, 0.8), (UnitParameter::Offset, 0.3)] {
        let (jerk_step, y_step) = roughness(&wave(parameter, TransitionShape::Step, to));
        // y stays continuous (the DMP is second order)…
        assert!(y_step < 0.02, "{parameter:?}: y jumps by {y_step}");
        // …but ÿ does jump, which the smooth shapes avoid (the test above can fail).
        assert!(jerk_step > 1.0, "{parameter:?}: ÿ step {jerk_step}");
    }
}

#[test]
fn a_step_too_large_for_the_coupling_is_refused() {
    let mut world = World::new();
    let mut schedule = Schedule::default();
    CpgPlugin::new(0.05).add_to(&mut world, &mut schedule);
    spawn_network(&mut world, &figure8()).unwrap();
    schedule.run(&mut world);
    let fault = world.resource::<CpgFault>().0.clone().expect("refused");
    let text = fault.to_string();
    assert!(text.contains("dt = 0.05 s is too large"), "{text}");
    assert!(text.contains("stable up to 0.0087"), "{text}");
    assert!(matches!(fault.kind, CpgErrorKind::StepTooLarge { .. }));
    // Nothing moved, and nothing moves while the fault stands.
    schedule.run(&mut world);
    assert_eq!(world.resource::<SimClock>().steps(), 0);
    assert!(figure8().max_stable_dt() < 0.05);
}

#[test]
fn a_diverging_network_stops_with_the_culprit() {
    let spec = NetworkBuilder::new("huge").unit(UnitBuilder::new("u", 2).amplitude(1e308)).build().unwrap();
    let mut sim = common::network_sim(&spec, DT);
    let layout = sim.world().get::<NetworkLayout>(sim.network(0)).unwrap().clone();
    for _ in 0..2400 {
        let _ = sim.step();
    }
    let fault = sim.world().resource::<CpgFault>().0.clone().expect("divergence reported");
    let CpgErrorKind::Diverged { entity } = fault.kind else { panic!("{fault}") };
    assert!(layout.units[0].motoneurons.contains(&entity));
    assert!(fault.to_string().contains("diverged"));
    // The last good state is kept: finite.
    let state = sim.world().get::<MotoneuronState>(entity).unwrap();
    assert!(state.y.is_finite() && state.z.is_finite());
}
