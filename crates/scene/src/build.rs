//! A validated scene file mapped onto the model: its network through
//! `NetworkBuilder`, its feedback, its body.

use super::*;

/// The network parameter a target names, if it exists in `file`.
pub(crate) fn resolve_target(file: &SceneFile, target: &NamedParameter) -> Option<TransitionTarget> {
    let unit = |name: &str| file.units.iter().position(|u| u.name == name);
    Some(match target {
        NamedParameter::Unit(u, parameter) => {
            TransitionTarget::Unit { unit: unit(u)?, parameter: *parameter }
        }
        NamedParameter::Joint(u, joint, parameter) => {
            let unit = unit(u)?;
            (*joint < file.units[unit].joints).then_some(())?;
            TransitionTarget::Joint { unit, joint: *joint, parameter: *parameter }
        }
        NamedParameter::Coupling(a, b, parameter) => {
            let coupling =
                validate::couplings(file).iter().position(|c| (&c.between.0, &c.between.1) == (a, b))?;
            TransitionTarget::Coupling { coupling, parameter: *parameter }
        }
        NamedParameter::Mask(parameter) => TransitionTarget::Mask { parameter: *parameter },
    })
}

pub(crate) fn harmonics(list: &[HarmonicSettings]) -> Vec<Harmonic> {
    list.iter().map(|h| Harmonic { order: h.order, sin: h.sin, cos: h.cos }).collect()
}

/// Map a validated file onto the network builder.
pub(crate) fn build_network(
    file: &SceneFile,
    name: &str,
) -> Result<NetworkSpec, serpens_model::network::SpecErrors> {
    let mut rng = SplitMix64(file.simulation.seed);
    let random = file.simulation.initial_phases == InitialPhases::Random;
    let mut draw = move || if random { rng.next_unit() * std::f64::consts::TAU } else { 0.0 };
    let rhythm_phases: Vec<f64> =
        file.units.iter().map(|u| u.initial_phase.unwrap_or_else(&mut draw)).collect();
    let mut builder = NetworkBuilder::new(name).mask(file.mask);
    for (unit, rhythm_phase) in file.units.iter().zip(rhythm_phases) {
        let (amplitude, lag, offset) = match unit.shape {
            Some(s) => {
                let wave = SerpenoidShape { a: s.a, b: s.b, c: s.c }.joint_wave(unit.joints);
                (wave.alpha, wave.lag(), wave.gamma)
            }
            None => (unit.amplitude.unwrap_or(0.0), unit.lag.unwrap_or(0.0), unit.offset.unwrap_or(0.0)),
        };
        let desired = DesiredFunction { offset, amplitude, harmonics: harmonics(&unit.harmonics) };
        let mut b = UnitBuilder::new(&unit.name, unit.joints)
            .frequency(unit.frequency)
            .weight(unit.weight)
            .lag(lag)
            .desired(desired.clone())
            .gains(unit.motoneuron)
            .initial_phase(rhythm_phase);
        if unit.drive_weight.is_some() || unit.drive_phase_bias != 0.0 {
            b = b.drive(unit.drive_weight.unwrap_or(unit.weight), unit.drive_phase_bias);
        }
        for k in 0..unit.joints {
            let o = unit.overrides.get(&k);
            let phase = o.and_then(|o| o.initial_phase).unwrap_or_else(&mut draw);
            b = b.joint_initial_phase(k, phase);
            let Some(o) = o else { continue };
            b = b.joint_desired(
                k,
                DesiredFunction {
                    offset: o.offset.unwrap_or(desired.offset),
                    amplitude: o.amplitude.unwrap_or(desired.amplitude),
                    harmonics: o.harmonics.as_deref().map_or_else(|| desired.harmonics.clone(), harmonics),
                },
            );
            if let Some(m) = &o.motoneuron {
                b = b.joint_gains(k, m.over(unit.motoneuron));
            }
            if let Some(f) = o.frequency {
                b = b.joint_frequency(k, f);
            }
            if let Some(w) = o.weight {
                b = b.joint_weight(k, w);
            }
            if let Some(lag) = o.lag {
                b = b.joint_lag(k, lag);
            }
            if o.initial_y.is_some() || o.initial_z.is_some() {
                b = b.joint_initial_state(k, o.initial_y.unwrap_or(0.0), o.initial_z.unwrap_or(0.0));
            }
        }
        builder = builder.unit(b);
    }
    for c in validate::couplings(file) {
        builder = builder.rhythm_coupling(&c.between.0, &c.between.1, c.weight, c.phase_bias);
    }
    for t in &file.transitions {
        let transition = transition(t);
        builder = match &t.target {
            NamedParameter::Unit(u, p) => builder.unit_transition(u, *p, transition),
            NamedParameter::Joint(u, k, p) => builder.joint_transition(u, *k, *p, transition),
            NamedParameter::Coupling(a, b, p) => builder.coupling_transition(a, b, *p, transition),
            NamedParameter::Mask(p) => builder.mask_transition(*p, transition),
        };
    }
    for (i, trigger) in file.triggers.iter().enumerate() {
        let TriggerCondition::HeadEnters(region) = trigger.when;
        builder = builder.trigger(MediumTrigger {
            name: format!("triggers[{i}]"),
            region: resolve_region(file.media[region].region),
            changes: trigger.transitions.iter().map(|t| (t.target.clone(), transition(t))).collect(),
        });
    }
    let (controllers, phase) = resolve_feedback(file);
    for controller in controllers {
        builder = builder.feedback(controller);
    }
    for feedback in phase {
        builder = builder.phase_feedback(feedback);
    }
    builder.build()
}

