//! PETSc initialization on rsmpi's world communicator, and finalization before MPI.

use super::{call, sys, Result};
use mpi::traits::AsRaw;
use std::ffi::CString;
use std::os::raw::{c_char, c_int};

/// A live PETSc session. Create it after rsmpi's universe and drop it before; every PETSc object
/// must be dropped before this guard (they borrow nothing from it, so keep them in an inner scope).
pub struct Petsc {
    // PetscInitialize keeps pointers into argv: these must outlive PetscFinalize.
    _args: Vec<CString>,
    _argv: Vec<*mut c_char>,
}

impl Petsc {
    /// Initializes PETSc with `args` (PETSc options; the first entry is the program name) on `world`.
    pub fn init<C: AsRaw<Raw = mpi::ffi::MPI_Comm>>(
        world: &C,
        args: &[String],
        help: &str,
    ) -> Result<Petsc> {
        let cargs: Vec<CString> = args
            .iter()
            .map(|a| {
                CString::new(a.as_str()).unwrap_or_else(|_| CString::new("?").expect("static"))
            })
            .collect();
        let mut argv: Vec<*mut c_char> = cargs.iter().map(|c| c.as_ptr() as *mut c_char).collect();
        argv.push(std::ptr::null_mut());
        let mut argc: c_int = cargs.len() as c_int;
        let mut argv_ptr: *mut *mut c_char = argv.as_mut_ptr();
        let chelp = CString::new(help).unwrap_or_default();
        // SAFETY: MPI is initialized (rsmpi) and PETSc is not yet; PETSC_COMM_WORLD must be set before
        // PetscInitialize. argv/cargs live in the returned guard, so the pointers PETSc keeps stay valid.
        unsafe {
            sys::fp_set_comm_world(world.as_raw());
            let code =
                sys::PetscInitialize(&mut argc, &mut argv_ptr, std::ptr::null(), chelp.as_ptr());
            if code != 0 {
                return Err(super::PetscError {
                    code,
                    call: "PetscInitialize",
                    message: "PETSc failed to initialize (see the message above)".into(),
                });
            }
            call!(fp_push_return_error_handler())?;
        }
        super::frame::register()?;
        super::frame::register_sa()?;
        // SAFETY: pure queries of compile-time constants of the linked library.
        let (real, isize) = unsafe { (sys::fp_scalar_is_real_double(), sys::fp_int_size()) };
        if real != 1 || isize != 4 {
            return Err(super::PetscError {
                code: -1,
                call: "PetscInitialize",
                message: format!(
                    "the linked PETSc is not real double with 32-bit indices (real={real}, sizeof(PetscInt)={isize})"
                ),
            });
        }
        Ok(Petsc {
            _args: cargs,
            _argv: argv,
        })
    }
}

impl Drop for Petsc {
    fn drop(&mut self) {
        super::frame::clear_frame_rotation();
        super::frame::clear_sa_tentative();
        // SAFETY: all PETSc objects were dropped before this guard (documented contract); MPI is still up
        // because rsmpi's universe outlives this guard.
        unsafe {
            sys::PetscFinalize();
        }
    }
}
