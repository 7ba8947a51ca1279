//! The log lines of parameter transitions: when a transition's nominal start
//! or end falls in a step, one line per unit, parameter, target and
//! duration on `cpg/transitions`.

use std::collections::HashMap;

use bevy_ecs::prelude::*;
use serpens_cpg::prelude::*;

use super::{TIMELINE, Telemetry};
use crate::paths;

/// What a transition moves, for its log line.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct TransitionLabel {
    pub(crate) prefix: Vec<String>,
    pub(crate) unit: String,
    pub(crate) neuron: String,
    pub(crate) parameter: String,
    pub(crate) to: f64,
    /// Nominal duration `D` (0 for a step).
    pub(crate) duration: f64,
    /// Nominal start `t1` (s).
    pub(crate) start: f64,
}

impl Telemetry {
    /// Log the transitions whose nominal start `t1` or end `t1 + D` falls in
    /// the step ending at `t` (the sigmoid moves its parameter, by less than
    /// 1e-15 of the change, somewhat before and after: the scene's times are
    /// the ones a reader looks for). A transition seen for the first time
    /// also counts an instant at the step's start: one issued to start "now"
    /// starts where the last step ended, which no later step would cross.
    pub(super) fn log_transitions(&mut self, world: &mut World, t: f64, dt: f64) {
        let since = std::mem::replace(&mut self.transitions_seen_until, t);
        let query = self.scheduled.get_or_insert_with(|| world.query::<(Entity, &ParameterTransition)>());
        let mut fresh = Vec::new();
        for (entity, transition) in query.iter(world) {
            if self.running.contains_key(&entity) {
                continue;
            }
            fresh.push(entity);
            let Some(network) = self.networks.iter().find(|n| n.names.contains_key(&transition.target))
            else {
                continue;
            };
            let (unit, neuron) = network.names[&transition.target].clone();
            let tr = &transition.transition;
            let instant = matches!(tr.shape, serpens_model::transition::TransitionShape::Step);
            let label = TransitionLabel {
                prefix: network.prefix.clone(),
                unit,
                neuron,
                parameter: parameter_name(transition.parameter, &network.names),
                to: tr.to,
                duration: if instant { 0.0 } else { tr.duration },
                start: tr.start,
            };
            self.running.insert(entity, label);
        }
        // The steps since the last look: `(since, t]`, and `[since, t]` for a fresh transition.
        let tolerance = 1e-9 * dt;
        let crossed = |entity: &Entity, instant: f64| {
            let after = if fresh.contains(entity) {
                since - tolerance <= instant
            } else {
                since < instant - tolerance
            };
            after && instant <= t + tolerance
        };
        let started: Vec<&TransitionLabel> =
            self.running.iter().filter(|(e, l)| crossed(e, l.start)).map(|(_, l)| l).collect();
        let ended: Vec<&TransitionLabel> =
            self.running.iter().filter(|(e, l)| crossed(e, l.start + l.duration)).map(|(_, l)| l).collect();
        if started.is_empty() && ended.is_empty() {
            return;
        }
        let lines: Vec<(Vec<String>, String, rerun::TextLogLevel)> = group_lines(&started, "starts")
            .into_iter()
            .map(|(p, l)| (p, l, rerun::TextLogLevel::INFO.into()))
            .chain(
                group_lines(&ended, "ends")
                    .into_iter()
                    .map(|(p, l)| (p, l, rerun::TextLogLevel::INFO.into())),
            )
            .collect();
        if lines.is_empty() {
            return;
        }
        let stream = self.recording.stream().clone();
        stream.set_duration_secs(TIMELINE, t);
        for (prefix, line, level) in lines {
            let r = stream.log(paths::transitions(&prefix), &rerun::TextLog::new(line).with_level(level));
            self.note(r);
        }
    }
}

/// `"amplitude"`, `"coupling weight from pgl.yaw.2"`, …
fn parameter_name(parameter: NeuronParameter, names: &HashMap<Entity, (String, String)>) -> String {
    let source = |e: &Entity| names.get(e).map_or_else(|| format!("{e}"), |(_, n)| n.clone());
    match parameter {
        NeuronParameter::Frequency => "frequency".into(),
        NeuronParameter::CouplingWeight { source: s } => format!("coupling weight from {}", source(&s)),
        NeuronParameter::CouplingPhaseBias { source: s } => format!("phase bias from {}", source(&s)),
        NeuronParameter::Amplitude => "amplitude".into(),
        NeuronParameter::Offset => "offset".into(),
        NeuronParameter::TimeConstant => "time constant".into(),
        NeuronParameter::Gain => "gain".into(),
        NeuronParameter::HarmonicSin { order } => format!("harmonic {order} sine coefficient"),
        NeuronParameter::HarmonicCos { order } => format!("harmonic {order} cosine coefficient"),
        NeuronParameter::MaskSteepness => "mask steepness".into(),
        NeuronParameter::MaskMidpoint => "mask midpoint".into(),
    }
}

/// One line per (unit, parameter, target, duration): the neurons it moves
/// counted, not listed one by one.
fn group_lines(labels: &[&TransitionLabel], verb: &str) -> Vec<(Vec<String>, String)> {
    let mut groups: Vec<(&TransitionLabel, Vec<&str>)> = Vec::new();
    for l in labels {
        let same = |g: &&TransitionLabel| {
            g.prefix == l.prefix
                && g.unit == l.unit
                && g.parameter == l.parameter
                && g.to.to_bits() == l.to.to_bits()
                && g.duration.to_bits() == l.duration.to_bits()
        };
        match groups.iter_mut().find(|(g, _)| same(g)) {
            Some((_, neurons)) => neurons.push(&l.neuron),
            None => groups.push((l, vec![&l.neuron])),
        }
    }
    let mut lines: Vec<(Vec<String>, String)> = groups
        .into_iter()
        .map(|(l, mut neurons)| {
            neurons.sort_unstable();
            let who = match neurons.as_slice() {
                [one] => one.to_string(),
                many => format!(
                    "{} neurons of unit {} ({} … {})",
                    many.len(),
                    l.unit,
                    many[0],
                    many[many.len() - 1]
                ),
            };
            (
                l.prefix.clone(),
                format!("transition {verb}: {} of {who} → {} over {} s", l.parameter, l.to, l.duration),
            )
        })
        .collect();
    lines.sort();
    lines
}
