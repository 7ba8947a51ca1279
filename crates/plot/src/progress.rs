//! The chart of a search's progress ([`progress_png`]).

use super::*;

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
