//! [`Figure`]: the panels of a run ([`PanelKind`]) laid out and drawn to
//! PNG or SVG, with transition windows shaded on every time axis.

use super::*;

/// Values beyond `±PLOT_LIMIT` are drawn at it (the panel's title says so):
/// a diverged column still gives a figure, with finite axes.
pub(crate) const PLOT_LIMIT: f64 = 1e9;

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
    pub(crate) fn size(&self, px: f64, min: f64) -> f64 {
        let scale = (self.width as f64 / 1600.0).min(self.height as f64 / 1000.0);
        (px * scale).max(min).round()
    }

    /// The size and panels are valid, and the embedded font is registered
    /// (both backends lay text out with it).
    pub(crate) fn check(&self) -> Result<(), PlotError> {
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

    pub(crate) fn draw<DB: DrawingBackend>(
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
    pub(crate) fn style(&self) -> Style {
        Style {
            caption: self.size(22.0, 12.0),
            labels: self.size(15.0, 10.0),
            axis: self.size(17.0, 11.0),
            margin: self.size(12.0, 4.0) as u32,
            x_area: self.size(42.0, 30.0) as u32,
            y_area: self.size(64.0, 34.0) as u32,
        }
    }

    pub(crate) fn layer_lines(&self, table: &RunTable) -> Vec<Line> {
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
    pub(crate) fn joint_lines(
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
    pub(crate) fn phase_lines(&self, table: &RunTable) -> Vec<Line> {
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
    pub(crate) fn time_panel<DB: DrawingBackend>(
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
    pub(crate) fn shade_windows<'a, DB: DrawingBackend + 'a>(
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
    pub(crate) fn trajectory<DB: DrawingBackend>(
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
