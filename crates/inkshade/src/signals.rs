//! Signals and pipes: how the command stops when it is told to.
//!
//! - **SIGINT, SIGTERM and SIGHUP** are handled alike in every command. The first one sets a
//!   flag that long loops poll ([`interrupted`]: the turntable between frames, a batch between
//!   models) so they can stop cleanly. Work that cannot poll (one slow frame, a line pass) is
//!   not waited for: after [`GRACE`] the handler deletes every temporary file being written
//!   ([`inkshade_core::io::output::abandon_pending_writes`]) and ends the process with status
//!   130. Outputs are renamed into place only when complete, so a stopped run leaves each of
//!   them either as it was before or finished, never half-written.
//! - **A closed pipe** (`inkshade info MODEL | head -3`) ends the process quietly, as Unix
//!   tools do: SIGPIPE is restored to its default action. The viewer keeps Rust's default
//!   (ignored, so a closed display socket is an error it can report).

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// How long a stop request waits for the command to finish on its own.
pub const GRACE: Duration = Duration::from_millis(750);

/// The exit status after a stop request (128 + SIGINT, as shells report it).
pub const EXIT_INTERRUPTED: u8 = 130;

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Whether a stop was requested (Ctrl-C, SIGTERM, SIGHUP).
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}

/// Installs the stop handler. Call once, first thing in `main`. A handler that cannot be
/// installed (another one exists) leaves the default behaviour, which is still safe: outputs
/// are renamed into place, so a killed run leaves at most a temporary file that the next run
/// in that folder removes.
pub fn install() {
    let _ = ctrlc::set_handler(|| {
        if INTERRUPTED.swap(true, Ordering::SeqCst) {
            // A second request: stop now.
            stop_now();
        }
        std::thread::sleep(GRACE);
        stop_now();
    });
}

/// Deletes the temporary files being written and exits without running destructors (other
/// threads may be inside the GPU driver).
fn stop_now() -> ! {
    inkshade_core::io::output::abandon_pending_writes();
    eprintln!("interrupted");
    #[cfg(unix)]
    // SAFETY: `_exit` ends the process at once; nothing after it runs. The temporary files were
    // removed above and stderr is unbuffered.
    unsafe {
        libc::_exit(i32::from(EXIT_INTERRUPTED))
    }
    #[cfg(not(unix))]
    std::process::exit(i32::from(EXIT_INTERRUPTED))
}

/// Restores the default action of SIGPIPE, so that writing to a closed pipe ends the process
/// silently instead of panicking in `println!`.
pub fn quiet_broken_pipe() {
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to its default is always valid; called from the
    // main thread before other threads start.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}
