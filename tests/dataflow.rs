//! The ECS dataflow: same numbers as the flat reference path, networks that
//! never interact, and topology changes at run time.

mod common;

use std::f64::consts::{FRAC_PI_2, FRAC_PI_6};

use serpens::model::network::{MaskParameter, ParameterRef, figure8};
use serpens::prelude::*;

const DT: f64 = 1.0 / 240.0;

/// The paper's Sigmoid from `start` over 2 s to `to`.
fn sigmoid(start: f64, to: f64) -> Transition {
    Transition { shape: TransitionShape::Sigmoid { steepness: None }, start, duration: 2.0, to }
}

/// A Smootherstep from `start` over `duration` to `to`.
fn smootherstep(start: f64, duration: f64, to: f64) -> Transition {
    Transition { shape: TransitionShape::Smootherstep, start, duration, to }
}

/// Figure 8 with transitions of every kind of parameter.
fn busy_network() -> NetworkSpec {
    let mut builder = NetworkBuilder::new("busy")
        .unit(UnitBuilder::new("pitch", 3).amplitude(0.3).lag(0.5).joint_desired(
            2,
            DesiredFunction {
                offset: 0.1,
                amplitude: 0.2,
                harmonics: vec![Harmonic { order: 2, sin: 0.05, cos: 0.02 }],
            },
        ))
        .unit(
            UnitBuilder::new("yaw", 4)
                .amplitude(0.6)
                .lag(0.8)
                .gains(DmpGains { tau: 0.5, alpha: 6.0, mode: DmpMode::Filter })
                .joint_weight(2, 50.0)
                .joint_lag(3, -0.4)
                .joint_initial_state(1, 0.2, -0.1),
        )
        .rhythm_coupling("pitch", "yaw", 60.0, 0.7)
        .coupling_transition("pitch", "yaw", CouplingParameter::PhaseBias, sigmoid(3.0, FRAC_PI_2))
        .unit_transition("pitch", UnitParameter::Lag, smootherstep(2.0, 1.5, 1.0))
        .unit_transition("yaw", UnitParameter::Frequency, sigmoid(4.0, 0.5))
        .unit_transition("yaw", UnitParameter::Offset, smootherstep(5.0, 1.5, 0.2))
        .joint_transition("pitch", 1, JointParameter::Amplitude, smootherstep(1.0, 1.5, 0.5))
        .coupling_transition("pitch", "yaw", CouplingParameter::Weight, smootherstep(6.0, 1.5, 30.0));
    // A later transition of the same parameter takes over at its start.
    builder = builder.unit_transition("pitch", UnitParameter::Lag, smootherstep(2.5, 1.5, -0.3));
    schedules(builder).build().unwrap()
}

/// Schedules of several transitions of one parameter: a Sigmoid whose curve
/// moves before an earlier one is over, a Sigmoid after a Smootherstep, and a
/// Step between two steps of dt.
fn schedules(builder: NetworkBuilder) -> NetworkBuilder {
    let step = |start: f64, to: f64| Transition { shape: TransitionShape::Step, start, duration: 1.0, to };
    builder
        // Every parameter of the model a scene can now move.
        .unit_transition("yaw", UnitParameter::RhythmFrequency, smootherstep(2.0, 2.0, 0.4))
        .joint_transition("yaw", 2, JointParameter::Lag, sigmoid(3.0, 1.2))
        .joint_transition("yaw", 3, JointParameter::Weight, smootherstep(1.0, 2.0, 40.0))
        .joint_transition("pitch", 2, JointParameter::HarmonicSin(2), smootherstep(1.5, 2.0, 0.15))
        .joint_transition("pitch", 2, JointParameter::HarmonicCos(2), sigmoid(2.5, -0.1))
        .mask_transition(MaskParameter::Midpoint, smootherstep(0.2, 2.0, 1.5))
        .mask_transition(MaskParameter::Steepness, smootherstep(0.5, 2.0, 4.0))
        .unit_transition("yaw", UnitParameter::Amplitude, sigmoid(7.0, 0.2))
        .unit_transition("yaw", UnitParameter::Amplitude, sigmoid(3.0, 0.55))
        .unit_transition("pitch", UnitParameter::Amplitude, smootherstep(4.0, 2.0, 0.5))
        .unit_transition("pitch", UnitParameter::Amplitude, sigmoid(8.0, 0.15))
        .unit_transition("pitch", UnitParameter::Frequency, step(6.001, 0.4))
}

