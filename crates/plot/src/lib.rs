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

/// A run's CSV as columns.
#[derive(Clone, Debug, PartialEq)]
pub struct RunTable {
    /// Column names, in file order.
    pub columns: Vec<String>,
    /// Values per column (same order as `columns`).
    pub values: Vec<Vec<f64>>,
}

impl RunTable {
    /// Parse a CSV with a header row; errors name the line and column.
    pub fn parse(text: &str) -> Result<Self, PlotError> {
        let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
        let (_, header) =
            lines.next().ok_or_else(|| PlotError::Csv("empty file: expected a header row".into()))?;
        let columns: Vec<String> = header.split(',').map(|c| c.trim().to_string()).collect();
        if columns.first().map(String::as_str) != Some(columns::TIME) {
            return Err(PlotError::Csv(format!(
                "line 1: expected a serpens run CSV whose first column is `t`, found `{}`",
                columns[0]
            )));
        }
        let mut values = vec![Vec::new(); columns.len()];
        for (i, line) in lines {
            let cells: Vec<&str> = line.split(',').collect();
            if cells.len() != columns.len() {
                return Err(PlotError::Csv(format!(
                    "line {}: {} values, the header has {} columns",
                    i + 1,
                    cells.len(),
                    columns.len()
                )));
            }
            for (c, cell) in cells.iter().enumerate() {
                let v: f64 = cell.trim().parse().map_err(|_| {
                    PlotError::Csv(format!(
                        "line {}, column {} (`{}`): `{cell}` is not a number",
                        i + 1,
                        c + 1,
                        columns[c]
                    ))
                })?;
                values[c].push(v);
            }
        }
        if values[0].len() < 2 {
            return Err(PlotError::Csv("the CSV has fewer than two rows: nothing to plot".into()));
        }
        Ok(Self { columns, values })
    }

    /// The column called `name`.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns.iter().position(|c| c == name).map(|i| self.values[i].as_slice())
    }

    /// Time `t` (s).
    pub fn time(&self) -> &[f64] {
        &self.values[0]
    }

    /// Robot names of a CSV of several robots (whose columns are
    /// `<robot>.rgl.U.theta`, …), in file order; empty for one robot.
    pub fn robots(&self) -> Vec<String> {
        let mut robots: Vec<String> = Vec::new();
        for c in &self.columns {
            if let Some(robot) = columns::robot_of_rhythm_phase(c)
                && !robots.iter().any(|r| r == robot)
            {
                robots.push(robot.to_string());
            }
        }
        robots
    }

    /// The columns of robot `name` of a CSV of several robots, as a table
    /// of one (`t` and its columns, the `<robot>.` prefix taken off);
    /// `None` unless `name` is one of [`Self::robots`].
    pub fn robot(&self, name: &str) -> Option<RunTable> {
        if !self.robots().iter().any(|r| r == name) {
            return None;
        }
        let prefix = format!("{name}.");
        let (columns, values): (Vec<String>, Vec<Vec<f64>>) = self
            .columns
            .iter()
            .zip(&self.values)
            .filter_map(|(c, v)| c.strip_prefix(&prefix).map(|c| (c.to_string(), v.clone())))
            .unzip();
        let columns = std::iter::once(columns::TIME.to_string()).chain(columns).collect();
        let values = std::iter::once(self.values[0].clone()).chain(values).collect();
        Some(RunTable { columns, values })
    }

    /// Unit names in file order (from the `rgl.U.theta` columns).
    pub fn units(&self) -> Vec<String> {
        self.columns.iter().filter_map(|c| columns::rhythm_unit(c).map(String::from)).collect()
    }

    /// The `quantity` columns of unit `unit`, in joint order.
    fn joint_columns(&self, quantity: JointColumn, unit: &str) -> Vec<&[f64]> {
        let mut found: Vec<(usize, &[f64])> = self
            .columns
            .iter()
            .enumerate()
            .filter_map(|(i, c)| Some((quantity.joint_of(c, unit)?, self.values[i].as_slice())))
            .collect();
        found.sort_by_key(|(k, _)| *k);
        found.into_iter().map(|(_, v)| v).collect()
    }
}

/// Values beyond `±PLOT_LIMIT` are drawn at it (the panel's title says so):
/// a diverged column still gives a figure, with finite axes.
const PLOT_LIMIT: f64 = 1e9;

/// One kind of panel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PanelKind {
    /// RGL and PGL outputs `ψ = sin θ`.
    Layers,
    /// MNL outputs `y`.
    Motoneurons,
    /// Joint torques.
    Torques,
    /// Phase differences of coupled rhythm neurons.
    Phases,
    /// The COM path, top view.
    Com,
}

