//! Loading a scene: the file parsed (strict RON, errors at line and
//! column), validated, its references to other scene files followed (once
//! each, cycles refused), its robots and terrain resolved.

use super::*;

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

    pub(crate) fn parse_named(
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
        let mut terrain = resolve_terrain(&file.ground, references).map_err(|e| fail(vec![e]))?;
        terrain.media = resolve_media(&file.media);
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
}

/// The scene files being loaded on this thread, outermost first (to find
/// cycles of references), and the robots read during the outermost load (a
/// file named many times is read once).
#[derive(Default)]
pub(crate) struct LoadState {
    pub(crate) chain: Vec<std::path::PathBuf>,
    pub(crate) robots:
        std::collections::HashMap<std::path::PathBuf, Result<(NetworkSpec, BodySpec), Vec<SceneError>>>,
}

thread_local! {
    static LOADING: std::cell::RefCell<LoadState> = std::cell::RefCell::new(LoadState::default());
}

/// A file's identity for [`LoadState`]: its canonical path (or the path as given).
pub(crate) fn identity(path: &Path) -> std::path::PathBuf {
    std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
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
pub(crate) struct Loading;

impl Loading {
    pub(crate) fn enter(path: &Path) -> Loading {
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
pub(crate) fn robot_of(path: &Path, at: &str) -> Result<(NetworkSpec, BodySpec), Vec<SceneError>> {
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

pub(crate) fn read_robot(
    path: &Path,
    semantic: &dyn Fn(String) -> SceneError,
) -> Result<(NetworkSpec, BodySpec), Vec<SceneError>> {
    robot_of_scene(Scene::load(path), &path.display().to_string(), semantic)
}

/// The one robot of a loaded referenced scene (`name` in messages).
pub(crate) fn robot_of_scene(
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
pub(crate) fn reach_warnings(network: &NetworkSpec, body: &BodySpec) -> Vec<String> {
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
pub(crate) fn fraction_for_integer(text: &str, line: usize, column: usize) -> Option<String> {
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