/// The controllers and phase feedbacks of a validated file.
pub(crate) fn resolve_feedback(file: &SceneFile) -> (Vec<FeedbackSpec>, Vec<PhaseFeedbackSpec>) {
    let mut names = validate::feedback_names(file).into_iter().map(|(name, _)| name);
    let controllers = file
        .feedback
        .iter()
        .zip(names.by_ref())
        .filter_map(|(f, name)| {
            Some(FeedbackSpec {
                name,
                signal: match f.signal {
                    SignalSettings::HoldHeading => FeedbackSignal::Heading { target: None },
                    SignalSettings::Heading(h) => FeedbackSignal::Heading { target: Some(h) },
                    SignalSettings::Target(x, y) => FeedbackSignal::Target { point: [x, y] },
                },
                law: PiLaw {
                    kp: f.kp,
                    ki: f.ki,
                    min: f.min,
                    max: f.max,
                    max_rate: f.max_rate.unwrap_or(f64::INFINITY),
                },
                output: resolve_target(file, &f.output)?,
                period: f.period,
                start: f.start,
            })
        })
        .collect();
    let phase = file
        .phase_feedback
        .iter()
        .zip(names)
        .map(|(f, name)| PhaseFeedbackSpec {
            name,
            signal: f.signal,
            units: f
                .units
                .iter()
                .flatten()
                .filter_map(|n| file.units.iter().position(|u| &u.name == n))
                .collect(),
            sigma: f.sigma,
            time_constant: f.time_constant,
            start: f.start,
        })
        .collect();
    (controllers, phase)
}

/// Joint order, axes and the rest of the body.
pub(crate) fn resolve_body(file: &SceneFile) -> BodySpec {
    let order = validate::joint_order(file);
    let mut seen = vec![0; file.units.len()];
    let joints = order
        .into_iter()
        .map(|unit| {
            let index = seen[unit];
            seen[unit] += 1;
            let axis = match file.units[unit].axis {
                JointAxis::Pitch => serpens_model::body::PITCH_AXIS,
                JointAxis::Yaw => serpens_model::body::YAW_AXIS,
                JointAxis::Vector(x, y, z) => {
                    let n = (x * x + y * y + z * z).sqrt();
                    [x / n, y / n, z / n]
                }
            };
            let names = |e: &&SeriesElasticSettings| {
                e.unit.as_ref().is_none_or(|n| *n == file.units[unit].name)
                    && e.joint.is_none_or(|k| k == index)
            };
            let series_elastic = file
                .body
                .series_elastic
                .iter()
                .rfind(names)
                .map(|e| SeriesElastic { stiffness: e.stiffness, damping: e.damping });
            BodyJoint { unit, index, axis, series_elastic }
        })
        .collect();
    let b = &file.body;
    BodySpec {
        joints,
        link: b.link,
        motor: b.motor,
        joint_limit: b.joint_limit,
        friction: b.friction,
        joint_model: b.joints,
        solver_iterations: b.solver_iterations.unwrap_or(b.joints.default_solver_iterations()),
        pgs_iterations: b.pgs_iterations.unwrap_or(b.joints.default_pgs_iterations()),
    }
}

/// A scene's transition as the model's (its `start` as written).
fn transition(t: &TransitionSettings) -> Transition {
    Transition {
        shape: match t.shape {
            ShapeSettings::Sigmoid => TransitionShape::Sigmoid { steepness: t.steepness },
            ShapeSettings::Smootherstep => TransitionShape::Smootherstep,
            ShapeSettings::Step => TransitionShape::Step,
        },
        start: t.start,
        duration: t.duration,
        to: t.to,
    }
}
