//! The scene's ground as a [`Terrain`]: its surface (generated noise or a
//! heights file, CSV or PNG, read, scaled and checked) and its media.

use super::*;
use serpens_model::media::{GroundFriction, Medium, MediumRegion, Mud, Region, Water};

/// The terrain of `ground` (validated): noise generated, a heights file read.
pub(crate) fn resolve_terrain(
    ground: &GroundSettings,
    references: &References,
) -> Result<Terrain, SceneError> {
    let surface = match &ground.surface {
        SurfaceSettings::Flat => Surface::Flat,
        SurfaceSettings::Slope { angle, direction } => {
            Surface::Slope { angle: *angle, direction: *direction }
        }
        &SurfaceSettings::Steps { height, depth, count, start, direction, width } => {
            Surface::Steps { height, depth, count, start, direction, width }
        }
        &SurfaceSettings::Rough { seed, amplitude, wavelength, size, cell } => {
            Surface::Heightfield(Heightfield::noise(seed, amplitude, wavelength, [size.0, size.1], cell))
        }
        SurfaceSettings::Heights { file, cell, scale } => {
            Surface::Heightfield(read_heights(references, file, *cell, *scale)?)
        }
    };
    let obstacles = ground
        .obstacles
        .iter()
        .flat_map(|o| match *o {
            ObstacleSettings::Box { center, size, yaw, friction } => vec![Obstacle::Box {
                center: [center.0, center.1],
                size: [size.0, size.1, size.2],
                yaw,
                friction,
            }],
            ObstacleSettings::Cylinder { center, radius, height, friction } => {
                vec![Obstacle::Cylinder { center: [center.0, center.1], radius, height, friction }]
            }
            ObstacleSettings::Pegs { origin, rows, columns, spacing, radius, height, friction } => {
                Obstacle::pegs([origin.0, origin.1], (rows, columns), spacing, (radius, height), friction)
            }
        })
        .collect();
    Ok(Terrain { surface, obstacles, friction: ground.friction, media: Vec::new() })
}

/// A scene's region as the model's.
pub(crate) fn resolve_region(region: RegionSettings) -> Region {
    let array = |(x, y, z): (f64, f64, f64)| [x, y, z];
    match region {
        RegionSettings::Everywhere => Region::Everywhere,
        RegionSettings::Below { level } => Region::Below { level },
        RegionSettings::Box { min, max } => Region::Box { min: array(min), max: array(max) },
    }
}

/// The scene's media as the model's regions, in order.
pub(crate) fn resolve_media(media: &[MediumSettings]) -> Vec<MediumRegion> {
    let array = |(x, y, z): (f64, f64, f64)| [x, y, z];
    media
        .iter()
        .map(|m| MediumRegion {
            region: resolve_region(m.region),
            medium: match m.medium {
                MediumKindSettings::Water { density, drag, viscosity, current } => {
                    Medium::Water(Water { density, drag: array(drag), viscosity, current: array(current) })
                }
                MediumKindSettings::Mud { resistance, sinkage, creep_speed } => {
                    Medium::Mud(Mud { resistance: array(resistance), sinkage, creep_speed })
                }
                MediumKindSettings::Friction { coefficient, across } => Medium::Friction(GroundFriction {
                    along: coefficient,
                    across: across.unwrap_or(coefficient),
                }),
            },
        })
        .collect()
}

