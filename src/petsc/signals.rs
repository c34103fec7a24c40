//! SIGINT and SIGTERM caught (after PETSc's initialization, in place of PETSc's handler, which
//! aborts the job): the first sets a flag that the time loop reads between steps, so that a run
//! can stop there and say `interrupted`; a second one ends the process at once.

use super::sys;

/// Catches SIGINT and SIGTERM from now on.
pub fn catch_termination() -> bool {
    // SAFETY: installs a handler that only writes a sig_atomic_t (async-signal-safe).
    unsafe { sys::fp_catch_termination() == 0 }
}

/// The signal caught so far (SIGINT 2, SIGTERM 15), if any.
pub fn caught_signal() -> Option<i32> {
    // SAFETY: reads a sig_atomic_t written only by the handler.
    let s = unsafe { sys::fp_caught_signal() };
    (s != 0).then_some(s)
}