#[test]
fn every_transition_of_a_schedule_reaches_its_target() {
    let spec = busy_network();
    let mut flat = FlatCpg::new(&spec, DT);
    let amplitude = |flat: &FlatCpg, unit: usize, joint: usize| {
        let motoneuron = spec.motoneuron_index(unit, joint);
        let slot = flat.cpg.system.slot(ParameterRef::Amplitude { motoneuron }).unwrap();
        flat.cpg.system.read(slot)
    };
    let frequency = |flat: &FlatCpg| {
        let neuron = spec.rhythm_index(0);
        flat.cpg.system.slot(ParameterRef::Frequency { neuron }).map(|s| flat.cpg.system.read(s)).unwrap()
    };
    let omega_before = frequency(&flat);
    let mut seen = Vec::new();
    // The last Sigmoid (t1 = 8 s, D = 2 s) sits at its target from 9 + 36/6 = 15 s.
    for n in 1..=(15.0 / DT) as usize {
        flat.step().unwrap();
        let t = n as f64 * DT;
        // The Step at 6.001 s acts from the first boundary after it, 1441·dt =
        // 6.0042 s: not in the step ending there, in the whole step after it.
        if (t - 1441.0 * DT).abs() < 1e-9 || (t - 1442.0 * DT).abs() < 1e-9 {
            seen.push(frequency(&flat));
        }
        if (t - 6.5).abs() < 1e-9 {
            // Yaw: 0.3 → 0.55 from 3 s, not cancelled by the Sigmoid due at 5 s.
            assert!(
                (amplitude(&flat, 1, 0) - 0.55).abs() < 2e-3,
                "yaw A at 6.5 s: {}",
                amplitude(&flat, 1, 0)
            );
            // Pitch: 0.3 → 0.5 by the Smootherstep from 4 s, not stopped by the Sigmoid.
            assert!(
                (amplitude(&flat, 0, 0) - 0.5).abs() < 1e-6,
                "pitch A at 6.5 s: {}",
                amplitude(&flat, 0, 0)
            );
        }
    }
    assert!((amplitude(&flat, 1, 3) - 0.2).abs() < 1e-12);
    assert!((amplitude(&flat, 0, 0) - 0.15).abs() < 1e-12);
    assert_eq!(seen.len(), 2);
    assert_eq!(seen[0], omega_before, "the Step has not acted before 1441·dt");
    assert_eq!(seen[1], 0.4, "the Step acts from 1441·dt");
}

#[test]
fn ecs_and_flat_paths_give_the_same_numbers() {
    let spec = busy_network();
    let mut sim = common::network_sim(&spec, DT);
    let mut flat = FlatCpg::new(&spec, DT);
    let mut worst: f64 = 0.0;
    for _ in 0..(10.0 / DT) as usize {
        sim.step().unwrap();
        flat.step().unwrap();
        let s = sim.snapshot();
        let mut ecs_theta: Vec<f64> = s.units.iter().map(|u| u.rhythm_phase).collect();
        ecs_theta.extend(s.units.iter().flat_map(|u| u.pattern_phases.iter().copied()));
        let ecs_y: Vec<f64> = s.units.iter().flat_map(|u| u.outputs.iter().copied()).collect();
        let ecs_u: Vec<f64> = s.units.iter().flat_map(|u| u.commands.iter().copied()).collect();
        let pairs = ecs_theta
            .iter()
            .zip(flat.cpg.phases())
            .chain(ecs_y.iter().zip(flat.cpg.outputs()))
            .chain(ecs_u.iter().zip(flat.commands()));
        for (a, b) in pairs {
            worst = worst.max((a - b).abs());
        }
    }
    assert!(worst < 1e-12, "largest difference {worst:e}");
}