impl PanelKind {
    /// Every kind with its name on the command line.
    pub const NAMES: [(&'static str, PanelKind); 5] = [
        ("layers", PanelKind::Layers),
        ("mnl", PanelKind::Motoneurons),
        ("torques", PanelKind::Torques),
        ("phases", PanelKind::Phases),
        ("com", PanelKind::Com),
    ];

    /// The default figure: layers, MNL, torques, COM.
    pub const DEFAULT: [PanelKind; 4] =
        [PanelKind::Layers, PanelKind::Motoneurons, PanelKind::Torques, PanelKind::Com];

    /// `layers,mnl,…` as kinds; an error names the bad entry and the choices.
    pub fn parse_list(list: &str) -> Result<Vec<PanelKind>, PlotError> {
        let kinds: Result<Vec<PanelKind>, PlotError> = list
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(|name| {
                Self::NAMES.iter().find(|(n, _)| *n == name).map(|(_, k)| *k).ok_or_else(|| {
                    let names: Vec<&str> = Self::NAMES.iter().map(|(n, _)| *n).collect();
                    PlotError::Panels(format!("`{name}` is not a panel (choose from {})", names.join(", ")))
                })
            })
            .collect();
        let kinds = kinds?;
        if kinds.is_empty() {
            return Err(PlotError::Panels("no panels given".into()));
        }
        Ok(kinds)
    }
}

/// A pair of coupled rhythm neurons: the difference `θ_b − θ_a` is drawn,
/// and `bias` (time, value) as its reference (empty when not known).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PhasePair {
    /// Unit whose RGL neuron is subtracted.
    pub a: String,
    /// Unit whose RGL neuron leads by the bias at lock.
    pub b: String,
    /// The bias `ϕ` over time: straight between the points.
    pub bias: Vec<(f64, f64)>,
}

/// A figure of a run: its size, panels and what the scene adds (transition
/// windows, phase biases).
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// Title over the panels.
    pub title: String,
    /// Width and height in pixels, each 200 … 10 000.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The panels, left to right and top to bottom.
    pub panels: Vec<PanelKind>,
    /// Torques only of these joints (`(unit, index)`); `None`: all.
    pub joints: Option<Vec<(String, usize)>>,
    /// Transition windows `(t1, t1 + D)` to shade.
    pub windows: Vec<(f64, f64)>,
    /// Phase differences to draw; empty: every unit against the first.
    pub phase_pairs: Vec<PhasePair>,
}

impl Figure {
    /// A figure of the default panels.
    pub fn new(title: impl Into<String>, width: u32, height: u32) -> Self {
        Self {
            title: title.into(),
            width,
            height,
            panels: PanelKind::DEFAULT.to_vec(),
            joints: None,
            windows: Vec::new(),
            phase_pairs: Vec::new(),
        }
    }

    /// `px` at the default size, scaled with the figure, at least `min`.
    fn size(&self, px: f64, min: f64) -> f64 {
        let scale = (self.width as f64 / 1600.0).min(self.height as f64 / 1000.0);
        (px * scale).max(min).round()
    }

    /// The size and panels are valid, and the embedded font is registered
    /// (both backends lay text out with it).
    fn check(&self) -> Result<(), PlotError> {
        // Registering twice is harmless; the font is valid (tested).
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
            .map_err(|_| PlotError::Draw("the embedded font is unreadable".into()))?;
        let (w, h) = (self.width, self.height);
        if !(200..=10_000).contains(&w) || !(200..=10_000).contains(&h) {
            return Err(PlotError::Size(format!(
                "figure size {w}×{h}: each side must be 200 … 10000 pixels"
            )));
        }
        if self.panels.is_empty() {
            return Err(PlotError::Panels("no panels given".into()));
        }
        Ok(())
    }

    /// The figure as a PNG.
    pub fn png(&self, table: &RunTable) -> Result<Vec<u8>, PlotError> {
        self.check()?;
        let mut pixels = vec![255u8; self.width as usize * self.height as usize * 3];
        {
            let root = BitMapBackend::with_buffer(&mut pixels, (self.width, self.height)).into_drawing_area();
            self.draw(&root, table)?;
        }
        encode_png(&pixels, self.width, self.height)
    }

