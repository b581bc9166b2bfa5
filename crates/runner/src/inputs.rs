//! No output overwrites an input. Every command registers the files it reads (the scene and
//! its OBJ/MTL files, references, the experiment file, images, results) with [`protect`] and
//! checks the outputs it is about to write with [`check_outputs`] before any work; every write
//! goes through `atomic::write_atomic`, which checks again, so even an output named late (a
//! sweep's plots, a strategy image) cannot replace an input of the same run.
//!
//! Files are compared by identity (device and inode on Unix, the canonical path elsewhere), so
//! links and `./a/../a` spellings are caught too. The register lives as long as the process:
//! the CLI runs one command per process.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

#[derive(Clone, Debug, PartialEq, Eq)]
struct FileId {
    canonical: Option<PathBuf>,
    #[cfg(unix)]
    inode: Option<(u64, u64)>,
}

impl FileId {
    fn of(path: &Path) -> Option<FileId> {
        let meta = std::fs::metadata(path).ok()?;
        #[cfg(unix)]
        let inode = {
            use std::os::unix::fs::MetadataExt;
            Some((meta.dev(), meta.ino()))
        };
        #[cfg(not(unix))]
        let _ = meta;
        Some(FileId {
            canonical: path.canonicalize().ok(),
            #[cfg(unix)]
            inode,
        })
    }

    fn same(&self, other: &FileId) -> bool {
        #[cfg(unix)]
        if let (Some(a), Some(b)) = (self.inode, other.inode) {
            return a == b;
        }
        self.canonical.is_some() && self.canonical == other.canonical
    }
}

static INPUTS: Mutex<Vec<(FileId, String)>> = Mutex::new(Vec::new());

/// Registers files read by this run (those that do not exist are skipped: they cannot be
/// overwritten; a missing input is reported by whoever reads it).
pub fn protect<P: AsRef<Path>>(paths: impl IntoIterator<Item = P>) {
    let mut inputs = INPUTS.lock().unwrap_or_else(|e| e.into_inner());
    for p in paths {
        let p = p.as_ref();
        if let Some(id) = FileId::of(p)
            && !inputs.iter().any(|(i, _)| i.same(&id))
        {
            inputs.push((id, p.display().to_string()));
        }
    }
}

/// An error if `output` is (the same file as) a registered input.
pub fn check_output(output: &Path) -> Result<(), String> {
    let Some(id) = FileId::of(output) else {
        return Ok(()); // not there yet: not an input
    };
    let inputs = INPUTS.lock().unwrap_or_else(|e| e.into_inner());
    match inputs.iter().find(|(i, _)| i.same(&id)) {
        Some((_, name)) => Err(format!(
            "refusing to write {}: it is the input {name} of this run; choose another output name",
            output.display()
        )),
        None => Ok(()),
    }
}

/// [`check_output`] for each output, before any work is done.
pub fn check_outputs<P: AsRef<Path>>(outputs: impl IntoIterator<Item = P>) -> Result<(), String> {
    outputs
        .into_iter()
        .try_for_each(|p| check_output(p.as_ref()))
}

/// [`protect`] the inputs, then [`check_outputs`]: the usual start of a command.
pub fn guard<I: AsRef<Path>, O: AsRef<Path>>(
    inputs: impl IntoIterator<Item = I>,
    outputs: impl IntoIterator<Item = O>,
) -> Result<(), String> {
    protect(inputs);
    check_outputs(outputs)
}
