//! Reading input files within bounds: a regular file, UTF-8, of at most
//! [`MAX_INPUT_BYTES`] (a scene) or [`MAX_TABLE_BYTES`] (a table to resume).

use super::*;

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
pub(crate) fn read_text_at_most(path: &Path, max: u64) -> Result<String, String> {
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
pub(crate) fn read_bytes_at_most(path: &Path, max: u64) -> Result<Vec<u8>, String> {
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
