#![doc = include_str!("../README.md")]

pub mod output;

pub use output::{OutputFile, csv_line, is_stdout};

use std::fs::File;
use std::path::{Path, PathBuf};

/// Why an output file cannot be written; the message names the path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum FileError {
    /// The path cannot be created, written, or moved into place, or it is
    /// not a regular file.
    Unwritable(String),
    /// An output that is one of the inputs, or another output.
    SameFile(String),
}

impl std::fmt::Display for FileError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FileError::Unwritable(m) | FileError::SameFile(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for FileError {}

/// For callers that carry errors as text.
impl From<FileError> for String {
    fn from(e: FileError) -> String {
        e.to_string()
    }
}

/// How many symbolic links are followed before a path is refused (as the kernel's `ELOOP`).
const MAX_LINKS: usize = 40;

/// The file a write to `path` lands in: `path` itself, or the final target of
/// the chain of symbolic links it names (a dangling link's target included).
pub fn resolve_output(path: &Path) -> Result<PathBuf, FileError> {
    let mut current = path.to_path_buf();
    for _ in 0..MAX_LINKS {
        match std::fs::symlink_metadata(&current) {
            Ok(meta) if meta.file_type().is_symlink() => {
                let link = std::fs::read_link(&current).map_err(|e| {
                    FileError::Unwritable(format!("{}: cannot read the link: {e}", path.display()))
                })?;
                current = match current.parent() {
                    Some(dir) if link.is_relative() => dir.join(link),
                    _ => link,
                };
            }
            _ => return Ok(current),
        }
    }
    Err(FileError::Unwritable(format!("{}: too many levels of symbolic links", path.display())))
}

/// A file being written: the hidden temporary beside its target.
#[derive(Debug)]
pub struct PartialFile {
    /// The path as the user gave it (for messages).
    shown: PathBuf,
    /// Where the contents go: the path, through its symbolic links.
    target: PathBuf,
    partial: PathBuf,
    finished: bool,
}

/// The longest file name the filesystems serpens writes to accept (bytes).
const NAME_MAX: usize = 255;

/// The hidden temporary file of `target`'s file name written by process `pid`:
/// `.NAME.partial-PID`, within [`NAME_MAX`] bytes for any PID — a name too
/// long for that keeps its first bytes and a hash of the whole
/// (`.NAME…~HASH.partial-PID`), so every name the filesystem accepts can be
/// written, and the same target always gets the same temporary name.
fn partial_name(name: &std::ffi::OsStr, pid: u32) -> String {
    const SUFFIX: usize = ".partial-".len() + 10; // u32::MAX has 10 digits
    let name = name.to_string_lossy();
    let room = NAME_MAX - 1 - SUFFIX;
    if name.len() <= room {
        return format!(".{name}.partial-{pid}");
    }
    let hash = stable_hash(name.as_bytes());
    let mut keep = room - 17;
    while !name.is_char_boundary(keep) {
        keep -= 1;
    }
    format!(".{}~{hash:016x}.partial-{pid}", &name[..keep])
}

/// FNV-1a of `bytes`, `h ← (h ⊕ b) · 0x100000001b3` from `0xcbf29ce484222325`:
/// the same for the same bytes on every run, machine and version, unlike
/// std's hasher (names of temporary files, identities of resumable tables).
pub fn stable_hash(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325_u64, |h, &b| (h ^ b as u64).wrapping_mul(0x100_0000_01b3))
}

/// The temporary files of `target` left by processes that no longer run
/// (killed with SIGKILL, or by a power cut): what they wrote before they
/// ended, for a command that can continue from it (`sweep --resume`).
/// A running process's file is never listed.
pub fn leftover_partials(target: &Path) -> Vec<PathBuf> {
    let Ok(resolved) = resolve_output(target) else { return vec![] };
    let (Some(dir), Some(name)) = (resolved.parent(), resolved.file_name()) else { return vec![] };
    let dir = if dir.as_os_str().is_empty() { Path::new(".") } else { dir };
    let prefix = partial_name(name, 0);
    let prefix = prefix.trim_end_matches('0');
    let Ok(entries) = std::fs::read_dir(dir) else { return vec![] };
    let mut found: Vec<PathBuf> = entries
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let file = e.file_name();
            let pid: u32 = file.to_str()?.strip_prefix(prefix)?.parse().ok()?;
            let alive = pid == std::process::id() || Path::new(&format!("/proc/{pid}")).exists();
            (!alive && e.file_type().is_ok_and(|t| t.is_file())).then(|| e.path())
        })
        .collect();
    found.sort();
    found
}

