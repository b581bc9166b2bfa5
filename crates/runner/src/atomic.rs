//! Atomic file output: every file the runner writes goes through here, so that a crash, an
//! error or Ctrl-C never leaves a truncated file under the final name.
//!
//! The data is written to a temporary file in the same directory (`.NAME.tmp-PID-N`), flushed,
//! fsynced and renamed over the destination. On any error (or a panic in the writer closure) the
//! temporary file is removed and the destination is left untouched. Missing parent directories
//! are created.

use std::fmt::Display;
use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Removes the temporary file when dropped, unless disarmed after a successful rename.
struct TempGuard {
    path: PathBuf,
    armed: bool,
}

impl Drop for TempGuard {
    fn drop(&mut self) {
        if self.armed {
            let _ = fs::remove_file(&self.path);
        }
    }
}

/// The temporary path used for `path`: `.NAME.tmp-PID-N` in the same directory.
fn temp_path(path: &Path) -> Result<PathBuf, String> {
    let name = path
        .file_name()
        .ok_or_else(|| format!("cannot write {}: path has no file name", path.display()))?;
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let tmp_name = format!(
        ".{}.tmp-{}-{}",
        name.to_string_lossy(),
        std::process::id(),
        n
    );
    Ok(path.with_file_name(tmp_name))
}

/// Writes `path` atomically: `write` receives a buffered writer on a temporary file in the same
/// directory (it is also `Seek`, as the OpenEXR encoder needs); after it returns `Ok` the data is
/// flushed, fsynced and renamed to `path`. Errors name the path.
pub fn write_atomic<F, E>(path: impl AsRef<Path>, write: F) -> Result<(), String>
where
    F: FnOnce(&mut BufWriter<File>) -> Result<(), E>,
    E: Display,
{
    let path = path.as_ref();
    crate::inputs::check_output(path)?;
    if let Some(parent) = path.parent()
        && !parent.as_os_str().is_empty()
    {
        fs::create_dir_all(parent)
            .map_err(|e| format!("cannot create directory {}: {e}", parent.display()))?;
    }
    let tmp = temp_path(path)?;
    let file = File::create(&tmp).map_err(|e| {
        format!(
            "cannot write {} (temporary file {}): {e}",
            path.display(),
            tmp.display()
        )
    })?;
    let mut guard = TempGuard {
        path: tmp.clone(),
        armed: true,
    };
    let mut writer = BufWriter::new(file);
    write(&mut writer).map_err(|e| format!("writing {}: {e}", path.display()))?;
    let file = writer
        .into_inner()
        .map_err(|e| format!("writing {}: {}", path.display(), e.error()))?;
    file.sync_all()
        .map_err(|e| format!("writing {} (fsync): {e}", path.display()))?;
    drop(file);
    fs::rename(&tmp, path)
        .map_err(|e| format!("cannot rename {} to {}: {e}", tmp.display(), path.display()))?;
    guard.armed = false;
    // Make the rename itself durable (best effort; not supported everywhere).
    #[cfg(unix)]
    if let Some(parent) = path.parent() {
        let dir = if parent.as_os_str().is_empty() {
            Path::new(".")
        } else {
            parent
        };
        if let Ok(d) = File::open(dir) {
            let _ = d.sync_all();
        }
    }
    Ok(())
}

/// Writes `bytes` to `path` atomically (see [`write_atomic`]).
pub fn write_atomic_bytes(path: impl AsRef<Path>, bytes: &[u8]) -> Result<(), String> {
    write_atomic(path, |w| w.write_all(bytes))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh folder owned by one test, removed when it is dropped.
    fn test_dir(name: &str) -> tempfile::TempDir {
        tempfile::Builder::new()
            .prefix(&format!("grdf-atomic-{name}-"))
            .tempdir()
            .unwrap()
    }

    fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn writes_and_leaves_no_temp_file() {
        let tmp = test_dir("ok");
        let dir = tmp.path();
        let p = dir.join("out.txt");
        write_atomic_bytes(&p, b"hello").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"hello");
        // Overwrite replaces the content.
        write_atomic(&p, |w| write!(w, "second")).unwrap();
        assert_eq!(fs::read_to_string(&p).unwrap(), "second");
        assert_eq!(entries(dir), vec!["out.txt".to_string()]);
    }

    #[test]
    fn error_leaves_no_partial_file_and_keeps_old_content() {
        let tmp = test_dir("err");
        let dir = tmp.path();
        let p = dir.join("out.txt");
        let r = write_atomic(&p, |w| {
            w.write_all(b"partial")?;
            Err::<(), _>(std::io::Error::other("boom"))
        });
        let e = r.unwrap_err();
        assert!(e.contains("out.txt") && e.contains("boom"), "{e}");
        assert!(entries(dir).is_empty(), "{:?}", entries(dir));

        write_atomic_bytes(&p, b"old").unwrap();
        let r = write_atomic(&p, |w| {
            w.write_all(b"new but broken").map_err(|e| e.to_string())?;
            Err::<(), _>("custom error".to_string())
        });
        assert!(r.is_err());
        assert_eq!(fs::read(&p).unwrap(), b"old");
        assert_eq!(entries(dir), vec!["out.txt".to_string()]);
    }

    #[test]
    fn panic_in_writer_leaves_no_temp_file() {
        let tmp = test_dir("panic");
        let dir = tmp.path();
        let p = dir.join("out.bin");
        let r = std::panic::catch_unwind(|| {
            let _ = write_atomic(&p, |w| -> std::io::Result<()> {
                w.write_all(b"x")?;
                panic!("writer panicked");
            });
        });
        assert!(r.is_err());
        assert!(entries(dir).is_empty());
    }

    #[test]
    fn creates_parent_directories_and_names_path_in_errors() {
        let tmp = test_dir("parent");
        let dir = tmp.path();
        let p = dir.join("a/b/c.txt");
        write_atomic_bytes(&p, b"x").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"x");
        // A directory in the way of the destination name: the rename fails.
        let blocked = dir.join("blocked");
        fs::create_dir_all(blocked.join("inner")).unwrap();
        let e = write_atomic_bytes(&blocked, b"x").unwrap_err();
        assert!(e.contains("blocked"), "{e}");
        assert_eq!(entries(dir), vec!["a".to_string(), "blocked".to_string()]);
    }
}
