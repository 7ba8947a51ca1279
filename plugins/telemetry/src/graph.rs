//! The network as a graph (`GraphNodes` + `GraphEdges` at `cpg/graph`):
//! every RGL, PGL and MNL neuron a node, every coupling, drive and actuation
//! a directed edge, laid out by layer — RGL on top, each unit's PGL chain
//! below its rhythm neuron, each motoneuron under its PGL neuron — with the
//! weight `w` and phase bias `ϕ` of every coupling written beside its edge
//! (as small label nodes of the same entity; a mutually coupled pair with
//! `ϕ_ji = −ϕ_ij` gets one label, for the direction from the node laid out first).
//!
//! Live: nodes are coloured by their phase (hue: `θ mod 2π` around the colour
//! wheel; RGL and PGL) or output (blue − 0 white + red, `y` over the largest
//! `|y|` so far; MNL), about ten times per simulated second.

use std::collections::HashMap;

use bevy_ecs::prelude::*;
use rerun::{EntityPath, RecordingStream, TimeColumn};
use serpens_cpg::prelude::*;

use crate::sender::{ColumnSend, TIMELINE, take_column};

/// Node colours are sent at about this rate (per simulated second).
const COLOUR_HZ: f64 = 10.0;

/// Horizontal distance between two joints' nodes, and between units.
const SPACING: f32 = 90.0;

/// Vertical position of each layer: RGL, PGL, MNL.
const ROWS: [f32; 3] = [0.0, 170.0, 300.0];

#[derive(Clone, Copy)]
enum Layer {
    Rhythm,
    Pattern,
    Motor,
}

struct Node {
    entity: Entity,
    layer: Layer,
    id: String,
    label: String,
    position: [f32; 2],
}

/// The label of a coupling (`target` listens to `source`), where it sits and what it says now.
struct EdgeLabel {
    target: Entity,
    source: Entity,
    at: [f32; 2],
    text: String,
    /// The weight and phase bias `text` was written from (their bits): a
    /// label is formatted again only when one of them changed.
    shown: [u64; 2],
}

/// A coupling's weight and phase bias, as [`EdgeLabel::shown`] keeps them.
fn shown(c: &Coupling) -> [u64; 2] {
    [c.weight.to_bits(), c.phase_bias.to_bits()]
}

/// `w 80 ϕ 0.785`: a coupling as its label reads.
fn coupling_text(c: &Coupling) -> String {
    format!("w {} ϕ {:.3}", readable(c.weight), c.phase_bias)
}

/// One network's graph: its static layout and its unsent node colours.
pub(crate) struct NetworkGraph {
    path: EntityPath,
    nodes: Vec<Node>,
    edges: Vec<(usize, usize)>,
    edge_labels: Vec<EdgeLabel>,
    /// Label texts to send: at the first sample, then whenever a coupling changes.
    label_updates: Vec<(f64, Vec<String>)>,
    stride: usize,
    seen: usize,
    largest_output: f64,
    times: Vec<f64>,
    colours: Vec<rerun::Color>,
}