impl PartialFile {
    /// Check that `target` can be written — nothing or a regular file there
    /// (through symbolic links), its directory existing (created first with
    /// `create_dirs`) — and create the temporary file, so an unwritable path
    /// fails before any work is done. Errors start with the path.
    pub fn create(target: &Path, create_dirs: bool) -> Result<(Self, File), FileError> {
        let fail = |why: String| FileError::Unwritable(format!("{}: {why}", target.display()));
        let resolved = resolve_output(target)?;
        let dir = match resolved.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if create_dirs {
            std::fs::create_dir_all(&dir)
                .map_err(|e| fail(format!("cannot create {}: {e}", dir.display())))?;
        }
        if resolved.is_dir() {
            return Err(fail("is a directory".into()));
        }
        // Never replace a device, socket or pipe (e.g. /dev/stdout, /dev/null as root).
        if let Ok(meta) = std::fs::metadata(&resolved)
            && !meta.is_file()
        {
            return Err(fail(
                "exists and is not a regular file (a device, pipe or socket is never replaced)".into(),
            ));
        }
        let name = resolved.file_name().ok_or_else(|| fail("not a file path".into()))?;
        let partial = dir.join(partial_name(name, std::process::id()));
        let file = File::create(&partial).map_err(|e| fail(format!("cannot write: {e}")))?;
        Ok((Self { shown: target.to_path_buf(), target: resolved, partial, finished: false }, file))
    }

    /// The path as given (for messages and reports).
    pub fn path(&self) -> &Path {
        &self.shown
    }

    /// The temporary file's path (for writers that open it themselves).
    pub fn partial_path(&self) -> &Path {
        &self.partial
    }

    /// Sync the temporary file and move it onto the target.
    pub fn finish(mut self) -> Result<(), FileError> {
        let fail =
            |e: std::io::Error| FileError::Unwritable(format!("{}: write failed: {e}", self.shown.display()));
        File::open(&self.partial).and_then(|f| f.sync_all()).map_err(fail)?;
        std::fs::rename(&self.partial, &self.target).map_err(fail)?;
        self.finished = true;
        Ok(())
    }
}

impl Drop for PartialFile {
    fn drop(&mut self) {
        // Only reached without `finish` (or after it failed): leave nothing behind.
        if !self.finished {
            let _ = std::fs::remove_file(&self.partial);
        }
    }
}

/// A file's identity: device and inode where it exists, else its resolved path.
#[derive(Debug, PartialEq, Eq)]
enum FileId {
    Inode(u64, u64),
    Path(PathBuf),
}

fn file_id(path: &Path) -> FileId {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let Ok(meta) = std::fs::metadata(path) {
            return FileId::Inode(meta.dev(), meta.ino());
        }
    }
    let resolved = resolve_output(path).unwrap_or_else(|_| path.to_path_buf());
    // The directory exists in the cases that matter; canonicalize it and keep the name.
    let absolute = match (resolved.parent(), resolved.file_name()) {
        (Some(dir), Some(name)) => {
            let dir = if dir.as_os_str().is_empty() { Path::new(".") } else { dir };
            std::fs::canonicalize(dir).map(|d| d.join(name)).unwrap_or(resolved.clone())
        }
        _ => resolved.clone(),
    };
    FileId::Path(absolute)
}

