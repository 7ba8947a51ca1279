//! The default layout of a serpens recording:
//!
//! ```text
//! ┌──────────────────────────┬───────────────────────────────────────────┐
//! │ robot (3D): follows the  │ RGL ψ = sin θ: every unit, transition bars │
//! │ first robot, finite grid │ PGL ψ · unit …  (one view per unit)        │
//! ├──────────────────────────┤ MNL y · unit …                            │
//! │ network (graph): RGL,    │ joint torques · unit …                    │
//! │ PGL, MNL; w, ϕ on edges  │ metrics (speed, heading, energy, feedback) │
//! └──────────────────────────┴───────────────────────────────────────────┘
//! ```
//!
//! A unit's joints are coloured head to tail along a dark-blue → yellow ramp,
//! so its views need no legend; the RGL view keeps its legend in the top
//! right corner, above the traces (its axis runs to 2.2). With more than
//! three units in all, each layer's per-unit views are tabs. With several
//! networks, one graph view per network; a network of more than
//! `MAX_GRAPH_NEURONS` neurons has none.

use rerun::EntityPath;
use rerun::external::re_sdk_types::blueprint::archetypes::{
    EyeControls3D, ForceCenter, ForceCollisionRadius, ForceLink, ForceManyBody, ForcePosition, LineGrid3D,
    PlotLegend, ScalarAxis, VisibleTimeRanges,
};
use rerun::external::re_sdk_types::blueprint::components::{Corner2D, Eye3DKind, VisibleTimeRange};
use rerun::external::re_sdk_types::datatypes::{self, TimeInt, TimeRange, TimeRangeBoundary};

use super::{NetworkRecorder, TIMELINE};
use crate::blueprint::{Layout, View};
use crate::paths;

/// Time series show the last this many simulated seconds before the cursor.
const WINDOW_SECONDS: f64 = 10.0;

/// Where the 3D eye starts, relative to the middle link (m): in front of
/// and to the right of a robot heading +x, looking down at about 30°.
const EYE_OFFSET: [f32; 3] = [0.3, -1.1, 0.65];

/// The default layout for `networks`; `start` is the first robot's middle
/// link's position at the start (for the eye).
pub(crate) fn default_layout(networks: &[NetworkRecorder], start: Option<[f32; 3]>) -> Layout {
    let mut left = Vec::new();
    if let Some(view) = robot_view(networks, start) {
        left.push(Layout::View(view));
    }
    let graphs: Vec<Layout> = networks
        .iter()
        .filter(|n| n.graph.is_some())
        .map(|n| {
            let name = n.prefix.first().map_or_else(|| "network".to_string(), |p| format!("network {p}"));
            Layout::View(graph_view(name, &paths::graph(&n.prefix)))
        })
        .collect();
    match graphs.len() {
        0 => {}
        1 => left.extend(graphs),
        _ => left.push(Layout::Horizontal(graphs, vec![])),
    }
    if left.is_empty() {
        return time_series(networks);
    }
    let shares = if left.len() == 2 { vec![0.58, 0.42] } else { vec![] };
    let left = Layout::Vertical(left, shares);
    Layout::Horizontal(vec![left, time_series(networks)], vec![0.5, 0.5])
}

/// The 3D view: ground and robots; the eye follows the first robot's links.
fn robot_view(networks: &[NetworkRecorder], start: Option<[f32; 3]>) -> Option<View> {
    let first = networks.iter().find_map(|n| n.tracked_entity())?;
    let mut contents = vec![format!("+ {}/**", paths::ground())];
    contents.extend(networks.iter().map(|n| format!("+ {}/**", paths::path::<&str>(&n.prefix, &["robot"]))));
    let target = start.unwrap_or_default();
    let eye = [target[0] + EYE_OFFSET[0], target[1] + EYE_OFFSET[1], target[2] + EYE_OFFSET[2]];
    Some(
        View::new("3D", "robot", contents)
            .with(
                "EyeControls3D",
                &EyeControls3D::new()
                    .with_kind(Eye3DKind::Orbital)
                    .with_position(eye)
                    .with_look_target(target)
                    .with_eye_up([0.0, 0.0, 1.0])
                    .with_tracking_entity(first.to_string()),
            )
            // The viewer's own grid is endless; the recording draws a finite one.
            .with("LineGrid3D", &LineGrid3D::new().with_visible(false)),
    )
}

/// A network's graph at fixed positions (no forces move the nodes).
fn graph_view(name: String, graph: &EntityPath) -> View {
    let off = datatypes::Bool(false);
    View::new("Graph", name, vec![format!("+ {graph}/**")])
        .with("ForceLink", &ForceLink::new().with_enabled(off))
        .with("ForceManyBody", &ForceManyBody::new().with_enabled(off))
        .with("ForcePosition", &ForcePosition::new().with_enabled(off))
        .with("ForceCollisionRadius", &ForceCollisionRadius::new().with_enabled(off))
        .with("ForceCenter", &ForceCenter::new().with_enabled(off))
}

