#![doc = include_str!("../README.md")]
//!
//! # In the code
//!
//! A scene is a RON file: simulation settings, functional units, RGL
//! couplings, the robot body and a schedule of transitions. [`Scene::load`]
//! parses it strictly (unknown fields are errors), checks every value, and
//! reports *all* problems at once — syntax errors with file, line and column,
//! semantic errors with the path of the field (`units[1].overrides[3].amplitude`).
//! A valid scene maps onto [`serpens_model::network::NetworkBuilder`]
//! ([`Scene::network`]) and a resolved body ([`Scene::body`]).
//!
//! ```
//! let scene = serpens_scene::Scene::parse(r#"(
//!     units: [
//!         (name: "pitch", axis: Pitch, joints: 6, amplitude: 0.3, lag: 1.047),
//!         (name: "yaw",   axis: Yaw,   joints: 6, amplitude: 0.6, lag: 1.047),
//!     ],
//!     couplings: [(between: ("pitch", "yaw"), phase_bias: 0.785)],
//! )"#, "inline.ron").unwrap();
//! assert_eq!(scene.network().joint_count(), 12);
//! assert_eq!(scene.body().joints[1].unit, 1); // pitch, yaw, pitch, …
//! ```

pub mod optimize;
pub mod presets;
pub mod schema;
pub mod sweep;
mod validate;

use std::fmt;
use std::path::Path;

use serpens_model::body::{BodyJoint, BodySpec, SeriesElastic};
use serpens_model::dmp::{DesiredFunction, Harmonic};
use serpens_model::feedback::{FeedbackSignal, FeedbackSpec, PhaseFeedbackSpec, PiLaw};
pub use serpens_model::network::SpecError;
use serpens_model::network::{NetworkBuilder, NetworkSpec, TransitionTarget, UnitBuilder};
use serpens_model::random::SplitMix64;
use serpens_model::serpenoid::SerpenoidShape;
use serpens_model::terrain::{Course, Heightfield, Obstacle, Surface, Terrain};
use serpens_model::transition::{Transition, TransitionShape};

pub use schema::*;

/// A parsed, validated scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Scene name (the `name` field, else the file stem).
    pub name: String,
    /// Where it came from (for messages).
    pub origin: String,
    /// The file as written, with defaults filled in.
    pub file: SceneFile,
    robots: Vec<SceneRobot>,
    terrain: Terrain,
}

/// One robot of a scene, resolved: where it starts, its network and its body.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneRobot {
    /// Its name (the scene's for a scene of one robot); also its network's name.
    pub name: String,
    /// Head position `(x, y)` at the start (m).
    pub origin: [f64; 2],
    /// Direction the head points at the start (rad from +x).
    pub heading: f64,
    /// Its CPG network.
    pub network: NetworkSpec,
    /// Its body.
    pub body: BodySpec,
}

/// One problem with a scene.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SceneError {
    /// The file could not be read.
    Io {
        /// What went wrong.
        message: String,
    },
    /// RON syntax, or a field of the wrong type, missing or unknown.
    Syntax {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What was expected.
        message: String,
    },
    /// A value that parses but makes no sense, at a field path such as
    /// `units[1].overrides[3].amplitude` (the same field-path error as a
    /// network spec's, [`SpecError`]).
    Semantic(SpecError),
}

/// Every problem found in one scene.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneErrors {
    /// The file (or name) the scene came from.
    pub origin: String,
    /// The problems, in the order found.
    pub errors: Vec<SceneError>,
}

impl fmt::Display for SceneErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, e) in self.errors.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            // Control characters (a hostile name, a path) are shown escaped, never raw.
            let line = match e {
                SceneError::Io { message } => format!("{}: {message}", self.origin),
                SceneError::Syntax { line, column, message } => {
                    format!("{}:{line}:{column}: {message}", self.origin)
                }
                SceneError::Semantic(SpecError { path, message }) => {
                    format!("{}: {path}: {message}", self.origin)
                }
            };
            for c in line.chars() {
                match c {
                    c if c.is_control() => write!(f, "{}", c.escape_debug())?,
                    c => write!(f, "{c}")?,
                }
            }
        }
        Ok(())
    }
}

impl std::error::Error for SceneErrors {}