/// Refuse, before anything is written, an output that is the same file as one
/// of `inputs` or as another output. Each entry is `(what, path)`, e.g.
/// `("--csv", path)`; the error names both, e.g. `--csv s.ron is the scene s.ron`.
pub fn refuse_same_files(inputs: &[(&str, &Path)], outputs: &[(&str, &Path)]) -> Result<(), FileError> {
    let inputs: Vec<_> = inputs.iter().map(|(what, p)| (*what, *p, file_id(p))).collect();
    let mut seen: Vec<(&str, &Path, FileId)> = Vec::new();
    for &(what, path) in outputs {
        let id = file_id(path);
        if let Some((input, input_path, _)) = inputs.iter().find(|(_, _, i)| *i == id) {
            return Err(FileError::SameFile(format!(
                "{what} {} is the {input} {}: refusing to overwrite an input",
                path.display(),
                input_path.display()
            )));
        }
        if let Some((other, other_path, _)) = seen.iter().find(|(_, _, i)| *i == id) {
            return Err(FileError::SameFile(format!(
                "{what} {} and {other} {} are the same file: give each output its own",
                path.display(),
                other_path.display()
            )));
        }
        seen.push((what, path, id));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn leftovers_of_ended_processes_are_found_and_a_live_one_is_not() {
        let dir = temp_dir("leftovers");
        let target = dir.join("table.csv");
        // A process id that cannot be running (above the kernel's maximum).
        let dead = dir.join(".table.csv.partial-4294967295");
        std::fs::write(&dead, "run,status\n0,ok\n").unwrap();
        std::fs::write(dir.join(".other.csv.partial-4294967294"), "").unwrap();
        let (ours, _file) = PartialFile::create(&target, false).unwrap();
        assert_eq!(leftover_partials(&target), [dead]);
        drop(ours);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_name_as_long_as_the_filesystem_allows_is_written_through_a_temporary_that_fits() {
        let dir = temp_dir("long");
        // 255 bytes, with multi-byte characters across the cut.
        let name = format!("{}{}.csv", "é".repeat(100), "x".repeat(51));
        assert_eq!(name.len(), NAME_MAX);
        let target = dir.join(&name);
        write(&target, "t\n0\n").unwrap();
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "t\n0\n");
        let temporary = partial_name(std::ffi::OsStr::new(&name), u32::MAX);
        assert!(temporary.len() <= NAME_MAX, "{} bytes", temporary.len());
        assert_eq!(temporary, partial_name(std::ffi::OsStr::new(&name), u32::MAX), "stable");
        // A killed writer's temporary of that name is found again.
        std::fs::write(dir.join(&temporary), "t\n").unwrap();
        assert_eq!(leftover_partials(&target), [dir.join(&temporary)]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
    use std::io::Write;

    fn temp_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("serpens-files-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn write(target: &Path, text: &str) -> Result<(), FileError> {
        let (partial, mut file) = PartialFile::create(target, false)?;
        file.write_all(text.as_bytes()).unwrap();
        drop(file);
        partial.finish()
    }

    #[cfg(unix)]
    #[test]
    fn a_symlink_is_written_through_and_stays_a_link() {
        let dir = temp_dir("link");
        let real = dir.join("real.csv");
        std::fs::write(&real, "old").unwrap();
        let link = dir.join("link.csv");
        std::os::unix::fs::symlink("real.csv", &link).unwrap();
        write(&link, "new").unwrap();
        assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
        assert_eq!(std::fs::read_to_string(&real).unwrap(), "new");
        // A dangling link creates its target.
        let dangling = dir.join("dangling.csv");
        std::os::unix::fs::symlink("made.csv", &dangling).unwrap();
        write(&dangling, "made").unwrap();
        assert_eq!(std::fs::read_to_string(dir.join("made.csv")).unwrap(), "made");
        assert!(std::fs::symlink_metadata(&dangling).unwrap().file_type().is_symlink());
        // No temporary file is left anywhere.
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().filter_map(|e| e.ok()).collect();
        assert_eq!(left.len(), 4, "{left:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn a_link_to_a_device_is_refused_and_left_alone() {
        let dir = temp_dir("device");
        let link = dir.join("out.csv");
        std::os::unix::fs::symlink("/dev/null", &link).unwrap();
        let err = PartialFile::create(&link, false).unwrap_err();
        assert!(matches!(err, FileError::Unwritable(_)));
        let err = err.to_string();
        assert!(err.contains("not a regular file"), "{err}");
        assert_eq!(std::fs::read_link(&link).unwrap(), Path::new("/dev/null"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_unfinished_file_leaves_nothing_and_the_old_contents_stay() {
        let dir = temp_dir("unfinished");
        let target = dir.join("t.csv");
        std::fs::write(&target, "old").unwrap();
        let (partial, _file) = PartialFile::create(&target, false).unwrap();
        assert!(partial.partial_path().exists());
        drop(partial);
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "old");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn an_output_that_is_an_input_or_another_output_is_refused() {
        let dir = temp_dir("same");
        let scene = dir.join("s.ron");
        std::fs::write(&scene, "()").unwrap();
        let alias = dir.join("alias.ron");
        std::os::unix::fs::symlink("s.ron", &alias).unwrap();
        let inputs = [("scene", scene.as_path())];
        let err = refuse_same_files(&inputs, &[("--csv", alias.as_path())]).unwrap_err();
        assert!(matches!(err, FileError::SameFile(_)));
        let err = err.to_string();
        assert!(err.contains("--csv") && err.contains("is the scene"), "{err}");
        // Two outputs that do not exist yet, named differently.
        let a = dir.join("x.out");
        let b = dir.join(".").join("x.out");
        let err = refuse_same_files(&inputs, &[("--csv", a.as_path()), ("--rrd", b.as_path())])
            .unwrap_err()
            .to_string();
        assert!(err.contains("same file"), "{err}");
        let c = dir.join("y.out");
        refuse_same_files(&inputs, &[("--csv", a.as_path()), ("--rrd", c.as_path())]).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
