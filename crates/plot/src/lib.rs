//! Figures of a run from its CSV, without a viewer.
//!
//! [`RunTable::parse`] reads the CSV; [`render_png`] draws four panels — the
//! paper's kinds of figure:
//!
//! 1. RGL outputs `ψ_R = sin θ_R` (thick) and PGL outputs `ψ_P = sin θ_P` (thin), per unit;
//! 2. MNL outputs `y` (rad), one line per joint, coloured by unit;
//! 3. joint torques (N·m), coloured by unit (runs with physics);
//! 4. the COM trajectory on the ground plane (x, y in m), start and end marked.
//!
//! ```
//! let csv = "t,rgl.a.theta,pgl.a.0.theta,mnl.a.0.y,out.a.0\n0,0,0,0,0\n0.5,1,1,0.2,0.1\n1,2,2,0.4,0.3\n";
//! let table = serpens_plot::RunTable::parse(csv).unwrap();
//! let png = serpens_plot::render_png(&table, "demo", 800, 600).unwrap();
//! assert_eq!(&png[1..4], b"PNG");
//! ```

use std::ops::Range;

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// The embedded font (DejaVu Sans), so figures look the same everywhere.
static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// A plotting failure, saying where.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PlotError(pub String);

impl std::fmt::Display for PlotError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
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
            lines.next().ok_or_else(|| PlotError("empty file: expected a header row".into()))?;
        let columns: Vec<String> = header.split(',').map(|c| c.trim().to_string()).collect();
        if columns.first().map(String::as_str) != Some("t") {
            return Err(PlotError(format!(
                "line 1: expected a serpens run CSV whose first column is `t`, found `{}`",
                columns[0]
            )));
        }
        let mut values = vec![Vec::new(); columns.len()];
        for (i, line) in lines {
            let cells: Vec<&str> = line.split(',').collect();
            if cells.len() != columns.len() {
                return Err(PlotError(format!(
                    "line {}: {} values, the header has {} columns",
                    i + 1,
                    cells.len(),
                    columns.len()
                )));
            }
            for (c, cell) in cells.iter().enumerate() {
                let v: f64 = cell.trim().parse().map_err(|_| {
                    PlotError(format!(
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
            return Err(PlotError("the CSV has fewer than two rows: nothing to plot".into()));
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
            if let Some((robot, _)) =
                c.split_once(".rgl.").filter(|(r, rest)| !r.is_empty() && rest.ends_with(".theta"))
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
        let columns = std::iter::once("t".to_string()).chain(columns).collect();
        let values = std::iter::once(self.values[0].clone()).chain(values).collect();
        Some(RunTable { columns, values })
    }

    /// Unit names in file order (from the `rgl.U.theta` columns).
    pub fn units(&self) -> Vec<String> {
        self.columns
            .iter()
            .filter_map(|c| c.strip_prefix("rgl.")?.strip_suffix(".theta").map(String::from))
            .collect()
    }

    /// Columns `prefix.U.k.suffix` of unit `unit`, in joint order.
    fn joint_columns(&self, prefix: &str, unit: &str, suffix: &str) -> Vec<&[f64]> {
        let head = format!("{prefix}.{unit}.");
        let tail = format!(".{suffix}");
        let mut found: Vec<(usize, &[f64])> = self
            .columns
            .iter()
            .enumerate()
            .filter_map(|(i, c)| {
                let k: usize = c.strip_prefix(&head)?.strip_suffix(&tail)?.parse().ok()?;
                Some((k, self.values[i].as_slice()))
            })
            .collect();
        found.sort_by_key(|(k, _)| *k);
        found.into_iter().map(|(_, v)| v).collect()
    }
}

/// Values beyond `±PLOT_LIMIT` are drawn at it (the panel's title says so):
/// a diverged column still gives a figure, with finite axes.
const PLOT_LIMIT: f64 = 1e9;

/// One line of a panel.
struct Line {
    /// Finite points only, each coordinate within `±PLOT_LIMIT`.
    values: Vec<(f64, f64)>,
    /// Whether some value was beyond `±PLOT_LIMIT`.
    clipped: bool,
    colour: RGBColor,
    width: u32,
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
    Line { values, clipped, colour, width, label }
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

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

fn draw_err<E: std::fmt::Debug>(e: E) -> PlotError {
    PlotError(format!("drawing failed: {e:?}"))
}

/// A time-series panel (or the same box with a note when it has no lines).
fn panel(
    area: &Area,
    title: &str,
    x_label: &str,
    y_label: &str,
    lines: &[Line],
    x: Option<Range<f64>>,
) -> Result<(), PlotError> {
    let all = || lines.iter().flat_map(|l| l.values.iter());
    let x = x.unwrap_or_else(|| span(all().map(|p| p.0)));
    let y = span(all().map(|p| p.1));
    let title = match lines.iter().any(|l| l.clipped) {
        true => format!("{title} (values beyond ±{PLOT_LIMIT:e} clipped)"),
        false => title.to_string(),
    };
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(64)
        .build_cartesian_2d(x, y)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(draw_err)?;
    if lines.is_empty() {
        let (w, h) = area.dim_in_pixel();
        area.draw(&Text::new(
            "not in this run (--no-physics)",
            (w as i32 / 3, h as i32 / 2),
            ("sans-serif", 18),
        ))
        .map_err(draw_err)?;
        return Ok(());
    }
    for l in lines {
        let style = ShapeStyle::from(&l.colour).stroke_width(l.width);
        // Points outside the axes are drawn on their edge: plotters maps every
        // point to pixels, and one far outside would overflow the mapping.
        let (xr, yr) = (chart.x_range(), chart.y_range());
        let (x_lo, x_hi) = (xr.start.min(xr.end), xr.start.max(xr.end));
        let (y_lo, y_hi) = (yr.start.min(yr.end), yr.start.max(yr.end));
        let inside = l.values.iter().map(|&(px, py)| (px.clamp(x_lo, x_hi), py.clamp(y_lo, y_hi)));
        let series = chart.draw_series(LineSeries::new(inside, style)).map_err(draw_err)?;
        if let Some(label) = &l.label {
            let colour = l.colour;
            series
                .label(label.clone())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(3)));
        }
    }
    draw_legend(&mut chart)
}

/// The legend box, upper right.
fn draw_legend<'a>(
    chart: &mut ChartContext<'a, BitMapBackend<'a>, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
) -> Result<(), PlotError> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .label_font(("sans-serif", 15))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(draw_err)
}

/// Draw the four panels of `table` as a `width × height` PNG titled `title`.
pub fn render_png(table: &RunTable, title: &str, width: u32, height: u32) -> Result<Vec<u8>, PlotError> {
    if !(200..=10_000).contains(&width) || !(200..=10_000).contains(&height) {
        return Err(PlotError(format!("figure size {width}×{height}: each side must be 200 … 10000 pixels")));
    }
    // Registering twice is harmless; the font is valid (tested).
    plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
        .map_err(|_| PlotError("the embedded font is unreadable".into()))?;
    let mut pixels = vec![255u8; width as usize * height as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let root = root.titled(title, ("sans-serif", 28)).map_err(draw_err)?;
        let panels = root.split_evenly((2, 2));
        let t = table.time();
        // The time axis of the finite times (a corrupted CSV may hold any value).
        let t_range = Some(span(t.iter().map(|v| v.clamp(-PLOT_LIMIT, PLOT_LIMIT))));
        let units = table.units();

        let mut cpg = Vec::new();
        for (u, name) in units.iter().enumerate() {
            let c = unit_colour(u);
            for (k, theta) in table.joint_columns("pgl", name, "theta").into_iter().enumerate() {
                let label = (k == 0).then(|| format!("pgl.{name}.* (thin)"));
                cpg.push(line(t, theta.iter().map(|v| v.sin()), lighter(c), 1, label));
            }
            if let Some(theta) = table.column(&format!("rgl.{name}.theta")) {
                cpg.push(line(t, theta.iter().map(|v| v.sin()), c, 3, Some(format!("rgl.{name} (thick)"))));
            }
        }
        panel(&panels[0], "RGL and PGL outputs ψ = sin θ", "t (s)", "ψ", &cpg, t_range.clone())?;

        let per_joint = |prefix: &str, suffix: &str| -> Vec<Line> {
            units
                .iter()
                .enumerate()
                .flat_map(|(u, name)| {
                    table.joint_columns(prefix, name, suffix).into_iter().enumerate().map(move |(k, v)| {
                        line(
                            t,
                            v.iter().copied(),
                            unit_colour(u),
                            1,
                            (k == 0).then(|| format!("{prefix}.{name}.*")),
                        )
                    })
                })
                .collect()
        };
        panel(&panels[1], "MNL outputs y", "t (s)", "y (rad)", &per_joint("mnl", "y"), t_range.clone())?;
        panel(&panels[2], "Joint torques", "t (s)", "torque (N·m)", &per_joint("joint", "torque"), t_range)?;

        let com = match (table.column("com.x"), table.column("com.y")) {
            (Some(x), Some(y)) => {
                vec![line(x, y.iter().copied(), RGBColor(60, 60, 60), 2, Some("COM path".into()))]
            }
            _ => vec![],
        };
        draw_trajectory(&panels[3], &com)?;
        root.present().map_err(draw_err)?;
    }
    encode_png(&pixels, width, height)
}

/// The COM path on the ground plane with equal scales on both axes.
fn draw_trajectory(area: &Area, com: &[Line]) -> Result<(), PlotError> {
    let Some(path) = com.first() else {
        return panel(area, "COM trajectory (top view)", "x (m)", "y (m)", &[], None);
    };
    let (x, y) = (span(path.values.iter().map(|p| p.0)), span(path.values.iter().map(|p| p.1)));
    // Equal aspect: widen the shorter side to the pixel ratio of the plotting area.
    let (w, h) = area.dim_in_pixel();
    let ratio = (w.saturating_sub(90).max(1) as f64) / (h.saturating_sub(90).max(1) as f64);
    let (cx, cy) = ((x.start + x.end) / 2.0, (y.start + y.end) / 2.0);
    let half_w = ((x.end - x.start) / 2.0).max((y.end - y.start) / 2.0 * ratio);
    let half_h = half_w / ratio;
    let mut chart = ChartBuilder::on(area)
        .caption("COM trajectory (top view)", ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(64)
        .build_cartesian_2d((cx - half_w)..(cx + half_w), (cy - half_h)..(cy + half_h))
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(draw_err)?;
    let style = ShapeStyle::from(&path.colour).stroke_width(path.width);
    chart
        .draw_series(LineSeries::new(path.values.iter().copied(), style))
        .map_err(draw_err)?
        .label("COM path")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], RGBColor(60, 60, 60).stroke_width(3)));
    let (first, last) = (path.values[0], path.values[path.values.len() - 1]);
    chart
        .draw_series([Circle::new(first, 6, GREEN.filled())])
        .map_err(draw_err)?
        .label("start")
        .legend(|(x, y)| Circle::new((x + 10, y), 5, GREEN.filled()));
    chart
        .draw_series([Circle::new(last, 6, RED.filled())])
        .map_err(draw_err)?
        .label("end")
        .legend(|(x, y)| Circle::new((x + 10, y), 5, RED.filled()));
    draw_legend(&mut chart)
}

