//! Safe wrappers over PETSc 3.18. This is the only module of the crate with `unsafe` code.
//!
//! Every PETSc object is a private newtype whose `Drop` calls the matching `XxxDestroy`. Arrays are
//! reached through RAII views that restore them on drop. Error codes become [`PetscError`] carrying
//! PETSc's own message (captured by an error handler installed at initialization), and SNES callbacks
//! are `extern "C"` trampolines that run Rust under `catch_unwind`, so no panic unwinds into C.
#![allow(unsafe_code)]

pub mod sys;

mod frame;
mod init;
mod ksp;
mod log;
mod mat;
mod options;
mod signals;
mod snes;
mod vec;

pub use frame::{set_frame_rotation, set_sa_tentative};
pub use init::Petsc;
pub use ksp::compose_near_null_space;
pub use ksp::{Ksp, Pc};
pub use log::{event_info, event_time, start_default_logging, Event, Stage};
pub use mat::{CooLayout, LocalPattern, Mat, NullSpace, SplitCsr};
pub use options::{known_option_names, OptionEntry, Options};
pub use signals::{catch_termination, caught_signal};
pub use snes::{CallbackError, Snes, SnesCallbacks, SolveReport};
pub use vec::{IndexSet, Scatter, Vector};

use std::ffi::CStr;

/// Faults in the pages of `v`'s whole capacity for writing in one system call
/// (`MADV_POPULATE_WRITE`) instead of one page fault per page at first touch. Best effort:
/// false when the kernel cannot (before Linux 5.14); the contents are unchanged.
pub fn prefault<T: Copy>(v: &mut Vec<T>) -> bool {
    let n = v.capacity();
    prefault_first(v, n)
}

/// [`prefault`] for the first `n` elements of `v`'s capacity only (all of it if it is smaller):
/// the rest stays untouched, costing no memory. Pages faulted in already are left as they are.
pub fn prefault_first<T: Copy>(v: &mut Vec<T>, n: usize) -> bool {
    let bytes = n.min(v.capacity()) * std::mem::size_of::<T>();
    // SAFETY: the range is the start of `v`'s own allocation (within its capacity), writable; the
    // shim advises only the pages wholly inside it, and MADV_POPULATE_WRITE changes none of their
    // bytes.
    unsafe { sys::fp_prefault(v.as_mut_ptr().cast(), bytes) == 0 }
}

/// PETSc's index type (32-bit in the builds we accept; checked in build.rs and at start-up).
pub type Int = sys::PetscInt;

/// A failed PETSc call, with PETSc's own message.
#[derive(Debug, Clone, thiserror::Error)]
#[error("PETSc error {code} in {call}: {message}")]
pub struct PetscError {
    pub code: i32,
    pub call: &'static str,
    pub message: String,
}

pub type Result<T> = std::result::Result<T, PetscError>;

impl PetscError {
    /// An error found on fracporo's side of a PETSc call (code -1), e.g. a matrix that is not in
    /// the state a routine needs.
    pub fn new(message: &str) -> PetscError {
        PetscError {
            code: -1,
            call: "fracporo",
            message: message.to_string(),
        }
    }
}

/// Turns a PETSc return code into a `Result`, fetching the message recorded by our error handler.
pub(crate) fn check(code: sys::PetscErrorCode, call: &'static str) -> Result<()> {
    if code == 0 {
        return Ok(());
    }
    let mut buf = vec![0 as std::os::raw::c_char; 4096];
    // SAFETY: buf is a writable buffer of the given length; the shim NUL-terminates it.
    unsafe { sys::fp_error_message(code, buf.as_mut_ptr(), buf.len()) };
    // SAFETY: fp_error_message always writes a NUL-terminated string into buf.
    let message = unsafe { CStr::from_ptr(buf.as_ptr()) }
        .to_string_lossy()
        .into_owned();
    Err(PetscError {
        code,
        call,
        message,
    })
}

/// Calls a PETSc function and converts its error code, naming the call in the error.
macro_rules! call {
    ($f:ident ( $($arg:expr),* $(,)? )) => {
        $crate::petsc::check($crate::petsc::sys::$f($($arg),*), stringify!($f))
    };
}
pub(crate) use call;

pub(crate) fn to_bool(b: bool) -> sys::PetscBool {
    if b {
        sys::PETSC_TRUE
    } else {
        sys::PETSC_FALSE
    }
}
