//! A picture of the robot's links at one instant, drawn on the CPU: a top
//! view (ground plane, x right, y up) beside a side view (x right, z up),
//! both centred on the links' mean and at one scale, with a 10 cm grid on
//! the ground so that motion shows from frame to frame. A learning
//! environment's `rgb_array` frames are these.
//!
//! ```
//! use serpens_plot::{LinkBox, body_view_rgb};
//! let link = |x: f64| LinkBox { centre: [x, 0.0, 0.025], rotation: [0.0, 0.0, 0.0, 1.0], half_extents: [0.035, 0.025, 0.025] };
//! let pixels = body_view_rgb(&[link(0.0), link(0.07)], 0, 320, 160);
//! assert_eq!(pixels.len(), 320 * 160 * 3);
//! assert!(pixels.chunks(3).any(|p| p == [31, 119, 180]), "the links are drawn in the unit colour");
//! ```

use plotters::prelude::*;

use crate::draw::unit_colour;

/// One link as a box: its centre (m), orientation quaternion `[x, y, z, w]`
/// and half extents along its own axes (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkBox {
    /// Centre, world frame (m).
    pub centre: [f64; 3],
    /// Orientation `[x, y, z, w]`.
    pub rotation: [f64; 4],
    /// Half the length, width and height (m).
    pub half_extents: [f64; 3],
}

impl LinkBox {
    /// The eight corners, world frame: `c + R·(±hx, ±hy, ±hz)`.
    fn corners(&self) -> [[f64; 3]; 8] {
        let [x, y, z, w] = self.rotation;
        // The rotation matrix of a unit quaternion.
        let r = [
            [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)],
            [2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)],
            [2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)],
        ];
        let h = self.half_extents;
        std::array::from_fn(|i| {
            let local = [1, 2, 4].map(|bit| if i & bit == 0 { -1.0 } else { 1.0 });
            let local = [local[0] * h[0], local[1] * h[1], local[2] * h[2]];
            std::array::from_fn(|row| self.centre[row] + (0..3).map(|k| r[row][k] * local[k]).sum::<f64>())
        })
    }
}

/// The convex hull of `points` (Andrew's monotone chain), counter-clockwise.
fn hull(mut points: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    points.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    let cross =
        |o: (f64, f64), a: (f64, f64), b: (f64, f64)| (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0);
    let mut chain: Vec<(f64, f64)> = Vec::new();
    for pass in 0..2 {
        let start = chain.len();
        for &p in &points {
            while chain.len() >= start + 2 && cross(chain[chain.len() - 2], chain[chain.len() - 1], p) <= 0.0
            {
                chain.pop();
            }
            chain.push(p);
        }
        chain.pop();
        if pass == 0 {
            points.reverse();
        }
    }
    chain
}

