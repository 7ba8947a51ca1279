//! What every panel draws with: lines clipped to the plot limit, the style
//! at a figure's size, axes, ticks, legends, unit colours, PNG encoding.

use super::*;

/// One line of a panel.
pub(crate) struct Line {
    /// Finite points only, each coordinate within `±PLOT_LIMIT`.
    pub(crate) values: Vec<(f64, f64)>,
    /// Whether some value was beyond `±PLOT_LIMIT`.
    pub(crate) clipped: bool,
    pub(crate) colour: RGBColor,
    pub(crate) width: u32,
    pub(crate) dashed: bool,
    /// Legend entry (one per unit, not per joint).
    pub(crate) label: Option<String>,
}

pub(crate) fn line(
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
pub(crate) fn polyline(points: &[(f64, f64)], stroke: ShapeStyle) -> Vec<PathElement<(f64, f64)>> {
    if stroke.stroke_width <= 1 || points.len() < 3 {
        return vec![PathElement::new(points.to_vec(), stroke)];
    }
    points.windows(2).map(|w| PathElement::new(w.to_vec(), stroke)).collect()
}

/// A time panel's title, y axis and lines.
pub(crate) struct TimePanel<'a> {
    pub(crate) title: &'a str,
    pub(crate) x_label: &'a str,
    pub(crate) y_label: &'a str,
    pub(crate) lines: &'a [Line],
}

/// Font sizes (px) and line widths at a figure's size.
pub(crate) struct Style {
    pub(crate) caption: f64,
    pub(crate) labels: f64,
    pub(crate) axis: f64,
    pub(crate) margin: u32,
    pub(crate) x_area: u32,
    pub(crate) y_area: u32,
}

impl Style {
    /// The share of a panel `height` pixels high that a legend of `entries`
    /// takes from the top of its plot (at most two thirds).
    pub(crate) fn legend_share(&self, height: u32, entries: usize) -> f64 {
        let plot =
            (height as f64 - self.x_area as f64 - 1.6 * self.caption - 2.0 * self.margin as f64).max(1.0);
        ((entries as f64 * 1.25 * self.labels + self.margin as f64) / plot).min(0.66)
    }
}

pub(crate) type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

pub(crate) fn chart_on<'a, DB: DrawingBackend + 'a>(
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

pub(crate) fn mesh<'a, DB: DrawingBackend + 'a>(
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
pub(crate) fn tick(v: f64, step: f64) -> String {
    let decimals =
        if step > 0.0 && step.is_finite() { (-step.log10().floor()).clamp(0.0, 9.0) as usize } else { 2 };
    let text = format!("{v:.decimals$}");
    if text.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') { "0".into() } else { text }
}

/// The legend box, upper right (in the headroom the panel keeps for it).
pub(crate) fn legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    style: &Style,
) -> Result<(), PlotError> {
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
pub(crate) fn wrap(x: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    let w = x - tau * (x / tau).round();
    if w <= -std::f64::consts::PI { w + tau } else { w }
}

/// Unit colours: distinct, readable on white.
pub(crate) const UNIT_COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

pub(crate) fn unit_colour(u: usize) -> RGBColor {
    UNIT_COLOURS[u % UNIT_COLOURS.len()]
}

/// The colour halfway to white (PGL lines under their unit's RGL line).
pub(crate) fn lighter(c: RGBColor) -> RGBColor {
    let half = |v: u8| v + (255 - v) / 2;
    RGBColor(half(c.0), half(c.1), half(c.2))
}

/// `[lo, hi]` of the finite values, widened a little (and never empty).
pub(crate) fn span(values: impl Iterator<Item = f64>) -> Range<f64> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return -1.0..1.0;
    }
    let pad = ((hi - lo) * 0.05).max(1e-3);
    (lo - pad)..(hi + pad)
}

pub(crate) fn draw_err<E: std::fmt::Debug>(e: E) -> PlotError {
    PlotError::Draw(format!("drawing failed: {e:?}"))
}

/// RGB8 pixels as a PNG file.
pub(crate) fn encode_png(pixels: &[u8], width: u32, height: u32) -> Result<Vec<u8>, PlotError> {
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