impl Scene {
    /// Read and parse a scene file.
    pub fn load(path: impl AsRef<Path>) -> Result<Scene, SceneErrors> {
        let path = path.as_ref();
        let origin = path.display().to_string();
        let io = |message: String| SceneErrors {
            origin: origin.clone(),
            errors: vec![SceneError::Io { message }],
        };
        let text = read_input(path).map_err(io)?;
        let _loading = Loading::enter(path);
        let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned());
        let references = References::Beside(path.parent().unwrap_or(Path::new("")).to_path_buf());
        Self::parse_named(&text, &origin, stem, &references)
    }

    /// Parse scene text; `origin` names it in messages, and scene references
    /// (`robots[].scene`) are files beside it.
    pub fn parse(text: &str, origin: &str) -> Result<Scene, SceneErrors> {
        let references =
            References::Beside(Path::new(origin).parent().unwrap_or(Path::new("")).to_path_buf());
        Self::parse_named(text, origin, None, &references)
    }

    /// A preset compiled into serpens (see [`presets`]); its scene
    /// references are other presets.
    pub fn from_preset(preset: &presets::Preset) -> Result<Scene, SceneErrors> {
        Self::parse_named(preset.text, &preset.origin(), Some(preset.name.to_string()), &References::Presets)
    }

    /// The scene `name` names, as the command line finds it: the file at that
    /// path when one exists, otherwise the preset of that name compiled into
    /// serpens (`serpens list`), so `Scene::find("sidewinding")` works from
    /// any directory.
    ///
    /// ```
    /// let scene = serpens_scene::Scene::find("sidewinding").unwrap();
    /// assert_eq!(scene.robots().len(), 1);
    /// ```
    pub fn find(name: impl AsRef<Path>) -> Result<Scene, SceneErrors> {
        Self::from_source(presets::Source::find(name.as_ref(), presets::PresetKind::Scene))
    }

    /// The scene a command names: a file, or a preset (see [`presets::Source`]).
    pub fn from_source(source: presets::Source<'_>) -> Result<Scene, SceneErrors> {
        match source {
            presets::Source::File(path) => Self::load(path),
            presets::Source::Preset(preset) => Self::from_preset(preset),
        }
    }

    fn parse_named(
        text: &str,
        origin: &str,
        stem: Option<String>,
        references: &References,
    ) -> Result<Scene, SceneErrors> {
        let fail = |errors| SceneErrors { origin: origin.to_string(), errors };
        let blank = text.lines().all(|l| {
            let l = l.trim();
            l.is_empty() || l.starts_with("//")
        });
        if blank {
            return Err(fail(vec![SceneError::Syntax {
                line: 1,
                column: 1,
                message: "the file is empty (nothing but blanks and comments): expected a scene `( units: [...], ... )`".into(),
            }]));
        }
        let file: SceneFile = parse_ron(text).map_err(|e| fail(vec![e]))?;
        let errors = validate::validate(&file);
        if !errors.is_empty() {
            return Err(fail(errors));
        }
        // A name taken from the file's stem names columns as a `name:` does.
        if file.name.is_none()
            && let Some(problem) = stem.as_deref().and_then(validate::unfit_for_columns)
        {
            return Err(fail(vec![SceneError::Semantic(SpecError {
                path: "name".into(),
                message: format!("{problem} (the file's name, as the scene has no `name:`; give it one)"),
            })]));
        }
        let name = file.name.clone().or(stem).unwrap_or_else(|| "scene".into());
        let dt = file.simulation.dt;
        let unstable = |path: String, network: &NetworkSpec| {
            let max_dt = network.max_stable_dt();
            (dt > max_dt).then(|| SceneError::Semantic(SpecError {
                path,
                message: format!(
                    "{} s is unstable for these couplings and gains: RK4 needs dt ≤ {} s (lower dt or the weights)",
                    serpens_model::readable(dt),
                    serpens_model::readable(max_dt)
                ),
            }))
        };
        let own = if file.units.is_empty() {
            None
        } else {
            let network = build_network(&file, &name)
                .map_err(|e| fail(e.0.into_iter().map(SceneError::Semantic).collect()))?;
            if let Some(e) = unstable("simulation.dt".into(), &network) {
                return Err(fail(vec![e]));
            }
            Some((network, resolve_body(&file)))
        };
        let robots = match &file.robots {
            None => {
                let (network, body) = own.expect("validated: a scene without robots has units");
                vec![SceneRobot { name: name.clone(), origin: [0.0, 0.0], heading: 0.0, network, body }]
            }
            Some(list) => {
                let mut robots = Vec::new();
                let mut errors = Vec::new();
                for (i, r) in list.iter().enumerate() {
                    let at = format!("robots[{i}].scene");
                    let resolved =
                        match &r.scene {
                            None => Ok(own.clone().expect("validated: a robot without a scene needs units")),
                            Some(path) => references.robot(path, &at).and_then(|(network, body)| {
                                match unstable(at.clone(), &network) {
                                    Some(e) => Err(vec![e]),
                                    None => Ok((network, body)),
                                }
                            }),
                        };
                    match resolved {
                        Ok((mut network, body)) => {
                            network.name = r.name.clone();
                            robots.push(SceneRobot {
                                name: r.name.clone(),
                                origin: [r.origin.0, r.origin.1],
                                heading: r.heading,
                                network,
                                body,
                            });
                        }
                        Err(e) => errors.extend(e),
                    }
                }
                if !errors.is_empty() {
                    return Err(fail(errors));
                }
                robots
            }
        };
        let terrain = resolve_terrain(&file.ground, references).map_err(|e| fail(vec![e]))?;
        let parameters = file.parameters.clone();
        let mut scene = Scene { name, origin: origin.to_string(), file, robots, terrain };
        for (i, p) in parameters.iter().enumerate() {
            let at = |field: &str, message: String| {
                fail(vec![SceneError::Semantic(SpecError {
                    path: format!("parameters[{i}].{field}"),
                    message,
                })])
            };
            let target = scene.resolve(&p.target).map_err(|m| at("target", m))?;
            if let Some(problem) = validate::value_problem(&p.target, p.value) {
                return Err(at("value", problem));
            }
            scene.set_parameter(target, p.value).map_err(|m| at("target", m))?;
        }
        Ok(scene)
    }

    /// The ground every robot of the scene moves on (this file's `ground`;
    /// a referenced scene's is not used).
    pub fn terrain(&self) -> &Terrain {
        &self.terrain
    }

    /// The course the terrain metrics measure (this file's `course`).
    pub fn course(&self) -> Option<Course> {
        self.file.course.map(|c| Course { direction: c.direction, goal: c.goal })
    }

    /// This scene as a RON scene file with `parameters` added to its own
    /// (every field written out); loading it gives this scene with those
    /// parameters set. Files it names relative to itself (a heights file,
    /// robots' scenes) are named by their absolute paths, so the text may
    /// be saved anywhere.
    pub fn to_ron_with(&self, parameters: &[ParameterSettings]) -> Result<String, String> {
        let mut file = self.file.clone();
        file.parameters.extend_from_slice(parameters);
        let beside = Path::new(&self.origin).parent().unwrap_or(Path::new("."));
        let absolute = |name: &mut String| -> Result<(), String> {
            if Path::new(name.as_str()).is_relative() {
                let resolved = std::fs::canonicalize(beside.join(&*name))
                    .map_err(|e| format!("{}: cannot resolve {name}: {e}", self.origin))?;
                *name = resolved.display().to_string();
            }
            Ok(())
        };
        if let SurfaceSettings::Heights { file: heights, .. } = &mut file.ground.surface {
            absolute(heights)?;
        }
        for robot in file.robots.iter_mut().flatten() {
            if let Some(scene) = &mut robot.scene {
                absolute(scene)?;
            }
        }
        let config = ron::ser::PrettyConfig::new()
            .extensions(ron::extensions::Extensions::IMPLICIT_SOME)
            .struct_names(false);
        ron::ser::to_string_pretty(&file, config).map_err(|e| format!("cannot write the scene: {e}"))
    }

    /// The robots of the scene: one, unless it lists `robots`.
    pub fn robots(&self) -> &[SceneRobot] {
        &self.robots
    }

    /// The CPG network of the (first) robot.
    pub fn network(&self) -> &NetworkSpec {
        &self.robots[0].network
    }

    /// The parameter `named` names in the (first) robot's network, or why it
    /// names nothing or cannot move (an unknown unit, joint or coupling, a
    /// pair parameter of joint 0, a harmonic a joint lacks): the one check
    /// behind `parameters`, sweep axes and optimization axes, the rules the
    /// network's own transitions follow ([`NetworkSpec::resolve`]).
    pub fn resolve(&self, named: &NamedParameter) -> Result<TransitionTarget, String> {
        self.network().resolve(named)
    }

    /// The (first) robot's body, resolved: joint order, axes, links, motors, friction.
    pub fn body(&self) -> &BodySpec {
        &self.robots[0].body
    }

    /// Simulation settings.
    pub fn simulation(&self) -> &SimulationSettings {
        &self.file.simulation
    }

    /// This scene with one network parameter set for the whole run (see
    /// [`NetworkSpec::set_parameter`]), checked like a scene file.
    /// Scenes of several robots are refused: which robot a parameter
    /// belongs to would be ambiguous.
    pub fn with_parameter(&self, target: TransitionTarget, value: f64) -> Result<Scene, String> {
        let mut scene = self.clone();
        scene.set_parameter(target, value)?;
        Ok(scene)
    }

    /// [`Self::with_parameter`] in place: a scene's `parameters` are applied
    /// one after the other without a copy of the scene each (linear in their
    /// number).
    fn set_parameter(&mut self, target: TransitionTarget, value: f64) -> Result<(), String> {
        if self.robots.len() != 1 {
            return Err(self.several_robots("a parameter is set only in a scene of one robot"));
        }
        let dt = self.simulation().dt;
        let network = &mut self.robots[0].network;
        if !network.set_parameter(target, value) {
            return Err(format!("{target:?} names nothing in this scene"));
        }
        network.validate().map_err(|e| e.to_string())?;
        let max_dt = network.max_stable_dt();
        if dt > max_dt {
            let (value, dt, max_dt) = (
                serpens_model::readable(value),
                serpens_model::readable(dt),
                serpens_model::readable(max_dt),
            );
            return Err(format!("with {value}, dt = {dt} s is unstable (RK4 needs dt ≤ {max_dt} s)"));
        }
        Ok(())
    }

    /// "`origin` places N robots; `why`": why a command that varies one
    /// robot's parameters refuses this scene.
    pub(crate) fn several_robots(&self, why: &str) -> String {
        format!("{} places {} robots; {why}", self.origin, self.robots.len())
    }

    /// Settings that are valid but probably not what was meant: a joint whose
    /// desired motion `|γ| + |A| + Σ(|a_m| + |b_m|)` reaches beyond the joint
    /// limit (the motor will push it against its stop). The run goes on; the
    /// command is not clamped, so the CPG's output stays as specified.
    pub fn warnings(&self) -> Vec<String> {
        let several = self.robots.len() > 1;
        self.robots
            .iter()
            .flat_map(|r| {
                let prefix = if several { format!("robot `{}`: ", r.name) } else { String::new() };
                reach_warnings(&r.network, &r.body).into_iter().map(move |w| format!("{prefix}{w}"))
            })
            .collect()
    }
}