impl NetworkGraph {
    /// The graph of the network laid out by `layout`, sampled at `sample_hz`.
    pub(crate) fn new(world: &World, layout: &NetworkLayout, prefix: &[String], sample_hz: f64) -> Self {
        let mut nodes = Vec::new();
        let mut x = 0.0f32;
        for unit in &layout.units {
            let first = x;
            for (k, (&p, &m)) in unit.pattern.iter().zip(&unit.motoneurons).enumerate() {
                let name = &unit.name;
                let column =
                    [(p, Layer::Pattern, "pgl", "", ROWS[1]), (m, Layer::Motor, "mnl", "y ", ROWS[2])];
                nodes.extend(column.map(|(entity, layer, id, label, row)| Node {
                    entity,
                    layer,
                    id: format!("{id}.{name}.{k}"),
                    label: format!("{label}{name}[{k}]"),
                    position: [x, row],
                }));
                x += SPACING;
            }
            let centre = if unit.pattern.is_empty() { first } else { (first + x - SPACING) / 2.0 };
            nodes.push(Node {
                entity: unit.rhythm,
                layer: Layer::Rhythm,
                id: format!("rgl.{}", unit.name),
                label: format!("RGL {}", unit.name),
                position: [centre, ROWS[0]],
            });
            x += SPACING;
        }
        let index: HashMap<Entity, usize> = nodes.iter().enumerate().map(|(i, n)| (n.entity, i)).collect();
        let mut edges = Vec::new();
        let mut edge_labels = Vec::new();
        for (target, node) in nodes.iter().enumerate() {
            if let Some(driver) = world.get::<DrivenBy>(node.entity).and_then(|d| index.get(&d.0)) {
                edges.push((*driver, target));
            }
            let Some(couplings) = world.get::<Couplings>(node.entity) else { continue };
            for c in &couplings.0 {
                let Some(&source) = index.get(&c.source) else { continue };
                edges.push((source, target));
                let reverse = world.get::<Couplings>(c.source).and_then(|r| r.from_source(node.entity));
                let mutual = reverse.is_some_and(|r| r.weight == c.weight && r.phase_bias == -c.phase_bias);
                if mutual && source > target {
                    continue;
                }
                let (a, b) = (nodes[source].position, node.position);
                // A one-way coupling's label sits nearer its target, off the line.
                let along = if mutual { 0.5 } else { 0.62 };
                // Above a horizontal edge (a chain), beside a slanted one (a drive).
                let lift = if a[1] == b[1] { [0.0, -24.0] } else { [10.0, 0.0] };
                let at = [a[0] + along * (b[0] - a[0]) + lift[0], a[1] + along * (b[1] - a[1]) + lift[1]];
                edge_labels.push(EdgeLabel {
                    target: node.entity,
                    source: c.source,
                    at,
                    text: coupling_text(c),
                    shown: shown(c),
                });
            }
        }
        Self {
            path: crate::paths::graph(prefix),
            nodes,
            edges,
            edge_labels,
            label_updates: Vec::new(),
            stride: (sample_hz / COLOUR_HZ).round().max(1.0) as usize,
            seen: 0,
            largest_output: 1e-9,
            times: Vec::new(),
            colours: Vec::new(),
        }
    }

    /// The layout and the edges (static; the labels follow the couplings, see [`Self::sample`]).
    pub(crate) fn log_static(&self, stream: &RecordingStream) -> rerun::RecordingStreamResult<()> {
        let radius = |n: &Node| match n.layer {
            Layer::Rhythm => 18.0,
            Layer::Pattern => 12.0,
            Layer::Motor => 10.0,
        };
        let labels = (0..self.edge_labels.len()).map(|i| format!("w{i}"));
        stream.log_static(
            self.path.clone(),
            &rerun::GraphNodes::new(self.nodes.iter().map(|n| n.id.clone()).chain(labels))
                .with_positions(
                    self.nodes.iter().map(|n| n.position).chain(self.edge_labels.iter().map(|l| l.at)),
                )
                .with_radii(self.nodes.iter().map(radius).chain(self.edge_labels.iter().map(|_| 0.5)))
                .with_show_labels(true),
        )?;
        stream.log_static(
            self.path.clone(),
            &rerun::GraphEdges::new(
                self.edges.iter().map(|&(a, b)| (self.nodes[a].id.as_str(), self.nodes[b].id.as_str())),
            )
            .with_directed_edges(),
        )?;
        Ok(())
    }

    /// Take the node colours at `t` (every `stride`-th sample), and the
    /// labels when a coupling's weight or bias has changed (a transition).
    pub(crate) fn sample(&mut self, world: &World, t: f64) {
        self.seen += 1;
        if !(self.seen - 1).is_multiple_of(self.stride) {
            return;
        }
        let mut changed = self.seen == 1;
        for label in &mut self.edge_labels {
            let Some(coupling) =
                world.get::<Couplings>(label.target).and_then(|c| c.from_source(label.source))
            else {
                continue;
            };
            if shown(coupling) == label.shown {
                continue;
            }
            label.shown = shown(coupling);
            let text = coupling_text(coupling);
            if text != label.text {
                label.text = text;
                changed = true;
            }
        }
        if changed {
            let texts = self
                .nodes
                .iter()
                .map(|n| n.label.clone())
                .chain(self.edge_labels.iter().map(|l| l.text.clone()));
            self.label_updates.push((t, texts.collect()));
        }
        self.times.push(t);
        for node in &self.nodes {
            let colour = match node.layer {
                Layer::Rhythm | Layer::Pattern => {
                    world.get::<Phase>(node.entity).map_or(GREY, |p| phase_colour(p.0))
                }
                Layer::Motor => world.get::<MotoneuronState>(node.entity).map_or(GREY, |s| {
                    self.largest_output = self.largest_output.max(s.y.abs());
                    output_colour(s.y / self.largest_output)
                }),
            };
            self.colours.push(colour);
        }
        self.colours.extend(self.edge_labels.iter().map(|_| LABEL_GREY));
    }