    /// The figure as an SVG document (text as `<text>` in DejaVu Sans, else sans-serif).
    pub fn svg(&self, table: &RunTable) -> Result<String, PlotError> {
        self.check()?;
        let mut out = String::new();
        {
            let root = SVGBackend::with_string(&mut out, (self.width, self.height)).into_drawing_area();
            self.draw(&root, table)?;
        }
        Ok(out.replace("font-family=\"sans-serif\"", "font-family=\"DejaVu Sans, sans-serif\""))
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        table: &RunTable,
    ) -> Result<(), PlotError> {
        root.fill(&WHITE).map_err(draw_err)?;
        let root = root.titled(&self.title, ("sans-serif", self.size(28.0, 14.0))).map_err(draw_err)?;
        let n = self.panels.len();
        let (rows, cols) = match n {
            1 => (1, 1),
            2 => (1, 2),
            3 | 4 => (2, 2),
            _ => (n.div_ceil(3), 3),
        };
        let areas = root.split_evenly((rows, cols));
        let t = table.time();
        // The time axis of the finite times (a corrupted CSV may hold any value).
        let t_range = span(t.iter().map(|v| v.clamp(-PLOT_LIMIT, PLOT_LIMIT)));
        for (kind, area) in self.panels.iter().zip(&areas) {
            let style = self.style();
            match kind {
                PanelKind::Layers => {
                    let lines = self.layer_lines(table);
                    let ψ = TimePanel {
                        title: "RGL and PGL outputs ψ = sin θ",
                        x_label: "t (s)",
                        y_label: "ψ",
                        lines: &lines,
                    };
                    self.time_panel(area, &style, &ψ, t_range.clone())?;
                }
                PanelKind::Motoneurons => {
                    let lines = self.joint_lines(table, JointColumn::Output, None);
                    let y = TimePanel {
                        title: "MNL outputs y",
                        x_label: "t (s)",
                        y_label: "y (rad)",
                        lines: &lines,
                    };
                    self.time_panel(area, &style, &y, t_range.clone())?;
                }
                PanelKind::Torques => {
                    let lines = self.joint_lines(table, JointColumn::Torque, self.joints.as_deref());
                    let torques = TimePanel {
                        title: "Joint torques",
                        x_label: "t (s)",
                        y_label: "torque (N·m)",
                        lines: &lines,
                    };
                    self.time_panel(area, &style, &torques, t_range.clone())?;
                }
                PanelKind::Phases => {
                    let lines = self.phase_lines(table);
                    let title = "RGL phase differences θ_b − θ_a (dashed: bias ϕ)";
                    let phases = TimePanel { title, x_label: "t (s)", y_label: "Δθ (rad)", lines: &lines };
                    self.time_panel(area, &style, &phases, t_range.clone())?;
                }
                PanelKind::Com => self.trajectory(area, &style, table)?,
            }
        }
        root.present().map_err(draw_err)
    }

    /// Font sizes and line widths at this figure's size.
    fn style(&self) -> Style {
        Style {
            caption: self.size(22.0, 12.0),
            labels: self.size(15.0, 10.0),
            axis: self.size(17.0, 11.0),
            margin: self.size(12.0, 4.0) as u32,
            x_area: self.size(42.0, 30.0) as u32,
            y_area: self.size(64.0, 34.0) as u32,
        }
    }

    fn layer_lines(&self, table: &RunTable) -> Vec<Line> {
        let t = table.time();
        let mut lines = Vec::new();
        let thin = self.size(1.0, 1.0) as u32;
        for (u, name) in table.units().iter().enumerate() {
            let c = unit_colour(u);
            for (k, theta) in table.joint_columns(JointColumn::PatternPhase, name).into_iter().enumerate() {
                let label =
                    (k == 0).then(|| format!("{} (thin)", JointColumn::PatternPhase.unit_label(name)));
                lines.push(line(t, theta.iter().map(|v| v.sin()), lighter(c), thin, label));
            }
            if let Some(theta) = table.column(&columns::rhythm_phase(name)) {
                let label = Some(format!("rgl.{name} (thick)"));
                lines.push(line(t, theta.iter().map(|v| v.sin()), c, 3 * thin, label));
            }
        }
        lines
    }

    /// One line per joint of every unit (or of `only`), coloured by unit.
    fn joint_lines(
        &self,
        table: &RunTable,
        quantity: JointColumn,
        only: Option<&[(String, usize)]>,
    ) -> Vec<Line> {
        let t = table.time();
        let width = self.size(1.0, 1.0) as u32;
        let mut lines = Vec::new();
        for (u, name) in table.units().iter().enumerate() {
            for (k, v) in table.joint_columns(quantity, name).into_iter().enumerate() {
                let label = match only {
                    Some(joints) if !joints.iter().any(|(un, j)| un == name && *j == k) => continue,
                    Some(_) => Some(format!("{name}[{k}]")),
                    None => (k == 0).then(|| quantity.unit_label(name)),
                };
                let colour = if only.is_some() { unit_colour(lines.len()) } else { unit_colour(u) };
                lines.push(line(
                    t,
                    v.iter().copied(),
                    colour,
                    width.max(if only.is_some() { 2 } else { 1 }),
                    label,
                ));
            }
        }
        lines
    }