/// Largest scene or sweep file read, in bytes.
pub const MAX_INPUT_BYTES: u64 = 16 << 20;

/// The text of an input file: a regular file (not a directory, pipe, device
/// or socket) of at most [`MAX_INPUT_BYTES`], UTF-8, a leading byte-order mark
/// skipped. Errors say what is wrong, without the path.
pub fn read_input(path: &Path) -> Result<String, String> {
    read_text_at_most(path, MAX_INPUT_BYTES)
}

/// Largest table `--resume` reads back (a sweep's or an optimization's log), in bytes.
pub const MAX_TABLE_BYTES: u64 = 1 << 30;

/// A table to resume from, read as every input is (a regular file, UTF-8),
/// up to [`MAX_TABLE_BYTES`]: a FIFO, a device or a link to one is refused
/// at once instead of hanging or reading without end.
pub fn read_table(path: &Path) -> Result<String, String> {
    read_text_at_most(path, MAX_TABLE_BYTES)
}

/// The UTF-8 text of a regular file of at most `max` bytes (a BOM dropped).
fn read_text_at_most(path: &Path, max: u64) -> Result<String, String> {
    let bytes = read_bytes_at_most(path, max)?;
    let text = String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let bytes = e.as_bytes();
        let before = String::from_utf8_lossy(&bytes[..at]);
        let line = before.matches('\n').count() + 1;
        let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        format!("not UTF-8 text: byte 0x{:02X} at line {line}, column {column}", bytes[at])
    })?;
    Ok(match text.strip_prefix('\u{feff}') {
        Some(rest) => rest.to_string(),
        None => text,
    })
}

