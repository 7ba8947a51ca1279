#![doc = include_str!("../README.md")]
//!
//! # In the code
//!
//! [`RunTable::parse`] reads the CSV; a [`Figure`] draws a choice of panels —
//! the paper's kinds of figure ([`PanelKind`]):
//!
//! - `layers`: RGL outputs `ψ_R = sin θ_R` (thick) and PGL outputs `ψ_P = sin θ_P` (thin), per unit;
//! - `mnl`: MNL outputs `y` (rad), one line per joint, coloured by unit;
//! - `torques`: joint torques (N·m), coloured by unit, or only chosen joints (runs with physics);
//! - `phases`: the phase differences `θ_b − θ_a` of coupled rhythm neurons
//!   (wrapped to ±π) converging to their biases `ϕ` (dashed, when known);
//! - `com`: the COM trajectory on the ground plane (x, y in m), start and end marked.
//!
//! Transition windows `[t1, t1 + D]` are shaded on every time axis. Fonts
//! and lines scale with the figure (from its 1600 × 1000 default) and never
//! drop below a readable size; legends sit in headroom above the data; ticks
//! never read `-0`. [`Figure::png`] writes a PNG, [`Figure::svg`] an SVG.
//!
//! ```
//! use serpens_plot::{Figure, PanelKind, RunTable};
//! let csv = "t,rgl.a.theta,pgl.a.0.theta,mnl.a.0.y,out.a.0\n0,0,0,0,0\n0.5,1,1,0.2,0.1\n1,2,2,0.4,0.3\n";
//! let table = RunTable::parse(csv).unwrap();
//! let png = serpens_plot::render_png(&table, "demo", 800, 600).unwrap();
//! assert_eq!(&png[1..4], b"PNG");
//! let mut figure = Figure::new("demo", 800, 600);
//! figure.panels = vec![PanelKind::Layers, PanelKind::Motoneurons];
//! figure.windows = vec![(0.2, 0.6)];
//! assert!(figure.svg(&table).unwrap().starts_with("<svg"));
//! ```

use std::ops::Range;

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use serpens_model::columns::{self, JointColumn};

mod body_view;
mod draw;
mod figure;
mod progress;
mod table;
#[cfg(test)]
mod tests;
pub use body_view::*;
use draw::*;
pub use figure::*;
pub use progress::*;
pub use table::*;

/// The embedded font (DejaVu Sans), so figures look the same everywhere.
static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// A plotting failure; each kind's message says where.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PlotError {
    /// The CSV is not a run's (line and column named).
    Csv(String),
    /// A panel list that names no panel, or something that is not one.
    Panels(String),
    /// A figure size out of range.
    Size(String),
    /// Drawing or encoding the figure failed.
    Draw(String),
}

impl std::fmt::Display for PlotError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PlotError::Csv(m) | PlotError::Panels(m) | PlotError::Size(m) | PlotError::Draw(m) => {
                f.write_str(m)
            }
        }
    }
}

impl std::error::Error for PlotError {}