    /// `θ_b − θ_a` wrapped to `(−π, π]` per pair, and its bias dashed.
    fn phase_lines(&self, table: &RunTable) -> Vec<Line> {
        let t = table.time();
        let units = table.units();
        let pairs: Vec<PhasePair> = if self.phase_pairs.is_empty() {
            units
                .iter()
                .skip(1)
                .map(|b| PhasePair { a: units[0].clone(), b: b.clone(), bias: vec![] })
                .collect()
        } else {
            self.phase_pairs.clone()
        };
        let width = self.size(2.0, 1.0) as u32;
        let mut lines = Vec::new();
        for (i, pair) in pairs.iter().enumerate() {
            let (Some(a), Some(b)) = (
                table.column(&columns::rhythm_phase(&pair.a)),
                table.column(&columns::rhythm_phase(&pair.b)),
            ) else {
                continue;
            };
            let colour = unit_colour(i);
            let difference = a.iter().zip(b).map(|(a, b)| wrap(b - a));
            lines.push(line(t, difference, colour, width, Some(format!("θ_{} − θ_{}", pair.b, pair.a))));
            if !pair.bias.is_empty() {
                let (xs, ys): (Vec<f64>, Vec<f64>) = pair.bias.iter().copied().unzip();
                let label = Some(format!("ϕ {}–{}", pair.a, pair.b));
                let mut bias = line(&xs, ys, RGBColor(40, 40, 40), width.div_ceil(2), label);
                bias.dashed = true;
                lines.push(bias);
            }
        }
        lines
    }

    /// A time-series panel (or the same box with a note when it has no lines).
    fn time_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        style: &Style,
        panel: &TimePanel,
        x: Range<f64>,
    ) -> Result<(), PlotError> {
        let lines = panel.lines;
        let y = span(lines.iter().flat_map(|l| l.values.iter().map(|p| p.1)));
        // Headroom above the data for the legend: its entries' height in pixels
        // as a share of the plot's (at most two thirds of it).
        let entries = lines.iter().filter(|l| l.label.is_some()).count();
        let share = style.legend_share(area.dim_in_pixel().1, entries);
        let y = y.start..(y.end + (y.end - y.start) * share / (1.0 - share));
        let title = match lines.iter().any(|l| l.clipped) {
            true => format!("{} (values beyond ±{PLOT_LIMIT:e} clipped)", panel.title),
            false => panel.title.to_string(),
        };
        let mut chart = chart_on(area, style, &title, x.clone(), y.clone())?;
        mesh(&mut chart, style, panel.x_label, panel.y_label)?;
        self.shade_windows(&mut chart, &x, &y)?;
        if lines.is_empty() {
            let (w, h) = area.dim_in_pixel();
            let note = Text::new(
                "not in this run (--no-physics)",
                (w as i32 / 3, h as i32 / 2),
                ("sans-serif", style.axis),
            );
            area.draw(&note).map_err(draw_err)?;
            return Ok(());
        }
        let (x_lo, x_hi) = (x.start.min(x.end), x.start.max(x.end));
        let (y_lo, y_hi) = (y.start.min(y.end), y.start.max(y.end));
        for l in lines {
            // Points outside the axes are drawn on their edge: plotters maps every
            // point to pixels, and one far outside would overflow the mapping.
            let inside: Vec<(f64, f64)> =
                l.values.iter().map(|&(px, py)| (px.clamp(x_lo, x_hi), py.clamp(y_lo, y_hi))).collect();
            let colour = l.colour;
            let stroke = ShapeStyle::from(&colour).stroke_width(l.width);
            let series = if l.dashed {
                let dash = style.labels as u32 / 2 + 2;
                chart.draw_series(DashedLineSeries::new(inside, dash, dash, stroke)).map_err(draw_err)?
            } else {
                chart.draw_series(polyline(&inside, stroke)).map_err(draw_err)?
            };
            if let Some(label) = &l.label {
                let key = style.labels as i32;
                series
                    .label(label.clone())
                    .legend(move |(x, y)| PathElement::new([(x, y), (x + key, y)], colour.stroke_width(3)));
            }
        }
        legend(&mut chart, style)
    }

    /// Shade the transition windows (a line for a step, `D = 0`).
    fn shade_windows<'a, DB: DrawingBackend + 'a>(
        &self,
        chart: &mut Chart<'a, DB>,
        x: &Range<f64>,
        y: &Range<f64>,
    ) -> Result<(), PlotError> {
        let shade = RGBColor(255, 222, 173);
        for &(start, end) in &self.windows {
            let (s, e) = (start.clamp(x.start, x.end), end.clamp(x.start, x.end));
            if end < x.start || start > x.end {
                continue;
            }
            if e - s < (x.end - x.start) * 2e-3 {
                let width = self.size(2.0, 1.0) as u32;
                chart
                    .draw_series([PathElement::new([(s, y.start), (s, y.end)], shade.stroke_width(width))])
                    .map_err(draw_err)?;
            } else {
                chart
                    .draw_series([Rectangle::new([(s, y.start), (e, y.end)], shade.mix(0.6).filled())])
                    .map_err(draw_err)?;
            }
        }
        Ok(())
    }

    /// The COM path on the ground plane with equal scales on both axes.
    fn trajectory<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        style: &Style,
        table: &RunTable,
    ) -> Result<(), PlotError> {
        let title = "COM trajectory (top view)";
        let path = match (table.column(columns::COM[0]), table.column(columns::COM[1])) {
            (Some(x), Some(y)) => {
                line(x, y.iter().copied(), RGBColor(60, 60, 60), self.size(2.0, 1.0) as u32, None)
            }
            _ => line(&[], [], BLACK, 1, None),
        };
        if path.values.is_empty() {
            let mut chart = chart_on(area, style, title, -1.0..1.0, -1.0..1.0)?;
            mesh(&mut chart, style, "x (m)", "y (m)")?;
            let (w, h) = area.dim_in_pixel();
            let note = Text::new(
                "not in this run (--no-physics)",
                (w as i32 / 3, h as i32 / 2),
                ("sans-serif", style.axis),
            );
            return area.draw(&note).map_err(draw_err);
        }
        let (x, y) = (span(path.values.iter().map(|p| p.0)), span(path.values.iter().map(|p| p.1)));
        // Equal aspect: widen the shorter side to the pixel ratio of the plotting area.
        let (w, h) = area.dim_in_pixel();
        let inner = |side: u32, label: u32| side.saturating_sub(label + 2 * style.margin).max(1) as f64;
        let ratio = inner(w, style.y_area) / inner(h, style.x_area + style.caption as u32);
        // The data below the legend (three entries), the whole box at the area's aspect.
        let below = 1.0 - style.legend_share(h, 3);
        let (data_w, data_h) = (x.end - x.start, y.end - y.start);
        let height = (data_h / below).max(data_w / ratio);
        let half_w = height * ratio / 2.0;
        let cx = (x.start + x.end) / 2.0;
        let y_lo = y.start - (below * height - data_h) / 2.0;
        let y_range = y_lo..(y_lo + height);
        let mut chart = chart_on(area, style, title, (cx - half_w)..(cx + half_w), y_range)?;
        mesh(&mut chart, style, "x (m)", "y (m)")?;
        let key = style.labels as i32;
        let stroke = ShapeStyle::from(&path.colour).stroke_width(path.width);
        chart.draw_series(polyline(&path.values, stroke)).map_err(draw_err)?.label("COM path").legend(
            move |(x, y)| PathElement::new([(x, y), (x + key, y)], RGBColor(60, 60, 60).stroke_width(3)),
        );
        let (first, last) = (path.values[0], path.values[path.values.len() - 1]);
        let dot = (style.labels / 2.5).max(3.0) as i32;
        for (point, colour, label) in [(first, GREEN, "start"), (last, RED, "end")] {
            chart
                .draw_series([Circle::new(point, dot, colour.filled())])
                .map_err(draw_err)?
                .label(label)
                .legend(move |(x, y)| Circle::new((x + key / 2, y), dot, colour.filled()));
        }
        legend(&mut chart, style)
    }
}

