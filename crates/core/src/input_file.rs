//! Reading a file the user named (a scenario, a model, a calibration): a regular file
//! only, and at most [`MAX_INPUT_BYTES`]. A device (`/dev/zero`), a pipe or a folder is
//! refused at once with the reason, instead of a read that never ends or fills memory.

use std::io::Read;
use std::path::Path;

use crate::error::{Error, Result};

/// The largest input read: far above any model, scenario or calibration (the shipped
/// URDF is 30 kB), far below what would strain memory.
pub const MAX_INPUT_BYTES: u64 = 16 * 1024 * 1024;

/// The bytes of the regular file at `path`, or why it is not read.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    let refuse = |reason: String| Error::Read { file: path.to_path_buf(), reason };
    let meta = std::fs::metadata(path).map_err(|e| refuse(e.to_string()))?;
    if !meta.is_file() {
        let what = if meta.is_dir() { "a folder" } else { "a device, pipe or socket" };
        return Err(refuse(format!("is {what}, not a regular file")));
    }
    if meta.len() > MAX_INPUT_BYTES {
        return Err(refuse(format!("is {} bytes, over the {MAX_INPUT_BYTES}-byte limit for an input file", meta.len())));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    let file = std::fs::File::open(path).map_err(|e| refuse(e.to_string()))?;
    // a file that grows while it is read still stops at the limit
    file.take(MAX_INPUT_BYTES + 1).read_to_end(&mut bytes).map_err(|e| refuse(e.to_string()))?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(refuse(format!("grew past the {MAX_INPUT_BYTES}-byte limit for an input file while it was read")));
    }
    Ok(bytes)
}

/// The text of the regular file at `path` (UTF-8), or why it is not read.
pub fn read_text(path: &Path) -> Result<String> {
    String::from_utf8(read_bytes(path)?)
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