/// Run `spec` alone for `seconds`.
fn solo(spec: &NetworkSpec, seconds: f64) -> NetworkSnapshot {
    let mut sim = common::network_sim(spec, DT);
    common::record(&mut sim, seconds);
    sim.snapshot()
}

#[test]
fn two_networks_in_one_world_do_not_interact() {
    let a = figure8();
    let b = busy_network();
    let mut sim = common::network_sim(&a, DT);
    let second = spawn_network(sim.world_mut(), &b).unwrap();
    common::record(&mut sim, 8.0);
    let both_a = sim.snapshot();
    let both_b = NetworkSnapshot::read(sim.world_mut(), second).unwrap();
    assert_eq!(both_a, solo(&a, 8.0));
    assert_eq!(both_b, solo(&b, 8.0));
}

#[test]
fn networks_spawned_and_despawned_at_run_time_are_picked_up() {
    let a = figure8();
    let b = busy_network();
    let mut sim = common::network_sim(&a, DT);
    common::record(&mut sim, 2.0);
    // Spawned at t = 2 s: its mask and schedule count from then.
    let late = spawn_network(sim.world_mut(), &b).unwrap();
    common::record(&mut sim, 6.0);
    let reference = solo(&b, 4.0);
    let now = NetworkSnapshot::read(sim.world_mut(), late).unwrap();
    for (x, y) in now.units.iter().zip(&reference.units) {
        for (p, q) in x.pattern_phases.iter().zip(&y.pattern_phases).chain(x.outputs.iter().zip(&y.outputs)) {
            assert!((p - q).abs() < 1e-9, "{p} vs {q}");
        }
        assert!((x.commands[0] - y.commands[0]).abs() < 1e-9);
    }
    // Despawning the first network leaves the second running unchanged.
    // One rebuild for the first spawn, one for the second; none while stepping.
    assert_eq!(sim.world().resource::<CpgKernel>().rebuilds(), 2);
    let first = sim.network(0);
    assert!(despawn_network(sim.world_mut(), first));
    let before = NetworkSnapshot::read(sim.world_mut(), late).unwrap();
    sim.step().unwrap();
    assert!(sim.world().resource::<CpgKernel>().neurons().len() == 2 + 7);
    let after = NetworkSnapshot::read(sim.world_mut(), late).unwrap();
    assert_ne!(before, after);
    assert!(NetworkSnapshot::read(sim.world_mut(), first).is_none());
}

#[test]
fn components_edited_by_hand_are_picked_up() {
    let mut sim = common::network_sim(&figure8(), DT);
    common::record(&mut sim, 5.0);
    let layout = sim.world().get::<NetworkLayout>(sim.network(0)).unwrap().clone();
    let mn = layout.units[0].motoneurons[1];
    sim.world_mut().get_mut::<DesiredOutput>(mn).unwrap().0.amplitude = 2.0 * FRAC_PI_6;
    // A new coupling: unit 2's last PGL neuron now also hears unit 1's last.
    let (listener, source) = (layout.units[1].pattern[1], layout.units[0].pattern[1]);
    sim.world_mut().get_mut::<Couplings>(listener).unwrap().0.push(Coupling {
        source,
        weight: 1.0,
        phase_bias: 0.0,
    });
    common::record(&mut sim, 15.0);
    let s = sim.snapshot();
    let y_des = 2.0 * FRAC_PI_6 * s.units[0].pattern_phases[1].sin();
    assert!((s.units[0].outputs[1] - y_des).abs() < 1e-6);
    assert!(sim.world().resource::<CpgFault>().0.is_none());
}

