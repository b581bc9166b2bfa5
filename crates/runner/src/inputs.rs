//! No output overwrites an input. Every command registers the files it reads (the scene and
//! its OBJ/MTL files, references, the experiment file, images, results) with [`protect`] and
//! checks the outputs it is about to write with [`check_outputs`] before any work; every write
//! goes through `atomic::write_atomic`, which checks again, so even an output named late (a
//! sweep's plots, a strategy image) cannot replace an input of the same run.
//!
//! Files are compared by identity (device and inode on Unix, the canonical path elsewhere), so
//! links and `./a/../a` spellings are caught too. The identity of a registered input is taken
//! anew at every check: an input deleted since cannot match a new file that reuses its inode.
//! A registration lasts as long as its [`Protected`] guard: one command, so that a later
//! command in the same process (a test, a library user) may write what an earlier one read.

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

static INPUTS: Mutex<Vec<(u64, PathBuf)>> = Mutex::new(Vec::new());
static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// Files registered as inputs while this lives (a command holds it until it ends; an
/// [`crate::experiment::Experiment`] holds the one of its scenes).
#[must_use = "inputs are protected only while the guard lives"]
#[derive(Debug)]
pub struct Protected {
    id: u64,
}

impl Drop for Protected {
    fn drop(&mut self) {
        let mut inputs = INPUTS.lock().unwrap_or_else(|e| e.into_inner());
        inputs.retain(|(id, _)| *id != self.id);
    }
}

/// Registers files read by this run until the guard is dropped (files that do not exist are
/// skipped: they cannot be overwritten; a missing input is reported by whoever reads it).
pub fn protect<P: AsRef<Path>>(paths: impl IntoIterator<Item = P>) -> Protected {
    let id = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let mut inputs = INPUTS.lock().unwrap_or_else(|e| e.into_inner());
    for p in paths {
        let p = p.as_ref();
        if p.exists() {
            inputs.push((id, p.to_path_buf()));
        }
    }
    Protected { id }
}

/// An error if `output` is (the same file as) a registered input.
pub fn check_output(output: &Path) -> Result<(), String> {
    let Some(id) = FileId::of(output) else {
        return Ok(()); // not there yet: not an input
    };
    let inputs = INPUTS.lock().unwrap_or_else(|e| e.into_inner());
    match inputs
        .iter()
        .find(|(_, i)| FileId::of(i).is_some_and(|now| now.same(&id)))
    {
        Some((_, input)) => Err(format!(
            "refusing to write {}: it is the input {} of this run; choose another output name",
            output.display(),
            input.display()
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

/// An error if two of `outputs` are the same file (the later write would replace the earlier
/// one): the same path in any spelling, or, for files that exist, the same file by identity.
/// Each output has the name the user gave it (an option, say) for the message.
pub fn check_distinct<S: AsRef<str>>(outputs: &[(S, &Path)]) -> Result<(), String> {
    let target = |p: &Path| -> Option<PathBuf> {
        let abs = std::path::absolute(p).ok()?;
        let parent = abs.parent()?;
        let parent = parent
            .canonicalize()
            .unwrap_or_else(|_| parent.to_path_buf());
        Some(parent.join(abs.file_name()?))
    };
    // Each output's resolved path and identity, once.
    let keys: Vec<(Option<PathBuf>, Option<FileId>)> = outputs
        .iter()
        .map(|(_, p)| (target(p), FileId::of(p)))
        .collect();
    for (i, (name_a, a)) in outputs.iter().enumerate() {
        for (j, (name_b, _)) in outputs[..i].iter().enumerate() {
            let ((ta, ia), (tb, ib)) = (&keys[i], &keys[j]);
            let same_path = ta.is_some() && ta == tb;
            let same_file = match (ia, ib) {
                (Some(x), Some(y)) => x.same(y),
                _ => false,
            };
            if same_path || same_file {
                return Err(format!(
                    "refusing to write {} twice: the {} and the {} are the same file; choose \
                     distinct output names",
                    a.display(),
                    name_b.as_ref(),
                    name_a.as_ref()
                ));
            }
        }
    }
    Ok(())
}

/// [`protect`] the inputs, then [`check_outputs`] and [`check_distinct`]: the usual start of a
/// command, which keeps the guard until it ends. Outputs are named by their paths in messages.
pub fn guard<I: AsRef<Path>, O: AsRef<Path>>(
    inputs: impl IntoIterator<Item = I>,
    outputs: impl IntoIterator<Item = O>,
) -> Result<Protected, String> {
    let outputs: Vec<O> = outputs.into_iter().collect();
    let named: Vec<(String, &Path)> = outputs
        .iter()
        .map(|p| (format!("output {}", p.as_ref().display()), p.as_ref()))
        .collect();
    guard_named(inputs, &named)
}

/// [`guard`] of outputs with the names the user gave them (options, say).
pub fn guard_named<I: AsRef<Path>, S: AsRef<str>>(
    inputs: impl IntoIterator<Item = I>,
    outputs: &[(S, &Path)],
) -> Result<Protected, String> {
    let p = protect(inputs);
    check_outputs(outputs.iter().map(|(_, o)| o))?;
    check_distinct(outputs)?;
    Ok(p)
}