/// RGB8 pixels as a PNG file.
fn encode_png(pixels: &[u8], width: u32, height: u32) -> Result<Vec<u8>, PlotError> {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let fail = |e: png::EncodingError| PlotError(format!("PNG encoding failed: {e}"));
    let mut writer = encoder.write_header().map_err(fail)?;
    writer.write_image_data(pixels).map_err(fail)?;
    writer.finish().map_err(fail)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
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
        assert_eq!(RunTable::parse("").unwrap_err().0, "empty file: expected a header row");
        assert!(RunTable::parse("x,y\n1,2\n").unwrap_err().0.contains("first column is `t`"));
        let e = RunTable::parse("t,rgl.a.theta\n0,0\n1,abc\n").unwrap_err().0;
        assert_eq!(e, "line 3, column 2 (`rgl.a.theta`): `abc` is not a number");
        let e = RunTable::parse("t,rgl.a.theta\n0,0\n1\n").unwrap_err().0;
        assert_eq!(e, "line 3: 1 values, the header has 2 columns");
        assert!(RunTable::parse("t\n0\n").unwrap_err().0.contains("fewer than two rows"));
    }

    #[test]
    fn joint_columns_come_in_joint_order() {
        let t =
            RunTable::parse("t,mnl.a.1.y,mnl.a.0.y,mnl.ab.0.y,rgl.a.theta\n0,1,0,5,0\n1,1,0,5,0\n").unwrap();
        let cols = t.joint_columns("mnl", "a", "y");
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
