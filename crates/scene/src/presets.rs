//! The scenes that ship with serpens, compiled in: every file of `scenes/`,
//! `scenes/sweeps/` and `scenes/optimize/`, found by name wherever serpens runs.
//!
//! A command that takes a scene (or a sweep) reads the file when one exists
//! at the path it is given, and otherwise looks the argument up here by name
//! (`serpens run sidewinding`, `serpens sweep sidewinding_grid`; a trailing
//! `.ron` is allowed). Scene references inside a preset (`robots[].scene`,
//! a sweep's `scene`) resolve to the other presets by file name, so a preset
//! never depends on the working directory.
//!
//! ```
//! use serpens_scene::presets;
//! let sidewinding = presets::find("sidewinding").unwrap();
//! assert!(sidewinding.description().starts_with("the paper's fastest 3D gait"));
//! let scene = sidewinding.scene().unwrap();
//! assert_eq!(scene.network().joint_count(), 12);
//! ```

use std::path::Path;

/// What a preset is: a scene of robots, or a sweep over a scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PresetKind {
    /// A scene (`serpens run`, `check`, `export-mjcf`, `plot`).
    Scene,
    /// A parameter sweep (`serpens sweep`).
    Sweep,
    /// A parameter search (`serpens optimize`).
    Optimization,
}

/// One preset: its name, its file in the repository and its text.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Preset {
    /// The name it is found by (the file stem).
    pub name: &'static str,
    /// Its file, relative to the repository root (`scenes/sidewinding.ron`).
    pub file: &'static str,
    /// A scene or a sweep.
    pub kind: PresetKind,
    /// The file's text.
    pub text: &'static str,
}

macro_rules! presets {
    ($($kind:ident $dir:literal $name:literal),* $(,)?) => {
        &[$(Preset {
            name: $name,
            file: concat!($dir, $name, ".ron"),
            kind: PresetKind::$kind,
            text: include_str!(concat!("../../../", $dir, $name, ".ron")),
        }),*]
    };
}

/// Every preset, scenes first, each group by name.
pub const PRESETS: &[Preset] = presets![
    Scene "scenes/" "circular_travelling_wave",
    Scene "scenes/" "figure8",
    Scene "scenes/" "lateral_rolling",
    Scene "scenes/" "lateral_undulation",
    Scene "scenes/" "lateral_undulation_torque_feedback",
    Scene "scenes/" "mud_patch",
    Scene "scenes/" "rolling_to_sidewinding",
    Scene "scenes/" "shore",
    Scene "scenes/" "sidewinding",
    Scene "scenes/" "sidewinding_2x10",
    Scene "scenes/" "sidewinding_heading_hold",
    Scene "scenes/" "sidewinding_to_target",
    Scene "scenes/" "spinning",
    Scene "scenes/" "swimming",
    Scene "scenes/" "terrain_pegs",
    Scene "scenes/" "terrain_rough",
    Scene "scenes/" "terrain_slope",
    Scene "scenes/" "three_units",
    Scene "scenes/" "two_snakes",
    Scene "scenes/" "vertical_undulation",
    Sweep "scenes/sweeps/" "sidewinding_grid",
    Optimization "scenes/optimize/" "sidewinding_rough",
];

impl Preset {
    /// The description from the file's header: the first sentence of its
    /// first comment paragraph, after `// name — `.
    pub fn description(&self) -> String {
        let paragraph: Vec<&str> = self
            .text
            .lines()
            .map_while(|l| l.trim().strip_prefix("//").map(str::trim))
            .take_while(|l| !l.is_empty())
            .collect();
        let joined = paragraph.join(" ");
        let text = joined.split_once(" — ").map_or(joined.as_str(), |(_, rest)| rest);
        let sentence = text.split_once(". ").map_or(text, |(first, _)| first);
        sentence.trim_end_matches('.').to_string()
    }

    /// Where it is named in messages: `scenes/sidewinding.ron (preset)`.
    pub fn origin(&self) -> String {
        format!("{} (preset)", self.file)
    }

    /// The preset as a scene (for [`PresetKind::Scene`]).
    pub fn scene(&self) -> Result<crate::Scene, crate::SceneErrors> {
        crate::Scene::from_preset(self)
    }
}

/// The preset called `name` (a trailing `.ron` is allowed), of either kind.
pub fn find(name: &str) -> Option<&'static Preset> {
    let name = name.strip_suffix(".ron").unwrap_or(name);
    PRESETS.iter().find(|p| p.name == name)
}

/// The preset a scene reference inside a preset names: by its file name, so
/// `"sidewinding.ron"` and `"../sidewinding.ron"` both find `sidewinding`.
pub(crate) fn referenced(reference: &str) -> Option<&'static Preset> {
    let file = Path::new(reference).file_name()?.to_str()?;
    PRESETS.iter().find(|p| p.kind == PresetKind::Scene && p.file.ends_with(&format!("/{file}")))
}

