//! Crash-safe file output: write to a temporary file in the same directory, then rename.

use std::io::Write;
use std::path::{Path, PathBuf};

/// Output failure naming the file.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {path}: {source}")]
pub struct WriteError {
    /// Target path.
    pub path: String,
    /// Cause.
    pub source: std::io::Error,
}

impl WriteError {
    /// A file that cannot be written is a problem of the output path given.
    pub fn is_input(&self) -> bool {
        true
    }
}

/// The temporary sibling used while writing `path`.
pub fn temp_sibling(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Write `bytes` to `path` atomically: a reader sees the old file or the whole new one,
/// never a truncated one.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    let err = |source| WriteError {
        path: path.display().to_string(),
        source,
    };
    let tmp = temp_sibling(path);
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(err(e));
    }
    Ok(())
}
