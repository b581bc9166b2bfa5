//! Limits that keep any input within bounded memory: the memory a render may need (checked
//! before anything is allocated) and the number of cells an experiment may expand to. Both
//! have defaults and are overridden on the command line (`grdf --max-memory GIB`,
//! `grdf --max-cells N`), which sets them once for the process.

use std::sync::OnceLock;

static MAX_MEMORY: OnceLock<u64> = OnceLock::new();
static MAX_CELLS: OnceLock<usize> = OnceLock::new();

/// The default cap on the cells of one experiment.
pub const DEFAULT_MAX_CELLS: usize = 1_000_000;

/// Sets the limits for this process (the CLI does, once, before running a command).
pub fn set(max_memory_bytes: Option<u64>, max_cells: Option<usize>) {
    if let Some(m) = max_memory_bytes {
        let _ = MAX_MEMORY.set(m);
    }
    if let Some(c) = max_cells {
        let _ = MAX_CELLS.set(c);
    }
}

/// The machine's physical memory (MemTotal of /proc/meminfo), if known.
fn physical_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// The memory a render may use: `--max-memory`, else half of the machine's memory (8 GiB
/// where that is unknown).
pub fn max_memory() -> u64 {
    *MAX_MEMORY.get_or_init(|| physical_memory().map_or(8 << 30, |m| m / 2))
}

pub fn max_cells() -> usize {
    *MAX_CELLS.get_or_init(|| DEFAULT_MAX_CELLS)
}

fn gib(bytes: u64) -> String {
    if bytes >= 1 << 30 {
        format!("{:.2} GiB", bytes as f64 / (1u64 << 30) as f64)
    } else {
        format!("{:.1} MiB", bytes as f64 / (1u64 << 20) as f64)
    }
}

/// An error naming the scene file and its camera if rendering it with `settings` would need
/// more than [`max_memory`].
pub fn check_render(
    scene: &scene::Scene,
    settings: &transport::RenderSettings,
) -> Result<(), String> {
    let (w, h) = transport::eye::film_size(scene);
    let need =
        transport::Render::memory_estimate(w, h, settings).saturating_add(scene.memory_bytes());
    let limit = max_memory();
    if need > limit {
        return Err(format!(
            "{}: field `camera.width`/`camera.height`: a {w}×{h} render{} needs about {}, more \
             than the limit of {} (half of this machine's memory by default); render fewer \
             pixels or raise the limit with `grdf --max-memory GIB`",
            scene.path.display(),
            if settings.strategy_images.is_some() {
                " with strategy images"
            } else {
                ""
            },
            gib(need),
            gib(limit)
        ));
    }
    Ok(())
}
