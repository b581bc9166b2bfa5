//! Progress bars (hidden when the output is not a terminal) and Ctrl-C handling: the first
//! interrupt sets a flag that long loops check between passes, so they stop at a pass boundary
//! and write only complete files.

use indicatif::{ProgressBar, ProgressStyle};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, Ordering};

static INTERRUPTED: AtomicBool = AtomicBool::new(false);
static HANDLER: OnceLock<()> = OnceLock::new();

/// Installs the Ctrl-C / SIGTERM handler once.
pub fn install_interrupt_handler() {
    HANDLER.get_or_init(|| {
        let _ = ctrlc::set_handler(|| {
            if INTERRUPTED.swap(true, Ordering::SeqCst) {
                // A second interrupt: stop at once (outputs are written atomically).
                std::process::exit(130);
            }
            eprintln!("\ninterrupt: stopping after the current pass (press again to abort)");
        });
    });
}

pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}

/// Asks every running pass loop to stop after its current pass, as Ctrl-C does: for a front
/// end that handles signals itself (the Python package).
pub fn request_interrupt() {
    INTERRUPTED.store(true, Ordering::SeqCst);
}

/// Withdraws a [`request_interrupt`], so that the next run goes on.
pub fn clear_interrupt() {
    INTERRUPTED.store(false, Ordering::SeqCst);
}

/// A bar of `len` steps with a message.
pub fn bar(len: u64, what: &str) -> ProgressBar {
    let pb = ProgressBar::new(len);
    pb.set_style(
        ProgressStyle::with_template("{msg:>12} [{bar:40}] {pos}/{len} {per_sec} eta {eta}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    pb.set_message(what.to_string());
    pb
}