/// The bytes of an input file, refused (with why) if it is not a regular
/// file or longer than [`MAX_INPUT_BYTES`].
pub fn read_input_bytes(path: &Path) -> Result<Vec<u8>, String> {
    read_bytes_at_most(path, MAX_INPUT_BYTES)
}

/// The bytes of a regular file of at most `max` bytes, or why not.
fn read_bytes_at_most(path: &Path, max: u64) -> Result<Vec<u8>, String> {
    use std::io::Read as _;
    let meta = std::fs::metadata(path).map_err(|e| format!("cannot read: {e}"))?;
    if meta.is_dir() {
        return Err("is a directory, not a file".into());
    }
    if !meta.is_file() {
        return Err("is not a regular file (a pipe, device or socket): name a file".into());
    }
    let too_large = |size: u64| format!("is {size} bytes long; an input may have at most {max}");
    if meta.len() > max {
        return Err(too_large(meta.len()));
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(max + 1).read_to_end(&mut bytes))
        .map_err(|e| format!("cannot read: {e}"))?;
    if bytes.len() as u64 > max {
        return Err(too_large(bytes.len() as u64));
    }
    Ok(bytes)
}

/// The scene files being loaded on this thread, outermost first (to find
/// cycles of references), and the robots read during the outermost load (a
/// file named many times is read once).
#[derive(Default)]
struct LoadState {
    chain: Vec<std::path::PathBuf>,
    robots: std::collections::HashMap<std::path::PathBuf, Result<(NetworkSpec, BodySpec), Vec<SceneError>>>,
}

