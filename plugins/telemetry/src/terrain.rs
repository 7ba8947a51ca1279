//! The terrain in the recording (static, under `ground/`): a sloped or
//! heightfield surface as a shaded mesh (a heightfield coloured by height,
//! low dark blue to high yellow), with a 0.5 m grid on a slope; steps and
//! box obstacles as boxes; pegs as cylinders; water, mud and friction
//! patches as translucent boxes (`ground/media`). Flat ground (also under
//! steps and obstacles) is the recording's finite grid, grown with the robots' paths.

use rerun::RecordingStream;
use serpens_model::media::{Medium, MediumRegion, Region};
use serpens_model::terrain::{Heightfield, Obstacle, Surface, Terrain};

use crate::paths;

/// Half the extent of a drawn slope (m), around the origin.
const SLOPE_REACH: f32 = 5.0;

const STONE: rerun::Color = rerun::Color(rerun::datatypes::Rgba32(0x7a_7d_82_ff));

/// Log `terrain`; whether the ground under it is the flat plane (drawn as the grid).
pub(crate) fn log_terrain(stream: &RecordingStream, terrain: &Terrain) -> rerun::RecordingStreamResult<bool> {
    let part = |name: &str| paths::ground().join(&rerun::EntityPath::from_single_string(name));
    let flat = match &terrain.surface {
        Surface::Flat => true,
        Surface::Slope { angle, direction } => {
            let (tan, (sin, cos)) = (angle.tan() as f32, (*direction as f32).sin_cos());
            let z = |x: f32, y: f32| tan * (x * cos + y * sin);
            let n = 21;
            let at = |k: usize| -SLOPE_REACH + 2.0 * SLOPE_REACH * k as f32 / (n - 1) as f32;
            let positions: Vec<[f32; 3]> = (0..n)
                .flat_map(|r| (0..n).map(move |c| (at(c), at(r))))
                .map(|(x, y)| [x, y, z(x, y) - 1e-3])
                .collect();
            let normal = {
                let v = [-tan * cos, -tan * sin, 1.0];
                let l = (v[0] * v[0] + v[1] * v[1] + 1.0).sqrt();
                [v[0] / l, v[1] / l, v[2] / l]
            };
            stream.log_static(
                part("surface"),
                &rerun::Mesh3D::new(positions.clone())
                    .with_triangle_indices(grid_triangles(n, n))
                    .with_vertex_normals(vec![normal; positions.len()])
                    .with_albedo_factor(STONE.0),
            )?;
            let lines: Vec<[[f32; 3]; 2]> = (0..n)
                .flat_map(|k| {
                    let (a, lo, hi) = (at(k), -SLOPE_REACH, SLOPE_REACH);
                    [[[a, lo, z(a, lo)], [a, hi, z(a, hi)]], [[lo, a, z(lo, a)], [hi, a, z(hi, a)]]]
                })
                .collect();
            stream.log_static(
                part("grid"),
                &rerun::LineStrips3D::new(lines)
                    .with_colors([rerun::Color::from_rgb(160, 165, 172)])
                    .with_radii([0.002]),
            )?;
            false
        }
        steps @ Surface::Steps { .. } => {
            let boxes = steps.step_boxes();
            log_boxes(stream, part("steps"), &boxes)?;
            true
        }
        Surface::Heightfield(field) => {
            log_heightfield(stream, part("surface"), field)?;
            false
        }
    };
    let boxes: Vec<([f64; 2], [f64; 3], f64)> = terrain
        .obstacles
        .iter()
        .filter_map(|o| match *o {
            Obstacle::Box { center, size, yaw, .. } => Some((center, size, yaw)),
            Obstacle::Cylinder { .. } => None,
        })
        .collect();
    log_boxes(stream, part("boxes"), &boxes)?;
    let pegs: Vec<([f64; 2], f64, f64)> = terrain
        .obstacles
        .iter()
        .filter_map(|o| match *o {
            Obstacle::Cylinder { center, radius, height, .. } => Some((center, radius, height)),
            Obstacle::Box { .. } => None,
        })
        .collect();
    if !pegs.is_empty() {
        stream.log_static(
            part("pegs"),
            &rerun::Cylinders3D::from_lengths_and_radii(
                pegs.iter().map(|&(_, _, h)| h as f32),
                pegs.iter().map(|&(_, r, _)| r as f32),
            )
            .with_centers(pegs.iter().map(|&([x, y], _, h)| [x as f32, y as f32, h as f32 / 2.0]))
            .with_colors([rerun::Color::from_rgb(170, 120, 80)])
            .with_fill_mode(rerun::FillMode::Solid),
        )?;
    }
    log_media(stream, part("media"), &terrain.media)?;
    Ok(flat)
}