    /// Move the buffered labels and colours into `sends` (one chunk of colours).
    pub(crate) fn take_sends(&mut self, sends: &mut Vec<ColumnSend>) {
        for (t, labels) in std::mem::take(&mut self.label_updates) {
            let path = self.path.clone();
            sends.push(Box::new(move |stream| {
                stream.set_duration_secs(TIMELINE, t);
                stream.log(path, &rerun::GraphNodes::update_fields().with_labels(labels))
            }));
        }
        if self.times.is_empty() {
            return;
        }
        let times = take_column(&mut self.times);
        let lengths = vec![self.nodes.len() + self.edge_labels.len(); times.len()];
        let (path, colours) = (self.path.clone(), take_column(&mut self.colours));
        sends.push(Box::new(move |stream| {
            stream.send_columns(
                path,
                [TimeColumn::new_duration_secs(TIMELINE, times)],
                rerun::GraphNodes::update_fields().with_colors(colours).columns(lengths)?,
            )
        }));
    }
}

const GREY: rerun::Color = rerun::Color(rerun::datatypes::Rgba32(0x808080ff));
const LABEL_GREY: rerun::Color = rerun::Color(rerun::datatypes::Rgba32(0x969696ff));

/// `θ mod 2π` as a hue (0 red, 2π/3 green, 4π/3 blue), saturated and bright.
pub(crate) fn phase_colour(theta: f64) -> rerun::Color {
    let h = theta.rem_euclid(std::f64::consts::TAU) / std::f64::consts::TAU * 6.0;
    let (s, v) = (0.75, 0.95);
    let f = h - h.floor();
    let (p, q, t) = (v * (1.0 - s), v * (1.0 - s * f), v * (1.0 - s * (1.0 - f)));
    let (r, g, b) = match h as u32 % 6 {
        0 => (v, t, p),
        1 => (q, v, p),
        2 => (p, v, t),
        3 => (p, q, v),
        4 => (t, p, v),
        _ => (v, p, q),
    };
    let byte = |x: f64| (x * 255.0).round() as u8;
    rerun::Color::from_rgb(byte(r), byte(g), byte(b))
}

/// `u ∈ [−1, 1]` as blue (−1) → white (0) → red (+1).
pub(crate) fn output_colour(u: f64) -> rerun::Color {
    let u = if u.is_finite() { u.clamp(-1.0, 1.0) } else { 0.0 };
    let fade = |x: f64| (255.0 * (1.0 - x.abs())).round() as u8;
    if u >= 0.0 {
        rerun::Color::from_rgb(255, fade(u), fade(u))
    } else {
        rerun::Color::from_rgb(fade(u), fade(u), 255)
    }
}

/// A weight as written in a scene: `80`, `2.5`.
fn readable(x: f64) -> String {
    if x.fract() == 0.0 && x.abs() < 1e9 { format!("{x:.0}") } else { format!("{x}") }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phases_go_round_the_colour_wheel_and_outputs_from_blue_to_red() {
        assert_eq!(phase_colour(0.0), rerun::Color::from_rgb(242, 61, 61));
        assert_eq!(phase_colour(std::f64::consts::TAU), phase_colour(0.0));
        let green = phase_colour(std::f64::consts::TAU / 3.0);
        let [r, g, b, _] = green.to_array();
        assert!(g > r && g > b);
        assert_eq!(output_colour(0.0), rerun::Color::from_rgb(255, 255, 255));
        assert_eq!(output_colour(1.0), rerun::Color::from_rgb(255, 0, 0));
        assert_eq!(output_colour(-7.0), rerun::Color::from_rgb(0, 0, 255));
        assert_eq!(output_colour(f64::NAN), rerun::Color::from_rgb(255, 255, 255));
    }
}