/// Draw the default panels of `table` as a `width × height` PNG titled `title`.
pub fn render_png(table: &RunTable, title: &str, width: u32, height: u32) -> Result<Vec<u8>, PlotError> {
    Figure::new(title, width, height).png(table)
}

/// A chart of a search's progress as a `width × height` PNG: one line per
/// `(label, values)`, value `i` drawn at `x[i]` (e.g. the best score so far
/// and each generation's mean against the generation).
pub fn progress_png(
    title: &str,
    (x_label, y_label): (&str, &str),
    x: &[f64],
    series: &[(String, Vec<f64>)],
    (width, height): (u32, u32),
) -> Result<Vec<u8>, PlotError> {
    let figure = Figure { panels: vec![PanelKind::Com], ..Figure::new(title, width, height) };
    figure.check()?;
    let style = figure.style();
    let thick = figure.size(3.0, 2.0) as u32;
    let lines: Vec<Line> = series
        .iter()
        .enumerate()
        .map(|(i, (label, values))| {
            line(x, values.iter().copied(), unit_colour(i), thick, Some(label.clone()))
        })
        .collect();
    let mut pixels = vec![255u8; width as usize * height as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let panel = TimePanel { title, x_label, y_label, lines: &lines };
        figure.time_panel(&root, &style, &panel, span(x.iter().copied()))?;
        root.present().map_err(draw_err)?;
    }
    encode_png(&pixels, width, height)
}

/// One line of a panel.
struct Line {
    /// Finite points only, each coordinate within `±PLOT_LIMIT`.
    values: Vec<(f64, f64)>,
    /// Whether some value was beyond `±PLOT_LIMIT`.
    clipped: bool,
    colour: RGBColor,
    width: u32,
    dashed: bool,
    /// Legend entry (one per unit, not per joint).
    label: Option<String>,
}

