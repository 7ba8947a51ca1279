use super::*;
use crate::network::figure8;

#[test]
fn coupling_terms_match_direct_evaluation() {
    let mut cpg = DenseCpg::from_graph(&figure8().graph());
    for (i, th) in cpg.phases_mut().iter_mut().enumerate() {
        *th = 0.37 * i as f64 + 0.1;
    }
    let x = cpg.state.clone();
    let mut dx = vec![0.0; x.len()];
    cpg.system.rhs(0.0, &x, &mut dx);
    for e in 0..cpg.system.edge_target.len() {
        let arg = x[cpg.system.edge_source[e] as usize]
            - x[cpg.system.edge_target[e] as usize]
            - cpg.system.phase_bias(e);
        let at = cpg.system.lanes.of(e);
        let (s, c) = (cpg.system.edge_sin[at], cpg.system.edge_cos[at]);
        assert!((s - arg.sin()).abs() < 1e-15 && (c - arg.cos()).abs() < 1e-15, "edge {e}");
    }
}

/// A free neuron with a constant sensory input `s` follows Adler's
/// equation: it runs at `√(ω² − s²)/2π` for `|s| < ω` and stops at
/// `cos θ = −ω/s` for `|s| > ω`.
#[test]
fn a_sensory_input_follows_adlers_equation() {
    let run = |input: f64, seconds: f64| {
        let mut cpg = DenseCpg::new([KernelNeuron { frequency: 0.5, phase: 0.0, couplings: &[] }], []);
        cpg.system.set_phase_input(0, input);
        let dt = 1e-3;
        for k in 0..(seconds / dt) as usize {
            cpg.step(k as f64 * dt, dt).unwrap();
        }
        cpg.phases()[0]
    };
    let omega = TAU * 0.5;
    let s = 0.6 * omega;
    // Time for whole turns: phase advanced over 40 s ≈ 40 · √(ω² − s²).
    let measured = run(s, 40.0) / 40.0;
    let expected = (omega * omega - s * s).sqrt();
    assert!((measured - expected).abs() / expected < 2e-3, "{measured} vs {expected}");
    // Too strong: the neuron stops where ω + s cos θ = 0, on the stable branch.
    let s = 2.0 * omega;
    let stopped = run(s, 20.0);
    assert!((omega + s * stopped.cos()).abs() < 1e-9, "θ = {stopped}");
    assert!(-s * stopped.sin() < 0.0, "stable fixed point");
}

#[test]
fn the_sensory_term_enters_rate_and_acceleration() {
    // θ̇ gains exactly s·cos θ.
    let graph = figure8().graph();
    let mut cpg = DenseCpg::from_graph(&graph);
    let input = |i: usize| 0.8 + 0.1 * i as f64;
    let mut open = cpg.clone();
    for i in 0..cpg.neuron_count() {
        cpg.system.set_phase_input(i, input(i));
    }
    let x: Vec<f64> = (0..cpg.state.len()).map(|k| 0.3 * k as f64).collect();
    let (mut with, mut without) = (vec![0.0; x.len()], vec![0.0; x.len()]);
    cpg.system.rhs(0.0, &x, &mut with);
    open.system.rhs(0.0, &x, &mut without);
    for i in 0..cpg.neuron_count() {
        assert!((with[i] - without[i] - input(i) * x[i].cos()).abs() < 1e-12, "neuron {i}");
    }
    // Tracking mode makes y follow y_des exactly only if ÿ_des holds the
    // true θ̈, sensory term included: 20 s with the inputs on.
    let dt = 1.0 / 240.0;
    for k in 0..4800 {
        cpg.step(k as f64 * dt, dt).unwrap();
    }
    for (j, m) in graph.motoneurons.iter().enumerate() {
        let theta = cpg.phases()[m.driver];
        let y_des = m.desired.offset + m.desired.amplitude * theta.sin();
        let (y, _) = cpg.motoneuron_state(j);
        assert!((y - y_des).abs() < 1e-6, "motoneuron {j}: y {y} vs y_des {y_des}");
    }
}

/// Three units of 5, 7 and 2 joints (no count a multiple of the lane
/// width), harmonics and the filter mode on some joints, sensory inputs,
/// and every kind of parameter moving.
fn mixed_network() -> DenseCpg {
    use crate::network::{NetworkBuilder, UnitBuilder};
    let harmonic = DesiredFunction {
        offset: 0.1,
        amplitude: 0.4,
        harmonics: vec![
            Harmonic { order: 2, sin: 0.1, cos: -0.05 },
            Harmonic { order: 3, sin: 0.02, cos: 0.03 },
        ],
    };
    let filter = DmpGains { tau: 0.7, alpha: 6.0, mode: DmpMode::Filter };
    let spec = NetworkBuilder::new("mixed")
        .unit(UnitBuilder::new("a", 5).amplitude(0.5).lag(0.6).joint_desired(2, harmonic.clone()))
        .unit(UnitBuilder::new("b", 7).amplitude(0.3).lag(-0.4).joint_gains(3, filter).joint_gains(6, filter))
        .unit(UnitBuilder::new("c", 2).amplitude(0.2).joint_desired(1, harmonic))
        .rhythm_coupling("a", "b", 40.0, 0.8)
        .rhythm_coupling("b", "c", 20.0, -1.1)
        .rhythm_coupling("a", "c", 10.0, 0.3)
        .build()
        .unwrap();
    let mut cpg = DenseCpg::from_graph(&spec.graph());
    for i in 0..cpg.neuron_count() {
        cpg.system.set_phase_input(i, 0.3 * (i as f64).sin());
    }
    let moving = |k: f64| Moving { value: 0.5 + 0.1 * k, rate: 0.2 - 0.03 * k, acceleration: -0.1 * k };
    let s = &mut cpg.system;
    for i in 0..s.omega.len() {
        let f = s.read(ParameterSlot::Frequency(i));
        s.write(ParameterSlot::Frequency(i), Moving { value: f, ..moving(i as f64) });
    }
    for e in 0..s.edge_target.len() {
        s.write(ParameterSlot::Weight(e), Moving { value: s.weight(e), ..moving(e as f64) });
        s.write(ParameterSlot::PhaseBias(e), Moving { value: s.phase_bias(e), ..moving(-(e as f64)) });
    }
    for j in 0..s.driver.len() {
        s.write(ParameterSlot::Amplitude(j), moving(j as f64));
        s.write(ParameterSlot::Offset(j), moving(0.5 * j as f64));
    }
    let with_harmonics = s.harmonic_motoneurons.clone();
    for j in with_harmonics {
        s.write(ParameterSlot::HarmonicSin(j as usize, 1), moving(2.0));
        s.write(ParameterSlot::HarmonicCos(j as usize, 0), moving(3.0));
    }
    cpg
}