/// A time series view of `paths`, over the last [`WINDOW_SECONDS`]; `legend`
/// keeps a legend (top right, above `axis`'s traces) instead of none.
fn series_view(name: String, paths: Vec<String>, axis: Option<[f64; 2]>, legend: bool) -> View {
    let seconds = |s: f64| TimeRangeBoundary::CursorRelative(TimeInt((s * 1e9) as i64));
    let range = VisibleTimeRange(datatypes::VisibleTimeRange {
        timeline: TIMELINE.into(),
        range: TimeRange { start: seconds(-WINDOW_SECONDS), end: seconds(0.0) },
    });
    let mut view = View::new("TimeSeries", name, paths.into_iter().map(|p| format!("+ {p}")).collect())
        .with("VisibleTimeRanges", &VisibleTimeRanges::new([range]))
        .with(
            "PlotLegend",
            &PlotLegend::new().with_corner(Corner2D::RightTop).with_visible(datatypes::Bool(legend)),
        );
    if let Some(range) = axis {
        view = view.with("ScalarAxis", &ScalarAxis::new().with_range(datatypes::Range1D(range)));
    }
    view
}

/// The right column: RGL, then per layer one view per unit, then the metrics.
fn time_series(networks: &[NetworkRecorder]) -> Layout {
    let pick = |n: &NetworkRecorder, test: &dyn Fn(&[&str]) -> bool| -> Vec<String> {
        n.scalars
            .iter()
            .filter(|s| test(&s.path.iter().map(|p| p.unescaped_str()).collect::<Vec<_>>()))
            .map(|s| s.path.to_string())
            .collect()
    };
    let several = networks.len() > 1;
    let title = |n: &NetworkRecorder, unit: &str| match (several, n.prefix.first()) {
        (true, Some(p)) => format!("{p} {unit}"),
        _ => unit.to_string(),
    };
    let is = |parts: &[&str], layer: &str, unit: &str, leaf: &str| {
        parts.windows(2).any(|w| w[0] == layer && w[1] == unit) && parts.last() == Some(&leaf)
    };
    let mut rgl = Vec::new();
    for n in networks {
        rgl.extend(pick(n, &|p| p.contains(&"rgl") && p.last() == Some(&"output")));
        rgl.extend(n.units.iter().map(|u| paths::transition_window(&n.prefix, u).to_string()));
    }
    let mut rows = vec![Layout::View(series_view("RGL ψ = sin θ".into(), rgl, Some([-1.15, 2.2]), true))];
    let layers: [(&str, &str, &str, Option<[f64; 2]>); 3] = [
        ("PGL ψ", "pgl", "output", Some([-1.15, 1.3])),
        ("MNL y (rad)", "mnl", "y", None),
        ("torque (N·m)", "joints", "torque", None),
    ];
    let units: usize = networks.iter().map(|n| n.units.len()).sum();
    for (label, layer, leaf, axis) in layers {
        let mut views = Vec::new();
        for n in networks {
            for unit in &n.units {
                let mut paths = pick(n, &|p| is(p, layer, unit, leaf));
                if paths.is_empty() {
                    continue;
                }
                if layer == "pgl" {
                    paths.push(paths::transition_window(&n.prefix, unit).to_string());
                }
                views.push(Layout::View(series_view(
                    format!("{label} · {}", title(n, unit)),
                    paths,
                    axis,
                    false,
                )));
            }
        }
        match views.len() {
            0 => {}
            _ if units > 3 => rows.push(Layout::Tabs(views)),
            _ => rows.push(Layout::Horizontal(views, vec![])),
        }
    }
    let metrics: Vec<Layout> =
        [("COM speed (m/s)", "speed"), ("heading (deg)", "heading"), ("energy (J)", "energy")]
            .into_iter()
            .filter_map(|(name, leaf)| {
                let paths: Vec<String> = networks
                    .iter()
                    .filter(|n| n.has_robot())
                    .map(|n| paths::metric(&n.prefix, leaf).to_string())
                    .collect();
                (!paths.is_empty()).then(|| Layout::View(series_view(name.into(), paths, None, several)))
            })
            .chain(networks.iter().any(NetworkRecorder::has_feedback).then(|| {
                let paths = networks.iter().flat_map(|n| pick(n, &|p| p.contains(&"feedback"))).collect();
                Layout::View(series_view(
                    "feedback (errors in deg, corrections in parameter units, inputs in rad/s)".into(),
                    paths,
                    None,
                    true,
                ))
            }))
            .collect();
    if !metrics.is_empty() {
        rows.push(Layout::Tabs(metrics));
    }
    Layout::Vertical(rows, vec![])
}