/// The media regions as translucent boxes in one batch: water blue, mud
/// brown, friction patches pale (a 2 mm sheet on the ground); sides that
/// extend without end drawn to [`SLOPE_REACH`] from the origin, a region
/// reaching down without end drawn from the ground (`z = 0`). Water
/// everywhere is not drawn.
fn log_media(
    stream: &RecordingStream,
    path: rerun::EntityPath,
    media: &[MediumRegion],
) -> rerun::RecordingStreamResult<()> {
    let drawn: Vec<([f32; 3], [f32; 3], rerun::Color)> = media
        .iter()
        .filter(|m| m.region != Region::Everywhere)
        .map(|m| {
            let (lo, hi) = m.region.bounds();
            let reach = f64::from(SLOPE_REACH);
            let mut lo = lo.map(|v| v.max(-reach));
            let hi = hi.map(|v| v.min(reach));
            if !m.region.bounds().0[2].is_finite() {
                lo[2] = 0.0;
            }
            let colour = match m.medium {
                Medium::Water(_) => rerun::Color::from_unmultiplied_rgba(40, 120, 220, 70),
                Medium::Mud(_) => rerun::Color::from_unmultiplied_rgba(110, 80, 45, 150),
                Medium::Friction(_) => rerun::Color::from_unmultiplied_rgba(215, 235, 250, 170),
            };
            let top = if m.medium.is_fluid() { hi[2] } else { lo[2].max(0.0) + 0.002 };
            let bottom = if m.medium.is_fluid() { lo[2] } else { lo[2].max(0.0) };
            let centre = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, (bottom + top) / 2.0];
            let size = [hi[0] - lo[0], hi[1] - lo[1], (top - bottom).max(0.002)];
            (centre.map(|v| v as f32), size.map(|v| v as f32), colour)
        })
        .collect();
    if drawn.is_empty() {
        return Ok(());
    }
    stream.log_static(
        path,
        &rerun::Boxes3D::from_centers_and_sizes(drawn.iter().map(|d| d.0), drawn.iter().map(|d| d.1))
            .with_colors(drawn.iter().map(|d| d.2))
            .with_fill_mode(rerun::FillMode::Solid),
    )
}

/// Boxes standing on `z = 0`: `(base centre, size, yaw)`.
fn log_boxes(
    stream: &RecordingStream,
    path: rerun::EntityPath,
    boxes: &[([f64; 2], [f64; 3], f64)],
) -> rerun::RecordingStreamResult<()> {
    if boxes.is_empty() {
        return Ok(());
    }
    stream.log_static(
        path,
        &rerun::Boxes3D::from_centers_and_sizes(
            boxes.iter().map(|&([x, y], [_, _, h], _)| [x as f32, y as f32, h as f32 / 2.0]),
            boxes.iter().map(|&(_, [l, w, h], _)| [l as f32, w as f32, h as f32]),
        )
        .with_rotation_axis_angles(boxes.iter().map(|&(_, _, yaw)| {
            rerun::RotationAxisAngle::new([0.0, 0.0, 1.0], rerun::Angle::from_radians(yaw as f32))
        }))
        .with_colors([STONE])
        .with_fill_mode(rerun::FillMode::Solid),
    )
}

/// The triangles of a `rows × columns` vertex grid (row after row), two per cell.
fn grid_triangles(rows: usize, columns: usize) -> Vec<[u32; 3]> {
    let at = |r: usize, c: usize| (r * columns + c) as u32;
    (0..rows - 1)
        .flat_map(|r| {
            (0..columns - 1).flat_map(move |c| {
                [[at(r, c), at(r, c + 1), at(r + 1, c + 1)], [at(r, c), at(r + 1, c + 1), at(r + 1, c)]]
            })
        })
        .collect()
}

/// A heightfield as a mesh: vertex normals from central differences,
/// vertex colours along the height ramp.
fn log_heightfield(
    stream: &RecordingStream,
    path: rerun::EntityPath,
    field: &Heightfield,
) -> rerun::RecordingStreamResult<()> {
    let (rows, columns) = (field.rows, field.columns);
    let (low, high) = field.range();
    let span = (high - low).max(1e-9);
    let mut positions = Vec::with_capacity(rows * columns);
    let mut normals = Vec::with_capacity(rows * columns);
    let mut colours = Vec::with_capacity(rows * columns);
    for r in 0..rows {
        for c in 0..columns {
            let h = field.at(r, c);
            positions.push([
                (field.origin[0] + c as f64 * field.cell) as f32,
                (field.origin[1] + r as f64 * field.cell) as f32,
                h as f32,
            ]);
            let dx = (field.at(r, (c + 1).min(columns - 1)) - field.at(r, c.saturating_sub(1)))
                / (2.0 * field.cell);
            let dy =
                (field.at((r + 1).min(rows - 1), c) - field.at(r.saturating_sub(1), c)) / (2.0 * field.cell);
            let l = (dx * dx + dy * dy + 1.0).sqrt();
            normals.push([(-dx / l) as f32, (-dy / l) as f32, (1.0 / l) as f32]);
            colours.push(crate::colour::ramp((h - low) / span));
        }
    }
    stream.log_static(
        path,
        &rerun::Mesh3D::new(positions)
            .with_triangle_indices(grid_triangles(rows, columns))
            .with_vertex_normals(normals)
            .with_vertex_colors(colours),
    )
}