/// The vectorized kernels give the reference's bits, derivative by derivative
/// and over many steps, whatever the instruction set.
#[test]
fn every_kernel_gives_the_reference_bits() {
    let cpg = mixed_network();
    let x: Vec<f64> = (0..cpg.state.len()).map(|k| 0.37 * k as f64 - 2.0 + 1e3 * (k % 3) as f64).collect();
    let rhs = |kernel: RhsKernel| {
        let mut system = cpg.system.clone();
        system.set_kernel(kernel);
        let mut dx = vec![0.0; x.len()];
        system.rhs(0.3, &x, &mut dx);
        dx.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    };
    let reference = rhs(RhsKernel::Reference);
    assert_eq!(rhs(RhsKernel::Portable), reference);
    assert_eq!(rhs(RhsKernel::Vectorized), reference);
    every_kernel_steps_to_the_reference_bits(&mixed_network(), 600);
}

/// `steps` steps of `cpg` with each kernel end in the same bits.
fn every_kernel_steps_to_the_reference_bits(cpg: &DenseCpg, steps: usize) {
    let run = |kernel: RhsKernel| {
        let mut cpg = cpg.clone();
        cpg.system.set_kernel(kernel);
        let dt = 1.0 / 240.0;
        for k in 0..steps {
            cpg.step(k as f64 * dt, dt).unwrap();
        }
        cpg.state.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    };
    let reference = run(RhsKernel::Reference);
    assert_eq!(run(RhsKernel::Portable), reference);
    assert_eq!(run(RhsKernel::Vectorized), reference);
}

/// Six units coupled all to all: each rhythm neuron has five couplings,
/// its pattern neurons one or two, so the table is two rows deep and the
/// rhythm neurons' other couplings overflow; still the reference's bits.
#[test]
fn overflowing_couplings_keep_the_reference_bits() {
    use crate::network::{NetworkBuilder, UnitBuilder};
    let names: Vec<String> = (0..6).map(|u| format!("u{u}")).collect();
    let mut builder = NetworkBuilder::new("all_to_all");
    for name in &names {
        builder = builder.unit(UnitBuilder::new(name, 3).amplitude(0.4).lag(0.3));
    }
    for (a, first) in names.iter().enumerate() {
        for second in &names[a + 1..] {
            builder = builder.rhythm_coupling(first, second, 5.0 + a as f64, 0.2 * a as f64);
        }
    }
    let spec = builder.build().unwrap();
    let vectorized = DenseCpg::from_graph(&spec.graph());
    let lanes = &vectorized.system.lanes;
    assert_eq!(lanes.width, 2, "{lanes:?}");
    assert!(lanes.len() > lanes.cells(), "some couplings overflow");
    every_kernel_steps_to_the_reference_bits(&vectorized, 480);
}

#[test]
fn harmonics_set_later_enter_the_vectorized_kernel() {
    let mut vectorized = DenseCpg::from_graph(&figure8().graph());
    let mut reference = vectorized.clone();
    reference.system.set_kernel(RhsKernel::Reference);
    let harmonics = [Harmonic { order: 2, sin: 0.2, cos: 0.1 }];
    for cpg in [&mut vectorized, &mut reference] {
        cpg.system.set_harmonics(3, &harmonics);
        cpg.system.set_harmonics(0, &harmonics);
        cpg.system.set_harmonics(3, &[]);
    }
    assert_eq!(vectorized.system.harmonic_motoneurons, [0]);
    let dt = 1.0 / 240.0;
    for k in 0..240 {
        vectorized.step(k as f64 * dt, dt).unwrap();
        reference.step(k as f64 * dt, dt).unwrap();
    }
    assert_eq!(vectorized.state, reference.state);
}

#[test]
fn refuses_an_unstable_step() {
    let mut cpg = DenseCpg::from_graph(&figure8().graph());
    let err = cpg.step(0.0, 0.05).unwrap_err();
    assert!(matches!(err, KernelFault::StepTooLarge { .. }), "{err}");
    assert!(err.to_string().contains("too large"));
    assert!(cpg.step(0.0, 1.0 / 240.0).is_ok());
}