fn line(
    xs: &[f64],
    ys: impl IntoIterator<Item = f64>,
    colour: RGBColor,
    width: u32,
    label: Option<String>,
) -> Line {
    let mut clipped = false;
    let mut clip = |v: f64| {
        clipped |= v.abs() > PLOT_LIMIT;
        v.clamp(-PLOT_LIMIT, PLOT_LIMIT)
    };
    let values = xs
        .iter()
        .copied()
        .zip(ys)
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .map(|(x, y)| (clip(x), clip(y)))
        .collect();
    Line { values, clipped, colour, width, dashed: false, label }
}

/// A line through `points`: one path when it is thin, else one path per
/// segment — plotters joins the segments of a wide path with mitres, which
/// spike far out of the axes where a noisy trace turns sharply.
fn polyline(points: &[(f64, f64)], stroke: ShapeStyle) -> Vec<PathElement<(f64, f64)>> {
    if stroke.stroke_width <= 1 || points.len() < 3 {
        return vec![PathElement::new(points.to_vec(), stroke)];
    }
    points.windows(2).map(|w| PathElement::new(w.to_vec(), stroke)).collect()
}

/// A time panel's title, y axis and lines.
struct TimePanel<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    lines: &'a [Line],
}

/// Font sizes (px) and line widths at a figure's size.
struct Style {
    caption: f64,
    labels: f64,
    axis: f64,
    margin: u32,
    x_area: u32,
    y_area: u32,
}

impl Style {
    /// The share of a panel `height` pixels high that a legend of `entries`
    /// takes from the top of its plot (at most two thirds).
    fn legend_share(&self, height: u32, entries: usize) -> f64 {
        let plot =
            (height as f64 - self.x_area as f64 - 1.6 * self.caption - 2.0 * self.margin as f64).max(1.0);
        ((entries as f64 * 1.25 * self.labels + self.margin as f64) / plot).min(0.66)
    }
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

fn chart_on<'a, DB: DrawingBackend + 'a>(
    area: &'a DrawingArea<DB, Shift>,
    style: &Style,
    title: &str,
    x: Range<f64>,
    y: Range<f64>,
) -> Result<Chart<'a, DB>, PlotError> {
    ChartBuilder::on(area)
        .caption(title, ("sans-serif", style.caption))
        .margin(style.margin)
        .x_label_area_size(style.x_area)
        .y_label_area_size(style.y_area)
        .build_cartesian_2d(x, y)
        .map_err(draw_err)
}

fn mesh<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    style: &Style,
    x: &str,
    y: &str,
) -> Result<(), PlotError> {
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let (x_step, y_step) = ((xr.end - xr.start) / 10.0, (yr.end - yr.start) / 10.0);
    chart
        .configure_mesh()
        .x_desc(x)
        .y_desc(y)
        .x_label_formatter(&|v| tick(*v, x_step))
        .y_label_formatter(&|v| tick(*v, y_step))
        .label_style(("sans-serif", style.labels))
        .axis_desc_style(("sans-serif", style.axis))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(draw_err)
}

/// A tick label with as many decimals as a step of `step` needs, never `-0`.
fn tick(v: f64, step: f64) -> String {
    let decimals =
        if step > 0.0 && step.is_finite() { (-step.log10().floor()).clamp(0.0, 9.0) as usize } else { 2 };
    let text = format!("{v:.decimals$}");
    if text.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') { "0".into() } else { text }
}

/// The legend box, upper right (in the headroom the panel keeps for it).
fn legend<'a, DB: DrawingBackend + 'a>(chart: &mut Chart<'a, DB>, style: &Style) -> Result<(), PlotError> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .label_font(("sans-serif", style.labels))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(draw_err)
}

/// `x` wrapped to `(−π, π]`.
fn wrap(x: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    let w = x - tau * (x / tau).round();
    if w <= -std::f64::consts::PI { w + tau } else { w }
}

/// Unit colours: distinct, readable on white.
const UNIT_COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

fn unit_colour(u: usize) -> RGBColor {
    UNIT_COLOURS[u % UNIT_COLOURS.len()]
}

/// The colour halfway to white (PGL lines under their unit's RGL line).
fn lighter(c: RGBColor) -> RGBColor {
    let half = |v: u8| v + (255 - v) / 2;
    RGBColor(half(c.0), half(c.1), half(c.2))
}

/// `[lo, hi]` of the finite values, widened a little (and never empty).
fn span(values: impl Iterator<Item = f64>) -> Range<f64> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return -1.0..1.0;
    }
    let pad = ((hi - lo) * 0.05).max(1e-3);
    (lo - pad)..(hi + pad)
}

