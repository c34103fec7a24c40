//! The PETSc options database.

use super::{call, sys, Result};
use std::ffi::CString;

/// Access to the global options database.
pub struct Options;

fn cstr(s: &str) -> CString {
    CString::new(s).unwrap_or_default()
}

impl Options {
    /// Sets `-name value` (value may be empty for a flag).
    pub fn set(name: &str, value: &str) -> Result<()> {
        let n = cstr(name);
        let v = cstr(value);
        let vp = if value.is_empty() {
            std::ptr::null()
        } else {
            v.as_ptr()
        };
        // SAFETY: valid NUL-terminated strings; NULL options object means the global database.
        unsafe { call!(PetscOptionsSetValue(std::ptr::null_mut(), n.as_ptr(), vp)) }
    }

    /// Whether `-name` was given (on the command line, in a file, or set before).
    pub fn has(name: &str) -> Result<bool> {
        let n = cstr(name);
        let mut set: sys::PetscBool = sys::PETSC_FALSE;
        // SAFETY: valid strings and out-pointer.
        unsafe {
            call!(PetscOptionsHasName(
                std::ptr::null_mut(),
                std::ptr::null(),
                n.as_ptr(),
                &mut set
            ))?
        };
        Ok(set == sys::PETSC_TRUE)
    }

    /// Sets `-name value` only if the user did not give `-name`: defaults that the command line overrides.
    pub fn set_default(name: &str, value: &str) -> Result<()> {
        if !Self::has(name)? {
            Self::set(name, value)?;
        }
        Ok(())
    }

    /// Reads a string option.
    pub fn get_string(name: &str) -> Result<Option<String>> {
        let n = cstr(name);
        let mut buf = vec![0 as std::os::raw::c_char; 1024];
        let mut set: sys::PetscBool = sys::PETSC_FALSE;
        // SAFETY: buf has the declared length; PETSc NUL-terminates.
        unsafe {
            call!(PetscOptionsGetString(
                std::ptr::null_mut(),
                std::ptr::null(),
                n.as_ptr(),
                buf.as_mut_ptr(),
                buf.len(),
                &mut set
            ))?
        };
        if set != sys::PETSC_TRUE {
            return Ok(None);
        }
        // SAFETY: NUL-terminated by PETSc.
        Ok(Some(
            unsafe { std::ffi::CStr::from_ptr(buf.as_ptr()) }
                .to_string_lossy()
                .into_owned(),
        ))
    }

    /// Whether some option of the database (any prefix) chooses the PC type `pc_type`: a
    /// `-...pc_type` with that value, or a `-...pc_composite_pcs` list that contains it.
    pub fn names_pc_type(pc_type: &str) -> Result<bool> {
        let mut all: *mut std::os::raw::c_char = std::ptr::null_mut();
        // SAFETY: NULL options object means the global database; PETSc allocates the string.
        unsafe { call!(PetscOptionsGetAll(std::ptr::null_mut(), &mut all))? };
        if all.is_null() {
            return Ok(false);
        }
        // SAFETY: a NUL-terminated string allocated by PETSc, copied before it is freed with
        // PetscFree (through the shim).
        let text = unsafe { std::ffi::CStr::from_ptr(all) }
            .to_string_lossy()
            .into_owned();
        // SAFETY: `all` came from PetscMalloc and is freed once.
        unsafe { call!(fp_free(all.cast()))? };
        let words: Vec<&str> = text.split_whitespace().collect();
        Ok(words.windows(2).any(|w| {
            w[0].starts_with('-')
                && ((w[0].ends_with("pc_type") && w[1] == pc_type)
                    || (w[0].ends_with("pc_composite_pcs")
                        && w[1].split(',').any(|t| t == pc_type)))
        }))
    }

    /// Applies the lines of an options file as defaults (`-key value` pairs, `#` comments): each option
    /// is set only when the user has not given it, so command-line options and `-options_file` win.
    pub fn apply_defaults_text(text: &str) -> Result<()> {
        for line in text.lines() {
            let line = line.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let mut it = line.splitn(2, char::is_whitespace);
            let key = it.next().unwrap_or("");
            let val = it.next().unwrap_or("").trim();
            if key.starts_with('-') {
                Self::set_default(key, val)?;
            }
        }
        Ok(())
    }
}