#[test]
fn a_motoneuron_given_a_new_driver_follows_it() {
    let mut sim = common::network_sim(&figure8(), DT);
    common::record(&mut sim, 5.0);
    let layout = sim.world().get::<NetworkLayout>(sim.network(0)).unwrap().clone();
    // A moving motoneuron of unit 1 is re-driven by unit 2's first PGL neuron.
    let amplitude = |sim: &Simulation, e: Entity| sim.world().get::<DesiredOutput>(e).unwrap().0.amplitude;
    let k = (0..layout.units[0].motoneurons.len())
        .find(|&k| amplitude(&sim, layout.units[0].motoneurons[k]) != 0.0);
    let (k, driver) = (k.expect("a motoneuron that moves"), layout.units[1].pattern[0]);
    let mn = layout.units[0].motoneurons[k];
    let rebuilds = sim.world().resource::<CpgKernel>().rebuilds();
    sim.world_mut().entity_mut(mn).insert(DrivenBy(driver));
    common::record(&mut sim, 15.0);
    // The insertion rebuilt the kernel once; the output tracks the new driver's phase.
    assert_eq!(sim.world().resource::<CpgKernel>().rebuilds(), rebuilds + 1);
    let s = sim.snapshot();
    let desired = sim.world().get::<DesiredOutput>(mn).unwrap().0.clone();
    assert!(desired.amplitude != 0.0 && desired.harmonics.is_empty());
    let y_des = desired.offset + desired.amplitude * s.units[1].pattern_phases[0].sin();
    assert!((s.units[0].outputs[k] - y_des).abs() < 1e-6, "{} vs {y_des}", s.units[0].outputs[k]);
}

#[test]
fn a_pair_lag_and_weight_set_one_pair_of_the_chain() {
    // yaw: Δ = 0.8 for every pair but joint 3's (−0.4); w = 80 but joint 2's pair (50).
    let spec = NetworkBuilder::new("pairs")
        .unit(UnitBuilder::new("yaw", 4).amplitude(0.3).lag(0.8).joint_weight(2, 50.0).joint_lag(3, -0.4))
        .build()
        .unwrap();
    let graph = spec.graph();
    let edge = |into: usize, from: usize| {
        let (i, j) = (spec.pattern_index(0, into), spec.pattern_index(0, from));
        let c = graph.neurons[i].couplings.iter().find(|c| c.source == j).unwrap();
        (c.weight, c.phase_bias)
    };
    assert_eq!(edge(1, 0), (80.0, 0.8));
    assert_eq!(edge(0, 1), (80.0, -0.8));
    assert_eq!(edge(2, 1), (50.0, 0.8));
    assert_eq!(edge(1, 2), (50.0, -0.8));
    assert_eq!(edge(3, 2), (80.0, -0.4));
    assert_eq!(edge(2, 3), (80.0, 0.4));
    // At lock each joint lags the one before it by its pair's Δ.
    let mut flat = FlatCpg::new(&spec, DT);
    for _ in 0..(20.0 / DT) as usize {
        flat.step().unwrap();
    }
    let theta = |k: usize| flat.cpg.phases()[spec.pattern_index(0, k)];
    for (k, lag) in [(1, 0.8), (2, 0.8), (3, -0.4)] {
        let lead = theta(k - 1) - theta(k);
        assert!((lead - lag).abs() < 1e-6, "joint {k} lags joint {} by {lead}, not {lag}", k - 1);
    }
}

#[test]
fn initial_motoneuron_states_and_the_rhythm_frequency_alone() {
    let spec = NetworkBuilder::new("alone")
        .unit(UnitBuilder::new("u", 2).amplitude(0.3).joint_initial_state(1, 0.25, -0.05))
        .unit_transition(
            "u",
            UnitParameter::RhythmFrequency,
            Transition { shape: TransitionShape::Step, start: 0.0, duration: 1.0, to: 0.7 },
        )
        .build()
        .unwrap();
    let mut flat = FlatCpg::new(&spec, DT);
    assert_eq!(flat.cpg.motoneuron_state(1), (0.25, -0.05));
    assert_eq!(flat.cpg.motoneuron_state(0), (0.0, 0.0));
    flat.step().unwrap();
    let read = |flat: &FlatCpg, neuron: usize| {
        flat.cpg.system.read(flat.cpg.system.slot(ParameterRef::Frequency { neuron }).unwrap())
    };
    assert_eq!(read(&flat, spec.rhythm_index(0)), 0.7, "the RGL neuron moved");
    assert_eq!(read(&flat, spec.pattern_index(0, 0)), 0.3, "the PGL neurons did not");
    let mut sim = common::network_sim(&spec, DT);
    let first = sim.snapshot();
    assert_eq!(first.units[0].outputs[1], 0.25, "the ECS starts from y(0) too");
}

