//! Reading a file the user named (a scenario, a model, a calibration): a regular file
//! only, and at most [`MAX_INPUT_BYTES`]. A device (`/dev/zero`), a pipe or a folder is
//! refused at once with the reason, instead of a read that never ends or fills memory.

use std::io::Read;
use std::path::Path;

use crate::error::{Error, Result};

/// The largest input read: far above any model, scenario or calibration (the shipped
/// URDF is 30 kB), far below what would strain memory.
pub const MAX_INPUT_BYTES: u64 = 16 * 1024 * 1024;

/// The largest design file read (`model new`): a design is a page of TOML, and what it
/// says is copied into the URDF it makes.
pub const MAX_DESIGN_BYTES: u64 = 1024 * 1024;

/// The largest machine log read, streamed (an hour at 1 kHz with both encoders is
/// about 1.6 GB).
pub const MAX_LOG_BYTES: u64 = 4 * 1024 * 1024 * 1024;

/// A regular file of at most `limit` bytes, opened, with its length.
fn open_regular(path: &Path, limit: u64) -> Result<(std::fs::File, u64)> {
    let refuse = |reason: String| Error::Read { file: path.to_path_buf(), reason };
    let meta = std::fs::metadata(path).map_err(|e| refuse(e.to_string()))?;
    if !meta.is_file() {
        let what = if meta.is_dir() { "a folder" } else { "a device, pipe or socket" };
        return Err(refuse(format!("is {what}, not a regular file")));
    }
    if meta.len() > limit {
        return Err(refuse(format!("is {} bytes, over the {limit}-byte limit for this input", meta.len())));
    }
    Ok((std::fs::File::open(path).map_err(|e| refuse(e.to_string()))?, meta.len()))
}

/// A large input (a machine log) to stream: a regular file of at most
/// [`MAX_LOG_BYTES`], read no further than that however it grows.
pub fn open_stream(path: &Path) -> Result<std::io::Take<std::fs::File>> {
    Ok(open_regular(path, MAX_LOG_BYTES)?.0.take(MAX_LOG_BYTES))
}

/// The bytes of the regular file at `path`, or why it is not read.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    read_bytes_at_most(path, MAX_INPUT_BYTES)
}

fn read_bytes_at_most(path: &Path, limit: u64) -> Result<Vec<u8>> {
    let refuse = |reason: String| Error::Read { file: path.to_path_buf(), reason };
    let (file, len) = open_regular(path, limit)?;
    let mut bytes = Vec::with_capacity(len as usize);
    // a file that grows while it is read still stops at the limit
    file.take(limit + 1).read_to_end(&mut bytes).map_err(|e| refuse(e.to_string()))?;
    if bytes.len() as u64 > limit {
        return Err(refuse(format!("grew past the {limit}-byte limit for this input while it was read")));
    }
    Ok(bytes)
}

/// The text of the regular file at `path` (UTF-8), or why it is not read.
pub fn read_text(path: &Path) -> Result<String> {
    read_text_at_most(path, MAX_INPUT_BYTES)
}

/// [`read_text`] with a limit of its own (a design file's [`MAX_DESIGN_BYTES`]).
pub fn read_text_at_most(path: &Path, limit: u64) -> Result<String> {
    String::from_utf8(read_bytes_at_most(path, limit)?)
        .map_err(|_| Error::Read { file: path.to_path_buf(), reason: "is not UTF-8 text (binary file?)".into() })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn devices_and_folders_are_refused_at_once() {
        for (path, says) in [("/dev/zero", "not a regular file"), ("/dev/urandom", "not a regular file"), ("/tmp", "a folder")] {
            let e = read_bytes(Path::new(path)).unwrap_err().to_string();
            assert!(e.contains(path) && e.contains(says), "{e}");
        }
    }

    #[test]
    fn a_regular_file_is_read_whole() {
        let p = std::env::temp_dir().join(format!("delta_twin_input_{}.txt", std::process::id()));
        std::fs::write(&p, "x = 1\n").unwrap();
        assert_eq!(read_text(&p).unwrap(), "x = 1\n");
        std::fs::remove_file(&p).unwrap();
    }
}