thread_local! {
    static LOADING: std::cell::RefCell<LoadState> = std::cell::RefCell::new(LoadState::default());
}

/// A file's identity for [`LoadState`]: its canonical path (or the path as given).
fn identity(path: &Path) -> std::path::PathBuf {
    std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
}

/// The terrain of `ground` (validated): noise generated, a heights file read.
fn resolve_terrain(ground: &GroundSettings, references: &References) -> Result<Terrain, SceneError> {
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
    Ok(Terrain { surface, obstacles, friction: ground.friction })
}

/// A heights file, centred on the origin, `cell` apart, each height times
/// `scale`, at least 2 × 2:
/// - CSV: one grid row per line (row 0 at the lowest y), heights in metres
///   separated by commas, every row as long as the first;
/// - PNG (by its `.png` extension): a grayscale image (8 or 16 bits, any
///   alpha ignored) seen from above, its top row at the highest y; black is
///   height 0, white height `scale`.
fn read_heights(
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

fn too_many_heights() -> String {
    format!("more than {} heights", validate::MAX_HEIGHTFIELD_POINTS)
}

/// The rows of a CSV heights file (row 0 first), each height times `scale`.
fn csv_heights(path: &Path, scale: f64) -> Result<Vec<Vec<f64>>, String> {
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
fn png_heights(path: &Path, scale: f64) -> Result<Vec<Vec<f64>>, String> {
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

/// Where the scene files a scene refers to (`robots[].scene`) are found.
pub(crate) enum References {
    /// Files, relative to this directory (the referring file's).
    Beside(std::path::PathBuf),
    /// The presets compiled into serpens, by file name.
    Presets,
}

impl References {
    /// The robot of the scene `reference` names, for `robots[i].scene` (its
    /// errors are reported at `at`).
    pub(crate) fn robot(
        &self,
        reference: &str,
        at: &str,
    ) -> Result<(NetworkSpec, BodySpec), Vec<SceneError>> {
        match self {
            References::Beside(base) => robot_of(&base.join(reference), at),
            References::Presets => {
                let semantic =
                    |message: String| SceneError::Semantic(SpecError { path: at.to_string(), message });
                match presets::referenced(reference) {
                    Some(preset) => robot_of_scene(Scene::from_preset(preset), preset.file, &semantic),
                    None => Err(vec![semantic(format!("{reference}: names no preset scene"))]),
                }
            }
        }
    }
}

/// Membership of one file in the chain of loads, left when dropped.
struct Loading;

impl Loading {
    fn enter(path: &Path) -> Loading {
        LOADING.with(|l| l.borrow_mut().chain.push(identity(path)));
        Loading
    }
}

impl Drop for Loading {
    fn drop(&mut self) {
        LOADING.with(|l| {
            let mut l = l.borrow_mut();
            l.chain.pop();
            if l.chain.is_empty() {
                l.robots.clear();
            }
        });
    }
}

/// The robot of the scene file at `path`, for `robots[i].scene` (its errors
/// are reported at `at`); a file that places robots itself is refused, and
/// so is a file that is not a `.ron` scene (its content is never echoed) or
/// that is already being loaded (a cycle, named file by file).
fn robot_of(path: &Path, at: &str) -> Result<(NetworkSpec, BodySpec), Vec<SceneError>> {
    let semantic = |message: String| SceneError::Semantic(SpecError { path: at.to_string(), message });
    if path.extension().is_none_or(|e| e != "ron") {
        return Err(vec![semantic(format!("{}: must name a `.ron` scene file", path.display()))]);
    }
    let id = identity(path);
    let (cycle, cached) = LOADING.with(|l| {
        let l = l.borrow();
        let cycle = l.chain.iter().position(|p| *p == id).map(|start| {
            let files: Vec<String> =
                l.chain[start..].iter().chain([&id]).map(|p| p.display().to_string()).collect();
            files.join(" → ")
        });
        (cycle, l.robots.get(&id).cloned())
    });
    if let Some(cycle) = cycle {
        return Err(vec![semantic(format!("a cycle of scene references: {cycle}"))]);
    }
    if let Some(cached) = cached {
        return cached;
    }
    let robot = read_robot(path, &semantic);
    LOADING.with(|l| l.borrow_mut().robots.insert(id, robot.clone()));
    robot
}

fn read_robot(
    path: &Path,
    semantic: &dyn Fn(String) -> SceneError,
) -> Result<(NetworkSpec, BodySpec), Vec<SceneError>> {
    robot_of_scene(Scene::load(path), &path.display().to_string(), semantic)
}

/// The one robot of a loaded referenced scene (`name` in messages).
fn robot_of_scene(
    scene: Result<Scene, SceneErrors>,
    name: &str,
    semantic: &dyn Fn(String) -> SceneError,
) -> Result<(NetworkSpec, BodySpec), Vec<SceneError>> {
    let scene = scene.map_err(|e| vec![semantic(e.to_string().replace('\n', "; "))])?;
    if scene.file.robots.is_some() {
        return Err(vec![semantic(format!("{name} places robots itself; name a scene of one robot"))]);
    }
    let [robot] = <[SceneRobot; 1]>::try_from(scene.robots).expect("a scene without robots has one");
    Ok((robot.network, robot.body))
}

/// Joints whose desired motion reaches beyond the joint limit (see [`Scene::warnings`]).
fn reach_warnings(network: &NetworkSpec, body: &BodySpec) -> Vec<String> {
    let limit = body.joint_limit;
    let mut out = Vec::new();
    for (u, unit) in network.units.iter().enumerate() {
        // One line per unit: the joints that reach beyond the limit, and how far.
        let reaches: Vec<(usize, f64)> = unit
            .joints
            .iter()
            .enumerate()
            .map(|(k, joint)| {
                let d = &joint.desired;
                let harmonics: f64 = d.harmonics.iter().map(|h| h.sin.abs() + h.cos.abs()).sum();
                (k, d.offset.abs() + d.amplitude.abs() + harmonics)
            })
            .filter(|&(_, reach)| reach > limit)
            .collect();
        let Some(furthest) = reaches.iter().map(|r| r.1).reduce(f64::max) else { continue };
        let reach = if furthest < 1e4 { format!("{furthest:.4}") } else { format!("{furthest:.3e}") };
        let joints = if reaches.len() == unit.joints.len() && reaches.len() > 1 {
            format!("joints 0–{}", reaches.len() - 1)
        } else if let [(k, _)] = reaches[..] {
            format!("joint {k}")
        } else {
            let list: Vec<String> = reaches.iter().map(|(k, _)| k.to_string()).collect();
            format!("joints {}", list.join(", "))
        };
        let up_to = if reaches.len() > 1 { "up to " } else { "" };
        out.push(format!(
            "units[{u}] (`{}`) {joints}: the desired motion reaches {up_to}{reach} rad, beyond the joint limit ±{limit:.4} rad; the joints will run into their stops",
            unit.name
        ));
    }
    out
}

/// Strict RON with implicit `Some`, as every serpens file is read.
pub(crate) fn parse_ron<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, SceneError> {
    ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
        .with_recursion_limit(64)
        .from_str(text)
        .map_err(|e| {
            let (line, column) = (e.span.start.line, e.span.start.col);
            let message = fraction_for_integer(text, line, column).unwrap_or_else(|| e.code.to_string());
            SceneError::Syntax { line, column, message }
        })
}

/// A clearer message for RON's "Expected comma" at the `.` of a number where
/// a whole number is expected (`joints: 6.5`): the parser read `6` and then
/// stopped at the fraction.
fn fraction_for_integer(text: &str, line: usize, column: usize) -> Option<String> {
    let row: Vec<char> = text.lines().nth(line.checked_sub(1)?)?.chars().collect();
    let at = column.checked_sub(1)?;
    if row.get(at) != Some(&'.') || !row.get(at.checked_sub(1)?)?.is_ascii_digit() {
        return None;
    }
    let is_number = |c: &char| c.is_ascii_digit() || matches!(c, '.' | 'e' | 'E' | '+' | '-');
    let start = row[..at].iter().rposition(|c| !is_number(c)).map_or(0, |p| p + 1);
    let end = row[at..].iter().position(|c| !is_number(c)).map_or(row.len(), |p| at + p);
    let number: String = row[start..end].iter().collect();
    Some(format!("expected a whole number here, found `{number}`"))
}

/// The network parameter a target names, if it exists in `file`.
pub(crate) fn resolve_target(file: &SceneFile, target: &NamedParameter) -> Option<TransitionTarget> {
    let unit = |name: &str| file.units.iter().position(|u| u.name == name);
    Some(match target {
        NamedParameter::Unit(u, parameter) => {
            TransitionTarget::Unit { unit: unit(u)?, parameter: *parameter }
        }
        NamedParameter::Joint(u, joint, parameter) => {
            let unit = unit(u)?;
            (*joint < file.units[unit].joints).then_some(())?;
            TransitionTarget::Joint { unit, joint: *joint, parameter: *parameter }
        }
        NamedParameter::Coupling(a, b, parameter) => {
            let coupling =
                validate::couplings(file).iter().position(|c| (&c.between.0, &c.between.1) == (a, b))?;
            TransitionTarget::Coupling { coupling, parameter: *parameter }
        }
        NamedParameter::Mask(parameter) => TransitionTarget::Mask { parameter: *parameter },
    })
}

fn harmonics(list: &[HarmonicSettings]) -> Vec<Harmonic> {
    list.iter().map(|h| Harmonic { order: h.order, sin: h.sin, cos: h.cos }).collect()
}

/// Map a validated file onto the network builder.
fn build_network(file: &SceneFile, name: &str) -> Result<NetworkSpec, serpens_model::network::SpecErrors> {
    let mut rng = SplitMix64(file.simulation.seed);
    let random = file.simulation.initial_phases == InitialPhases::Random;
    let mut draw = move || if random { rng.next_unit() * std::f64::consts::TAU } else { 0.0 };
    let rhythm_phases: Vec<f64> =
        file.units.iter().map(|u| u.initial_phase.unwrap_or_else(&mut draw)).collect();
    let mut builder = NetworkBuilder::new(name).mask(file.mask);
    for (unit, rhythm_phase) in file.units.iter().zip(rhythm_phases) {
        let (amplitude, lag, offset) = match unit.shape {
            Some(s) => {
                let wave = SerpenoidShape { a: s.a, b: s.b, c: s.c }.joint_wave(unit.joints);
                (wave.alpha, wave.lag(), wave.gamma)
            }
            None => (unit.amplitude.unwrap_or(0.0), unit.lag.unwrap_or(0.0), unit.offset.unwrap_or(0.0)),
        };
        let desired = DesiredFunction { offset, amplitude, harmonics: harmonics(&unit.harmonics) };
        let mut b = UnitBuilder::new(&unit.name, unit.joints)
            .frequency(unit.frequency)
            .weight(unit.weight)
            .lag(lag)
            .desired(desired.clone())
            .gains(unit.motoneuron)
            .initial_phase(rhythm_phase);
        if unit.drive_weight.is_some() || unit.drive_phase_bias != 0.0 {
            b = b.drive(unit.drive_weight.unwrap_or(unit.weight), unit.drive_phase_bias);
        }
        for k in 0..unit.joints {
            let o = unit.overrides.get(&k);
            let phase = o.and_then(|o| o.initial_phase).unwrap_or_else(&mut draw);
            b = b.joint_initial_phase(k, phase);
            let Some(o) = o else { continue };
            b = b.joint_desired(
                k,
                DesiredFunction {
                    offset: o.offset.unwrap_or(desired.offset),
                    amplitude: o.amplitude.unwrap_or(desired.amplitude),
                    harmonics: o.harmonics.as_deref().map_or_else(|| desired.harmonics.clone(), harmonics),
                },
            );
            if let Some(m) = &o.motoneuron {
                b = b.joint_gains(k, m.over(unit.motoneuron));
            }
            if let Some(f) = o.frequency {
                b = b.joint_frequency(k, f);
            }
            if let Some(w) = o.weight {
                b = b.joint_weight(k, w);
            }
            if let Some(lag) = o.lag {
                b = b.joint_lag(k, lag);
            }
            if o.initial_y.is_some() || o.initial_z.is_some() {
                b = b.joint_initial_state(k, o.initial_y.unwrap_or(0.0), o.initial_z.unwrap_or(0.0));
            }
        }
        builder = builder.unit(b);
    }
    for c in validate::couplings(file) {
        builder = builder.rhythm_coupling(&c.between.0, &c.between.1, c.weight, c.phase_bias);
    }
    for t in &file.transitions {
        let transition = Transition {
            shape: match t.shape {
                ShapeSettings::Sigmoid => TransitionShape::Sigmoid { steepness: t.steepness },
                ShapeSettings::Smootherstep => TransitionShape::Smootherstep,
                ShapeSettings::Step => TransitionShape::Step,
            },
            start: t.start,
            duration: t.duration,
            to: t.to,
        };
        builder = match &t.target {
            NamedParameter::Unit(u, p) => builder.unit_transition(u, *p, transition),
            NamedParameter::Joint(u, k, p) => builder.joint_transition(u, *k, *p, transition),
            NamedParameter::Coupling(a, b, p) => builder.coupling_transition(a, b, *p, transition),
            NamedParameter::Mask(p) => builder.mask_transition(*p, transition),
        };
    }
    let (controllers, phase) = resolve_feedback(file);
    for controller in controllers {
        builder = builder.feedback(controller);
    }
    for feedback in phase {
        builder = builder.phase_feedback(feedback);
    }
    builder.build()
}

/// The controllers and phase feedbacks of a validated file.
fn resolve_feedback(file: &SceneFile) -> (Vec<FeedbackSpec>, Vec<PhaseFeedbackSpec>) {
    let mut names = validate::feedback_names(file).into_iter().map(|(name, _)| name);
    let controllers = file
        .feedback
        .iter()
        .zip(names.by_ref())
        .filter_map(|(f, name)| {
            Some(FeedbackSpec {
                name,
                signal: match f.signal {
                    SignalSettings::HoldHeading => FeedbackSignal::Heading { target: None },
                    SignalSettings::Heading(h) => FeedbackSignal::Heading { target: Some(h) },
                    SignalSettings::Target(x, y) => FeedbackSignal::Target { point: [x, y] },
                },
                law: PiLaw {
                    kp: f.kp,
                    ki: f.ki,
                    min: f.min,
                    max: f.max,
                    max_rate: f.max_rate.unwrap_or(f64::INFINITY),
                },
                output: resolve_target(file, &f.output)?,
                period: f.period,
                start: f.start,
            })
        })
        .collect();
    let phase = file
        .phase_feedback
        .iter()
        .zip(names)
        .map(|(f, name)| PhaseFeedbackSpec {
            name,
            signal: f.signal,
            units: f
                .units
                .iter()
                .flatten()
                .filter_map(|n| file.units.iter().position(|u| &u.name == n))
                .collect(),
            sigma: f.sigma,
            time_constant: f.time_constant,
            start: f.start,
        })
        .collect();
    (controllers, phase)
}

/// Joint order, axes and the rest of the body.
fn resolve_body(file: &SceneFile) -> BodySpec {
    let order = validate::joint_order(file);
    let mut seen = vec![0; file.units.len()];
    let joints = order
        .into_iter()
        .map(|unit| {
            let index = seen[unit];
            seen[unit] += 1;
            let axis = match file.units[unit].axis {
                JointAxis::Pitch => serpens_model::body::PITCH_AXIS,
                JointAxis::Yaw => serpens_model::body::YAW_AXIS,
                JointAxis::Vector(x, y, z) => {
                    let n = (x * x + y * y + z * z).sqrt();
                    [x / n, y / n, z / n]
                }
            };
            let names = |e: &&SeriesElasticSettings| {
                e.unit.as_ref().is_none_or(|n| *n == file.units[unit].name)
                    && e.joint.is_none_or(|k| k == index)
            };
            let series_elastic = file
                .body
                .series_elastic
                .iter()
                .rfind(names)
                .map(|e| SeriesElastic { stiffness: e.stiffness, damping: e.damping });
            BodyJoint { unit, index, axis, series_elastic }
        })
        .collect();
    let b = &file.body;
    BodySpec {
        joints,
        link: b.link,
        motor: b.motor,
        joint_limit: b.joint_limit,
        friction: b.friction,
        joint_model: b.joints,
        solver_iterations: b.solver_iterations.unwrap_or(b.joints.default_solver_iterations()),
        pgs_iterations: b.pgs_iterations.unwrap_or(b.joints.default_pgs_iterations()),
    }
}