fn draw_err<E: std::fmt::Debug>(e: E) -> PlotError {
    PlotError::Draw(format!("drawing failed: {e:?}"))
}

/// RGB8 pixels as a PNG file.
fn encode_png(pixels: &[u8], width: u32, height: u32) -> Result<Vec<u8>, PlotError> {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let fail = |e: png::EncodingError| PlotError::Draw(format!("PNG encoding failed: {e}"));
    let mut writer = encoder.write_header().map_err(fail)?;
    writer.write_image_data(pixels).map_err(fail)?;
    writer.finish().map_err(fail)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    /// A run of two units over 2 s, with physics columns.
    fn two_units() -> RunTable {
        let mut csv = String::from(
            "t,rgl.a.theta,rgl.b.theta,pgl.a.0.theta,mnl.a.0.y,out.a.0,joint.a.0.angle,joint.a.0.torque,com.x,com.y,com.z,heading\n",
        );
        for i in 0..200 {
            let t = i as f64 * 0.01;
            let lag = 0.8 * (1.0 - (-3.0 * t).exp());
            csv += &format!(
                "{t},{},{},{},{},0,0,{},{},{},0.01,0\n",
                6.0 * t,
                6.0 * t + lag,
                6.0 * t - 0.3,
                (6.0 * t).sin(),
                (3.0 * t).cos(),
                t * 0.1,
                (t * 3.0).sin() * 0.05
            );
        }
        RunTable::parse(&csv).unwrap()
    }

    /// How many pixel rows the figure's title spans (its dark text, from the top).
    fn title_height(png: &[u8]) -> usize {
        let mut reader = png::Decoder::new(std::io::Cursor::new(png)).read_info().unwrap();
        let mut pixels = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut pixels).unwrap();
        let (w, h) = (info.width as usize, info.height as usize);
        let dark = |y: usize| (w / 4..3 * w / 4).any(|x| pixels[(y * w + x) * 3] < 100);
        // The first block of text rows from the top (a gap of 3 blank rows ends it).
        let first = (0..h).find(|&y| dark(y)).expect("a title");
        let mut last = first;
        while last + 3 < h && (last + 1..=last + 3).any(dark) {
            last += (last + 1..=last + 3).find(|&y| dark(y)).unwrap() - last;
        }
        last - first + 1
    }

    #[test]
    fn text_scales_with_the_figure_and_stays_readable_at_the_smallest() {
        let table = two_units();
        let height = |w, h| title_height(&Figure::new("Sidewinding", w, h).png(&table).unwrap());
        let (small, default, large) = (height(200, 200), height(1600, 1000), height(3200, 2000));
        // "S" and "g" span ascender to descender: about 0.9 of the font size.
        assert!(small >= 11, "title {small} px high at 200 × 200");
        assert!((22..=30).contains(&default), "title {default} px high at 1600 × 1000");
        assert!((2 * default).abs_diff(large) <= 3, "{large} px at 3200 × 2000, {default} at 1600 × 1000");
    }

    #[test]
    fn an_svg_figure_parses_and_holds_its_text() {
        let mut figure = Figure::new("two units", 900, 600);
        figure.panels = PanelKind::parse_list("layers,phases,com").unwrap();
        let svg = figure.svg(&two_units()).unwrap();
        let doc = roxmltree::Document::parse(&svg).expect("well-formed SVG");
        assert_eq!(doc.root_element().tag_name().name(), "svg");
        let texts: Vec<&str> =
            doc.descendants().filter(|n| n.has_tag_name("text")).filter_map(|n| n.text()).collect();
        for expected in
            ["two units", "RGL and PGL outputs ψ = sin θ", "COM trajectory (top view)", "θ_b − θ_a"]
        {
            assert!(texts.iter().any(|t| t.contains(expected)), "{expected} in {texts:?}");
        }
    }

    #[test]
    fn transition_windows_are_shaded_and_biases_dashed() {
        let mut figure = Figure::new("t", 800, 500);
        figure.panels = vec![PanelKind::Phases];
        let plain = figure.png(&two_units()).unwrap();
        figure.windows = vec![(0.5, 1.0)];
        figure.phase_pairs =
            vec![PhasePair { a: "a".into(), b: "b".into(), bias: vec![(0.0, 0.8), (2.0, 0.8)] }];
        let marked = figure.png(&two_units()).unwrap();
        let shade = |png: &[u8]| {
            let mut reader = png::Decoder::new(std::io::Cursor::new(png)).read_info().unwrap();
            let mut pixels = vec![0; reader.output_buffer_size().unwrap()];
            reader.next_frame(&mut pixels).unwrap();
            pixels
                .chunks(3)
                .filter(|p| p[0] == 255 && (228..=240).contains(&p[1]) && (195..=215).contains(&p[2]))
                .count()
        };
        assert_eq!(shade(&plain), 0);
        // A quarter of the time axis of a 800 × 500 panel.
        assert!(shade(&marked) > 20_000, "{} shaded pixels", shade(&marked));
        let svg = figure.svg(&two_units()).unwrap();
        assert!(svg.contains("ϕ a–b"), "the bias has a legend entry");
    }

    #[test]
    fn ticks_never_read_minus_zero_and_phases_wrap() {
        assert_eq!(tick(-0.0, 0.1), "0");
        assert_eq!(tick(-0.0004, 0.1), "0");
        assert_eq!(tick(0.25, 0.05), "0.25");
        assert_eq!(tick(-1.5, 0.5), "-1.5");
        assert_eq!(tick(12.0, 2.0), "12");
        assert!((wrap(7.0) - (7.0 - std::f64::consts::TAU)).abs() < 1e-12);
        assert_eq!(wrap(-std::f64::consts::PI), std::f64::consts::PI);
    }

    #[test]
    fn panel_lists_name_the_bad_entry() {
        assert_eq!(PanelKind::parse_list("layers, com").unwrap(), [PanelKind::Layers, PanelKind::Com]);
        let e = PanelKind::parse_list("layers,torque").unwrap_err().to_string();
        assert_eq!(e, "`torque` is not a panel (choose from layers, mnl, torques, phases, com)");
        assert!(PanelKind::parse_list(" , ").is_err());
    }

    #[test]
    fn a_csv_of_several_robots_splits_into_one_table_each() {
        let csv = "t,a.rgl.u.theta,a.com.x,b.rgl.u.theta,b.com.x\n0,0,1,0,5\n1,2,3,4,6\n";
        let table = RunTable::parse(csv).unwrap();
        assert_eq!(table.robots(), ["a", "b"]);
        let b = table.robot("b").unwrap();
        assert_eq!(b.columns, ["t", "rgl.u.theta", "com.x"]);
        assert_eq!(b.column("com.x").unwrap(), [5.0, 6.0]);
        assert_eq!(b.units(), ["u"]);
        assert!(table.robot("c").is_none());
        let one = RunTable::parse("t,rgl.u.theta\n0,0\n1,1\n").unwrap();
        assert!(one.robots().is_empty(), "a run of one robot has no prefixes");
    }

    use super::*;

    #[test]
    fn malformed_csv_errors_name_the_line_and_column() {
        assert_eq!(
            RunTable::parse("").unwrap_err(),
            PlotError::Csv("empty file: expected a header row".into())
        );
        assert!(RunTable::parse("x,y\n1,2\n").unwrap_err().to_string().contains("first column is `t`"));
        let e = RunTable::parse("t,rgl.a.theta\n0,0\n1,abc\n").unwrap_err().to_string();
        assert_eq!(e, "line 3, column 2 (`rgl.a.theta`): `abc` is not a number");
        let e = RunTable::parse("t,rgl.a.theta\n0,0\n1\n").unwrap_err().to_string();
        assert_eq!(e, "line 3: 1 values, the header has 2 columns");
        assert!(RunTable::parse("t\n0\n").unwrap_err().to_string().contains("fewer than two rows"));
    }

    #[test]
    fn joint_columns_come_in_joint_order() {
        let t =
            RunTable::parse("t,mnl.a.1.y,mnl.a.0.y,mnl.ab.0.y,rgl.a.theta\n0,1,0,5,0\n1,1,0,5,0\n").unwrap();
        let cols = t.joint_columns(JointColumn::Output, "a");
        assert_eq!(cols.len(), 2, "mnl.ab.* is another unit");
        assert_eq!((cols[0][0], cols[1][0]), (0.0, 1.0));
        assert_eq!(t.units(), ["a"]);
    }

    #[test]
    fn a_figure_is_a_png_of_the_requested_size() {
        let mut csv = String::from(
            "t,rgl.a.theta,pgl.a.0.theta,mnl.a.0.y,out.a.0,joint.a.0.angle,joint.a.0.torque,com.x,com.y,com.z,heading\n",
        );
        for i in 0..200 {
            let t = i as f64 * 0.01;
            csv += &format!(
                "{t},{},{},{},{},0,{},{},{},0.01,0\n",
                t * 2.0,
                t * 2.0 - 0.3,
                (t * 2.0).sin(),
                t,
                t.cos(),
                t * 0.1,
                (t * 3.0).sin() * 0.05
            );
        }
        let png = render_png(&RunTable::parse(&csv).unwrap(), "test", 900, 700).unwrap();
        let decoder = png::Decoder::new(std::io::Cursor::new(&png));
        let reader = decoder.read_info().unwrap();
        assert_eq!((reader.info().width, reader.info().height), (900, 700));
        assert!(render_png(&RunTable::parse(&csv).unwrap(), "x", 10, 700).is_err());
    }
}
