//! The colour ramp of values: link heights, neuron activity.

/// `s ∈ [0, 1]` along dark blue → teal → yellow (a viridis-like ramp).
pub(crate) fn ramp(s: f64) -> rerun::Color {
    const STOPS: [[f64; 3]; 3] = [[45.0, 50.0, 140.0], [30.0, 160.0, 140.0], [245.0, 215.0, 50.0]];
    let s = s.clamp(0.0, 1.0) * 2.0;
    let (i, f) = if s >= 2.0 { (1, 1.0) } else { (s as usize, s.fract()) };
    let mix = |c: usize| (STOPS[i][c] + f * (STOPS[i + 1][c] - STOPS[i][c])).round() as u8;
    rerun::Color::from_rgb(mix(0), mix(1), mix(2))
}
