//! The PC type `fpframe` (`c/frame_pc.c`): a preconditioner applied in a rotated basis,
//! `R P(R^T A R) R^T`, with the rotation `R` given here. fracporo uses it for the displacement block
//! of scenes with split-node fractures (the rotation into the fractures' (t, n) frames).
//! Also the PC type `fpsa` (`c/sa_pc.c`): smoothed aggregation multigrid on aggregates of the mesh
//! graph, whose tentative prolongators are given here.

use super::{call, sys, Mat, Result};

/// Makes `-pc_type fpframe` (and `-fieldsplit_u_pc_type fpframe`) known to PETSc. Called once after
/// `PetscInitialize`.
pub(crate) fn register() -> Result<()> {
    // SAFETY: PETSc is initialized; registration copies the name.
    unsafe { call!(fp_frame_register()) }
}

/// Sets the rotation that every `fpframe` PC set up from now on uses (PETSc keeps a reference, so
/// `r` may be dropped). Its row layout must be the one of the operator the PC preconditions.
pub fn set_frame_rotation(r: &Mat) -> Result<()> {
    // SAFETY: valid assembled Mat; the shim takes its own reference.
    unsafe { call!(fp_frame_set_rotation(r.raw)) }
}

/// Releases the rotation (before `PetscFinalize`).
pub(crate) fn clear_frame_rotation() {
    // SAFETY: destroying the shim's reference (or nothing when none is held).
    unsafe {
        sys::fp_frame_set_rotation(std::ptr::null_mut());
    }
}

/// Makes `-pc_type fpsa` (and `-fieldsplit_u_pc_type fpsa`) known to PETSc. Called once after
/// `PetscInitialize`.
pub(crate) fn register_sa() -> Result<()> {
    // SAFETY: PETSc is initialized; registration copies the name.
    unsafe { call!(fp_sa_register()) }
}

/// Sets the tentative prolongators (finest first) that every `fpsa` PC set up from now on uses
/// (the shim keeps references, so `t` may be dropped). `t[0]` has the row layout of the operator.
pub fn set_sa_tentative(t: &[Mat]) -> Result<()> {
    let mut raw: Vec<sys::Mat> = t.iter().map(|m| m.raw).collect();
    // SAFETY: `raw` holds `t.len()` valid assembled Mats; the shim references each before returning.
    unsafe {
        call!(fp_sa_set_tentative(
            raw.len() as sys::PetscInt,
            raw.as_mut_ptr()
        ))
    }
}

/// Releases the tentative prolongators (before `PetscFinalize`).
pub(crate) fn clear_sa_tentative() {
    // SAFETY: destroying the shim's references (or nothing when none are held).
    unsafe {
        sys::fp_sa_set_tentative(0, std::ptr::null_mut());
    }
}