#[test]
fn the_mask_follows_its_moving_steepness_and_midpoint() {
    // μ: 1 → 3 s by a Smootherstep over [0.5, 2.5] s; the command is y·σ(κ(t − μ(t))).
    let spec = NetworkBuilder::new("mask")
        .unit(UnitBuilder::new("u", 1).amplitude(0.4))
        .mask_transition(
            MaskParameter::Midpoint,
            Transition { shape: TransitionShape::Smootherstep, start: 0.5, duration: 2.0, to: 3.0 },
        )
        .build()
        .unwrap();
    let mut flat = FlatCpg::new(&spec, DT);
    let mut sim = common::network_sim(&spec, DT);
    let mu = |t: f64| {
        let s = ((t - 0.5) / 2.0).clamp(0.0, 1.0);
        1.0 + 2.0 * s * s * s * (10.0 + s * (6.0 * s - 15.0))
    };
    for n in 1..=(4.0 / DT) as usize {
        flat.step().unwrap();
        sim.step().unwrap();
        let t = n as f64 * DT;
        let (y, _) = flat.cpg.motoneuron_state(0);
        let expected = y * serpens::model::mask::logistic(10.0 * (t - mu(t)));
        assert!(
            (flat.commands()[0] - expected).abs() < 1e-12,
            "at {t}: {} vs {expected}",
            flat.commands()[0]
        );
        let ecs = sim.snapshot().units[0].commands[0];
        assert!((ecs - flat.commands()[0]).abs() < 1e-12, "ECS at {t}: {ecs}");
    }
}

#[test]
fn the_index_read_off_the_layout_is_the_specs_graph_order() {
    // Units of unequal length, so that every offset in the graph order matters.
    let spec = NetworkBuilder::new("uneven")
        .unit(UnitBuilder::new("neck", 1))
        .unit(UnitBuilder::new("pitch", 3))
        .unit(UnitBuilder::new("yaw", 2))
        .rhythm_coupling("pitch", "yaw", 80.0, 0.8)
        .build()
        .unwrap();
    let mut world = World::new();
    let root = spawn_network(&mut world, &spec).unwrap();
    let index = NetworkIndex::of(root, world.get::<NetworkLayout>(root).unwrap(), &spec);
    let graph = spec.graph();
    assert_eq!(index.neurons.len(), graph.neurons.len());
    for (node, &entity) in graph.neurons.iter().zip(&index.neurons) {
        let role = match node.role {
            serpens::model::network::NeuronRole::Rhythm { unit } => {
                (unit, None, world.get::<RhythmNeuron>(entity).map(|r| (r.unit, None)))
            }
            serpens::model::network::NeuronRole::Pattern { unit, joint } => {
                (unit, Some(joint), world.get::<PatternNeuron>(entity).map(|p| (p.unit, Some(p.joint))))
            }
        };
        assert_eq!(Some((role.0, role.1)), role.2, "{:?}", node.role);
    }
    for (node, &entity) in graph.motoneurons.iter().zip(&index.motoneurons) {
        let m = world.get::<Motoneuron>(entity).unwrap();
        assert_eq!((m.unit, m.joint), (node.unit, node.joint));
    }
    // And a parameter resolves to the entity that holds it.
    let (target, _) = index.resolve(ParameterRef::Frequency { neuron: spec.pattern_index(2, 1) });
    assert_eq!(target, world.get::<NetworkLayout>(root).unwrap().pattern("yaw", 1).unwrap());
}