/// Where a command's scene or sweep comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source<'a> {
    /// A file at this path.
    File(&'a Path),
    /// A preset compiled into serpens.
    Preset(&'static Preset),
}

impl<'a> Source<'a> {
    /// `arg` as a file when anything exists at that path; otherwise the
    /// preset of that name and `kind`; otherwise the file (whose reading
    /// then reports that it does not exist, with the presets to choose from).
    pub fn find(arg: &'a Path, kind: PresetKind) -> Source<'a> {
        if arg.symlink_metadata().is_ok() {
            return Source::File(arg);
        }
        let preset = arg.to_str().and_then(find).filter(|p| p.kind == kind);
        preset.map_or(Source::File(arg), Source::Preset)
    }

    /// [`Self::find`], or why `arg` is neither a file that can be read nor a
    /// preset of `kind`: `PATH: cannot read: …; nor is it a preset scene
    /// (presets: …; `serpens list` describes them)`.
    pub fn existing(arg: &'a Path, kind: PresetKind) -> Result<Source<'a>, String> {
        let source = Source::find(arg, kind);
        if let Source::File(p) = source
            && let Err(e) = p.symlink_metadata()
        {
            let what = match kind {
                PresetKind::Scene => "scene",
                PresetKind::Sweep => "sweep",
                PresetKind::Optimization => "optimization",
            };
            return Err(format!(
                "{}: cannot read: {e}; nor is it a preset {what} (presets: {}; `serpens list` describes them)",
                p.display(),
                names(kind).join(", ")
            ));
        }
        Ok(source)
    }

    /// The name of the run: the preset's, or the file stem.
    pub fn stem(&self) -> String {
        match self {
            Source::File(path) => {
                path.file_stem().map_or_else(|| "run".into(), |s| s.to_string_lossy().into_owned())
            }
            Source::Preset(p) => p.name.to_string(),
        }
    }
}

/// `serpens list`: every preset with its description, one per line, scenes,
/// sweeps, then optimizations.
pub fn listing() -> String {
    let width = PRESETS.iter().map(|p| p.name.len()).max().unwrap_or(0);
    let mut out = String::new();
    let kinds = [
        (PresetKind::Scene, "scenes"),
        (PresetKind::Sweep, "sweeps"),
        (PresetKind::Optimization, "optimizations"),
    ];
    for (kind, title) in kinds {
        out.push_str(title);
        out.push_str(":\n");
        for p in PRESETS.iter().filter(|p| p.kind == kind) {
            out.push_str(&format!("  {:width$}  {}\n", p.name, p.description()));
        }
    }
    out
}

/// The names of the presets of `kind`, for "no such file" messages.
pub fn names(kind: PresetKind) -> Vec<&'static str> {
    PRESETS.iter().filter(|p| p.kind == kind).map(|p| p.name).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every `.ron` file of `scenes/`, `scenes/sweeps/` and `scenes/optimize/` is a preset, and
    /// every preset is such a file with the same text: a new scene file
    /// cannot be forgotten here.
    #[test]
    fn the_presets_are_exactly_the_scene_files() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let mut files: Vec<String> = ["scenes", "scenes/sweeps", "scenes/optimize"]
            .iter()
            .flat_map(|dir| {
                std::fs::read_dir(root.join(dir))
                    .unwrap()
                    .map(|e| e.unwrap().path())
                    .filter(|p| p.extension().is_some_and(|e| e == "ron"))
                    .map(move |p| format!("{dir}/{}", p.file_name().unwrap().to_str().unwrap()))
            })
            .collect();
        files.sort();
        let mut listed: Vec<String> = PRESETS.iter().map(|p| p.file.to_string()).collect();
        listed.sort();
        assert_eq!(files, listed);
        for p in PRESETS {
            assert_eq!(std::fs::read_to_string(root.join(p.file)).unwrap(), p.text, "{}", p.file);
        }
    }

    #[test]
    fn every_preset_loads_and_has_a_description() {
        for p in PRESETS {
            assert!(!p.description().is_empty() && !p.description().contains("//"), "{}", p.name);
            match p.kind {
                PresetKind::Scene => {
                    p.scene().unwrap_or_else(|e| panic!("{e}"));
                }
                PresetKind::Sweep => {
                    crate::sweep::Sweep::from_preset(p).unwrap_or_else(|e| panic!("{e}"));
                }
                PresetKind::Optimization => {
                    crate::optimize::Optimization::from_preset(p).unwrap_or_else(|e| panic!("{e}"));
                }
            }
        }
    }

    #[test]
    fn a_preset_of_several_robots_resolves_its_references_to_presets() {
        let scene = find("two_snakes").unwrap().scene().unwrap();
        let from_files =
            crate::Scene::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/two_snakes.ron"))
                .unwrap();
        assert_eq!(scene.robots(), from_files.robots());
        assert_eq!(scene.origin, "scenes/two_snakes.ron (preset)");
    }

    #[test]
    fn names_are_found_with_or_without_the_extension_and_files_come_first() {
        assert_eq!(find("spinning.ron").map(|p| p.name), Some("spinning"));
        assert_eq!(find("nope"), None);
        assert_eq!(
            Source::find(Path::new("spinning"), PresetKind::Scene),
            Source::Preset(find("spinning").unwrap())
        );
        // A sweep's name is not a scene.
        assert_eq!(
            Source::find(Path::new("sidewinding_grid"), PresetKind::Scene),
            Source::File(Path::new("sidewinding_grid"))
        );
        let here = Path::new(env!("CARGO_MANIFEST_DIR")).join("Cargo.toml");
        assert_eq!(Source::find(&here, PresetKind::Scene), Source::File(&here));
        assert!(listing().contains("  sidewinding_grid  "));
    }
}
