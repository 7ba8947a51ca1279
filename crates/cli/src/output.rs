//! Output files written atomically (the CSV of a run, DESIGN §3.3; the MJCF
//! export; the PNG of `plot`): bytes go to a hidden temporary file beside the
//! target, which is renamed into place only when the command succeeds. A
//! failed run leaves no half-written file.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// An output file being written.
pub struct OutputFile {
    target: PathBuf,
    partial: PathBuf,
    out: Option<BufWriter<File>>,
}

impl OutputFile {
    /// Open the temporary file now, so an unwritable path fails before the run.
    pub fn create(target: &Path) -> Result<Self, String> {
        if target.is_dir() {
            return Err(format!("{}: is a directory", target.display()));
        }
        let name = target.file_name().ok_or_else(|| format!("{}: not a file path", target.display()))?;
        let dir = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        // Never rename over a device, socket or pipe (e.g. /dev/null as root).
        if let Ok(meta) = std::fs::metadata(target)
            && !meta.is_file()
        {
            return Err(format!("{}: exists and is not a regular file", target.display()));
        }
        let partial = dir.join(format!(".{}.partial-{}", name.to_string_lossy(), std::process::id()));
        let file = File::create(&partial).map_err(|e| format!("{}: cannot write: {e}", target.display()))?;
        Ok(Self { target: target.to_path_buf(), partial, out: Some(BufWriter::new(file)) })
    }

    /// Write one row (values joined by commas, f64 in shortest round-trip form).
    pub fn row<I, T>(&mut self, cells: I) -> Result<(), String>
    where
        I: IntoIterator<Item = T>,
        T: std::fmt::Display,
    {
        let out = self.out.as_mut().expect("open until finished");
        let mut line = String::new();
        for (i, cell) in cells.into_iter().enumerate() {
            if i > 0 {
                line.push(',');
            }
            line.push_str(&cell.to_string());
        }
        line.push('\n');
        out.write_all(line.as_bytes()).map_err(|e| format!("{}: write failed: {e}", self.target.display()))
    }

    /// Write raw bytes (for files other than CSV written the same atomic way).
    pub fn write_all(&mut self, bytes: &[u8]) -> Result<(), String> {
        let out = self.out.as_mut().expect("open until finished");
        out.write_all(bytes).map_err(|e| format!("{}: write failed: {e}", self.target.display()))
    }

    /// Flush, sync and move into place.
    pub fn finish(mut self) -> Result<(), String> {
        let fail = |e: std::io::Error| format!("{}: write failed: {e}", self.target.display());
        let out = self.out.take().expect("open until finished");
        let file = out.into_inner().map_err(|e| fail(e.into_error()))?;
        file.sync_all().map_err(fail)?;
        std::fs::rename(&self.partial, &self.target).map_err(fail)
    }
}

impl Drop for OutputFile {
    fn drop(&mut self) {
        if self.out.take().is_some() {
            let _ = std::fs::remove_file(&self.partial);
        }
    }
}