/// A heights file, centred on the origin, `cell` apart, each height times
/// `scale`, at least 2 × 2:
/// - CSV: one grid row per line (row 0 at the lowest y), heights in metres
///   separated by commas, every row as long as the first;
/// - PNG (by its `.png` extension): a grayscale image (8 or 16 bits, any
///   alpha ignored) seen from above, its top row at the highest y; black is
///   height 0, white height `scale`.
pub(crate) fn read_heights(
    references: &References,
    file: &str,
    cell: f64,
    scale: f64,
) -> Result<Heightfield, SceneError> {
    let semantic =
        |message: String| SceneError::Semantic(SpecError { path: "ground.surface.file".into(), message });
    let References::Beside(base) = references else {
        return Err(semantic(format!("{file}: a preset reads no files (use `Rough` noise)")));
    };
    let path = base.join(file);
    let is_png = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("png"));
    let rows = if is_png { png_heights(&path, scale) } else { csv_heights(&path, scale) };
    let rows = rows.map_err(|m| semantic(format!("{}: {m}", path.display())))?;
    let (n_rows, columns) = (rows.len(), rows.first().map_or(0, Vec::len));
    if n_rows < 2 || columns < 2 {
        return Err(semantic(format!(
            "{}: {n_rows} × {columns} heights; a heightfield needs at least 2 × 2",
            path.display()
        )));
    }
    // After scaling, every height must still be a number the physics (f32)
    // and an exported MJCF can hold: a finite height times a large `scale`
    // overflows.
    for (r, row) in rows.iter().enumerate() {
        if let Some((c, h)) = row.iter().enumerate().find(|(_, h)| !(**h as f32).is_finite()) {
            return Err(semantic(format!(
                "{}: row {}, column {}: the height times `scale` ({scale}) is {h}, beyond ±{:e} (single precision)",
                path.display(),
                r + 1,
                c + 1,
                f32::MAX
            )));
        }
    }
    let origin = [-((columns - 1) as f64) * cell / 2.0, -((n_rows - 1) as f64) * cell / 2.0];
    Ok(Heightfield { rows: n_rows, columns, cell, origin, heights: rows.concat() })
}

pub(crate) fn too_many_heights() -> String {
    format!("more than {} heights", validate::MAX_HEIGHTFIELD_POINTS)
}

/// The rows of a CSV heights file (row 0 first), each height times `scale`.
pub(crate) fn csv_heights(path: &Path, scale: f64) -> Result<Vec<Vec<f64>>, String> {
    let text = read_input(path)?;
    let mut rows: Vec<Vec<f64>> = Vec::new();
    for (n, line) in text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty()) {
        let mut row = Vec::new();
        for (c, cell_text) in line.split(',').enumerate() {
            let at = || format!("line {}, column {}", n + 1, c + 1);
            let h: f64 = cell_text
                .trim()
                .parse()
                .map_err(|_| format!("{}: `{}` is not a number", at(), cell_text.trim().escape_debug()))?;
            if !h.is_finite() {
                return Err(format!("{}: a height must be finite, got {}", at(), cell_text.trim()));
            }
            row.push(h * scale);
        }
        if let Some(first) = rows.first()
            && first.len() != row.len()
        {
            return Err(format!(
                "line {} has {} heights, the first row {}: the grid must be rectangular",
                n + 1,
                row.len(),
                first.len()
            ));
        }
        rows.push(row);
        if rows.len() * rows[0].len() > validate::MAX_HEIGHTFIELD_POINTS {
            return Err(too_many_heights());
        }
    }
    Ok(rows)
}

/// The rows of a grayscale PNG from the bottom of the image up (so that
/// row 0 is at the lowest y), each pixel's value over the largest value
/// times `scale`.
pub(crate) fn png_heights(path: &Path, scale: f64) -> Result<Vec<Vec<f64>>, String> {
    let bytes = read_input_bytes(path)?;
    let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::EXPAND);
    let not_png = |e: png::DecodingError| format!("not a readable PNG image: {e}");
    let mut reader = decoder.read_info().map_err(not_png)?;
    let (width, height) = (reader.info().width as usize, reader.info().height as usize);
    if width.saturating_mul(height) > validate::MAX_HEIGHTFIELD_POINTS {
        return Err(format!("{width} × {height} pixels is {}", too_many_heights()));
    }
    let (color, depth) = reader.output_color_type();
    let channels = match color {
        png::ColorType::Grayscale => 1,
        png::ColorType::GrayscaleAlpha => 2,
        other => return Err(format!("a heightfield image must be grayscale, this one is {other:?}")),
    };
    let mut pixels = vec![0; reader.output_buffer_size().ok_or("the image is too large")?];
    reader.next_frame(&mut pixels).map_err(not_png)?;
    let (bytes_per_value, max) = match depth {
        png::BitDepth::Sixteen => (2, f64::from(u16::MAX)),
        _ => (1, f64::from(u8::MAX)),
    };
    let value = |at: usize| match bytes_per_value {
        2 => f64::from(u16::from_be_bytes([pixels[at], pixels[at + 1]])),
        _ => f64::from(pixels[at]),
    };
    let stride = channels * bytes_per_value;
    Ok((0..height)
        .rev()
        .map(|r| (0..width).map(|c| scale * value((r * width + c) * stride) / max).collect())
        .collect())
}
