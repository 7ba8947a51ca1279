//! Output files written atomically (the CSV of a run; the MJCF
//! export; the PNG of `plot`): bytes go to a hidden temporary file beside the
//! target, which is renamed into place only when the command succeeds
//! ([`PartialFile`](crate::PartialFile)). A failed run leaves no half-written file.
//! The path `-` is standard output (written as it goes).

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::{FileError, PartialFile};

/// One CSV line: the cells joined by commas (f64 in shortest round-trip form), then a newline.
pub fn csv_line<I, T>(cells: I) -> String
where
    I: IntoIterator<Item = T>,
    T: std::fmt::Display,
{
    let mut line = String::new();
    for (i, cell) in cells.into_iter().enumerate() {
        if i > 0 {
            line.push(',');
        }
        line.push_str(&cell.to_string());
    }
    line.push('\n');
    line
}

/// An output file being written.
pub struct OutputFile {
    target: PathBuf,
    partial: Option<PartialFile>,
    out: Option<BufWriter<Box<dyn Write + Send>>>,
}

/// Whether `path` means standard output.
pub fn is_stdout(path: &Path) -> bool {
    path.as_os_str() == "-"
}

impl OutputFile {
    /// Open the temporary file now, so an unwritable path fails before the run
    /// (symbolic links written through, devices refused: see `serpens_files`);
    /// `-` writes to standard output.
    pub fn create(target: &Path) -> Result<Self, FileError> {
        if is_stdout(target) {
            let out: Box<dyn Write + Send> = Box::new(std::io::stdout());
            return Ok(Self { target: target.to_path_buf(), partial: None, out: Some(BufWriter::new(out)) });
        }
        let (partial, file) = PartialFile::create(target, false)?;
        let out: Box<dyn Write + Send> = Box::new(file);
        Ok(Self { target: target.to_path_buf(), partial: Some(partial), out: Some(BufWriter::new(out)) })
    }

    /// Write one row (values joined by commas, f64 in shortest round-trip form).
    pub fn row<I, T>(&mut self, cells: I) -> Result<(), FileError>
    where
        I: IntoIterator<Item = T>,
        T: std::fmt::Display,
    {
        let out = self.out.as_mut().expect("open until finished");
        out.write_all(csv_line(cells).as_bytes()).map_err(|e| self.write_failed(e))
    }

    /// Write raw bytes (for files other than CSV written the same atomic way).
    pub fn write_all(&mut self, bytes: &[u8]) -> Result<(), FileError> {
        let out = self.out.as_mut().expect("open until finished");
        out.write_all(bytes).map_err(|e| self.write_failed(e))
    }

    /// Hand what is buffered to the operating system: it survives the
    /// process being killed (written rows are then in the temporary file).
    pub fn flush(&mut self) -> Result<(), FileError> {
        let out = self.out.as_mut().expect("open until finished");
        out.flush().map_err(|e| self.write_failed(e))
    }

    /// Flush, sync and move into place.
    pub fn finish(mut self) -> Result<(), FileError> {
        let out = self.out.take().expect("open until finished");
        let mut inner = out.into_inner().map_err(|e| self.write_failed(e.into_error()))?;
        inner.flush().map_err(|e| self.write_failed(e))?;
        drop(inner);
        self.partial.take().map_or(Ok(()), PartialFile::finish)
    }

    /// `PATH: write failed: …`.
    fn write_failed(&self, e: std::io::Error) -> FileError {
        FileError::Unwritable(format!("{}: write failed: {e}", self.target.display()))
    }
}