/// The links drawn into a `width × height` RGB buffer (row-major, 3 bytes a
/// pixel): top view on the left half, side view on the right, the links in
/// the colour of unit `colour`, the head link darker. The view spans 1.5×
/// the body's extent (at least 0.5 m) around the links' mean.
pub fn body_view_rgb(links: &[LinkBox], colour: usize, width: u32, height: u32) -> Vec<u8> {
    let mut pixels = vec![255u8; width as usize * height as usize * 3];
    if links.is_empty() || width < 4 || height < 4 {
        return pixels;
    }
    let n = links.len() as f64;
    let mean: [f64; 3] = std::array::from_fn(|k| links.iter().map(|l| l.centre[k]).sum::<f64>() / n);
    let extent = links
        .iter()
        .flat_map(|l| l.corners())
        .map(|c| (c[0] - mean[0]).abs().max((c[1] - mean[1]).abs()))
        .fold(0.0, f64::max);
    let half_view = (0.75 * 2.0 * extent).max(0.25);
    let panel = width / 2;
    // Metres to pixels: the half-span over half the panel's smaller side.
    let scale = f64::from(panel.min(height)) / 2.0 / half_view;
    let (cx, cy) = (f64::from(panel) / 2.0, f64::from(height) / 2.0);
    let to_pixel = |offset: i32, u: f64, v: f64| {
        ((f64::from(offset) + cx + u * scale).round() as i32, (cy - v * scale).round() as i32)
    };
    let body = unit_colour(colour);
    let head = RGBColor(body.0 / 2, body.1 / 2, body.2 / 2);
    let grid = RGBColor(225, 225, 225);
    {
        let root = BitMapBackend::with_buffer(&mut pixels, (width, height)).into_drawing_area();
        // The ground grid every 10 cm, fixed to the world (it scrolls as the robot moves).
        let lines = (half_view / 0.1).ceil() as i32 + 1;
        for i in -lines..=lines {
            let (gx, gy) = (
                (mean[0] / 0.1).round() * 0.1 + f64::from(i) * 0.1,
                (mean[1] / 0.1).round() * 0.1 + f64::from(i) * 0.1,
            );
            let (x, _) = to_pixel(0, gx - mean[0], 0.0);
            let (_, y) = to_pixel(0, 0.0, gy - mean[1]);
            let (side_x, _) = to_pixel(panel as i32, gx - mean[0], 0.0);
            for segment in [
                [(x, 0), (x, height as i32)],
                [(0, y), (panel as i32, y)],
                [(side_x, 0), (side_x, height as i32)],
            ] {
                let _ = root.draw(&PathElement::new(segment.to_vec(), grid));
            }
        }
        // The ground in the side view: z = 0 (the side view's vertical centre is z = 0.1 m).
        let (_, ground) = to_pixel(0, 0.0, -0.1);
        let _ = root.draw(&Rectangle::new(
            [(panel as i32, ground), (width as i32, height as i32)],
            RGBColor(238, 232, 220).filled(),
        ));
        let _ = root.draw(&PathElement::new(vec![(panel as i32, 0), (panel as i32, height as i32)], BLACK));
        for (i, link) in links.iter().enumerate().rev() {
            let fill = if i == 0 { head } else { body };
            let corners = link.corners();
            let top = hull(corners.iter().map(|c| (c[0] - mean[0], c[1] - mean[1])).collect());
            let side = hull(corners.iter().map(|c| (c[0] - mean[0], c[2] - 0.1)).collect());
            for (offset, outline) in [(0, top), (panel as i32, side)] {
                let points: Vec<(i32, i32)> = outline.iter().map(|&(u, v)| to_pixel(offset, u, v)).collect();
                let _ = root.draw(&Polygon::new(points.clone(), fill.filled()));
                let mut closed = points;
                closed.push(closed[0]);
                let _ = root.draw(&PathElement::new(closed, BLACK));
            }
        }
        let _ = root.present();
    }
    pixels
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_turned_link_covers_its_turned_outline() {
        let half = std::f64::consts::FRAC_PI_4 / 2.0;
        // A 0.4 m × 0.04 m link turned 45° about z: its top view is a diagonal bar.
        let link = LinkBox {
            centre: [0.0, 0.0, 0.02],
            rotation: [0.0, 0.0, half.sin(), half.cos()],
            half_extents: [0.2, 0.02, 0.02],
        };
        let (w, h) = (400, 200);
        let pixels = body_view_rgb(&[link], 0, w, h);
        let at = |x: u32, y: u32| {
            let i = (y * w + x) as usize * 3;
            [pixels[i], pixels[i + 1], pixels[i + 2]]
        };
        let head = [15, 59, 90];
        // Top view, centre (100, 100); the half-view, 0.25 m (the least), over 100 px.
        let scale = 100.0 / 0.25;
        let along = |d: f64| ((100.0 + d * scale) as u32, (100.0 - d * scale) as u32);
        let (x, y) = along(0.1);
        assert_eq!(at(x, y), head, "on the diagonal, up and right");
        let (x, y) = along(-0.1);
        assert_eq!(at(x, y), head, "on the diagonal, down and left");
        let (x, y) = ((100.0 + 0.1 * scale) as u32, (100.0 + 0.1 * scale) as u32);
        assert_ne!(at(x, y), head, "off the other diagonal");
    }

    #[test]
    fn the_hull_of_a_square_with_a_point_inside_is_the_square() {
        let square = hull(vec![(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0), (0.5, 0.5)]);
        assert_eq!(square, vec![(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]);
    }
}
