//! Distributed sparse matrices (AIJ family) with exact preallocation, and near-null spaces.

use super::{call, sys, to_bool, Int, Result, Vector};
use mpi::traits::AsRaw;
use std::ffi::CString;

/// A PETSc matrix.
pub struct Mat {
    pub(crate) raw: sys::Mat,
    owned: bool,
}

impl Mat {
    /// An empty distributed matrix of `rows` x `cols` local rows and columns (type not set yet).
    fn created<C: AsRaw<Raw = mpi::ffi::MPI_Comm>>(
        comm: &C,
        rows: usize,
        cols: usize,
    ) -> Result<Mat> {
        let mut a: sys::Mat = std::ptr::null_mut();
        // SAFETY: valid communicator and out-pointer; the Mat is owned (destroyed on drop) as soon as
        // it exists.
        unsafe {
            call!(MatCreate(comm.as_raw(), &mut a))?;
            let m = Mat {
                raw: a,
                owned: true,
            };
            call!(MatSetSizes(
                m.raw,
                rows as Int,
                cols as Int,
                sys::PETSC_DETERMINE as Int,
                sys::PETSC_DETERMINE as Int
            ))?;
            Ok(m)
        }
    }

    /// Exact preallocation (`d_nnz` / `o_nnz` per local block row, copied by PETSc); any entry
    /// outside it is an error instead of a silent reallocation.
    fn preallocate(&mut self, block_size: usize, d_nnz: &[Int], o_nnz: &[Int]) -> Result<()> {
        // SAFETY: valid Mat with sizes and type set; the arrays have one entry per local block row.
        unsafe {
            call!(MatXAIJSetPreallocation(
                self.raw,
                block_size as Int,
                d_nnz.as_ptr(),
                o_nnz.as_ptr(),
                std::ptr::null(),
                std::ptr::null()
            ))?;
            call!(MatSetOption(
                self.raw,
                sys::MAT_NEW_NONZERO_ALLOCATION_ERR,
                to_bool(true)
            ))
        }
    }

    /// A square distributed matrix with `local_rows` rows (and columns) on this rank. The type comes
    /// from the options database (`-<prefix>mat_type`, default `aij`), so the command line can change it.
    /// `d_nnz[r]` / `o_nnz[r]` count the non-zero (block) columns of local (block) row r inside / outside
    /// the diagonal block, exactly, from the mesh graph.
    pub fn new_square<C: AsRaw<Raw = mpi::ffi::MPI_Comm>>(
        comm: &C,
        prefix: &str,
        local_rows: usize,
        block_size: usize,
        d_nnz: &[Int],
        o_nnz: &[Int],
    ) -> Result<Mat> {
        assert_eq!(local_rows % block_size, 0);
        assert_eq!(d_nnz.len(), local_rows / block_size);
        assert_eq!(o_nnz.len(), local_rows / block_size);
        let p = CString::new(prefix).unwrap_or_default();
        let mut m = Mat::created(comm, local_rows, local_rows)?;
        // SAFETY: valid Mat and option strings.
        unsafe {
            if !prefix.is_empty() {
                call!(MatSetOptionsPrefix(m.raw, p.as_ptr()))?;
            }
            // Default type without forbidding -mat_type (MatSetType before SetFromOptions would).
            let key = format!("-{prefix}mat_type");
            super::Options::set_default(&key, "aij")?;
            call!(MatSetFromOptions(m.raw))?;
            call!(MatSetBlockSize(m.raw, block_size as Int))?;
        }
        m.preallocate(block_size, d_nnz, o_nnz)?;
        Ok(m)
    }

    /// A distributed AIJ matrix with `local_rows` x `local_cols` on this rank (type `aij`, not from
    /// the options database: an operator of fracporo's own, e.g. a prolongator). `d_nnz[r]` /
    /// `o_nnz[r]` count the non-zeros of local row r inside / outside the diagonal block.
    pub fn new_rect<C: AsRaw<Raw = mpi::ffi::MPI_Comm>>(
        comm: &C,
        local_rows: usize,
        local_cols: usize,
        d_nnz: &[Int],
        o_nnz: &[Int],
    ) -> Result<Mat> {
        assert_eq!(d_nnz.len(), local_rows);
        assert_eq!(o_nnz.len(), local_rows);
        let aij = CString::new("aij").unwrap_or_default();
        let mut m = Mat::created(comm, local_rows, local_cols)?;
        // SAFETY: valid Mat and type string.
        unsafe { call!(MatSetType(m.raw, aij.as_ptr()))? };
        m.preallocate(1, d_nnz, o_nnz)?;
        Ok(m)
    }

    pub(crate) fn borrowed(raw: sys::Mat) -> Mat {
        Mat { raw, owned: false }
    }

    pub fn zero_entries(&mut self) -> Result<()> {
        // SAFETY: valid Mat.
        unsafe { call!(MatZeroEntries(self.raw)) }
    }

    /// Adds a dense block `vals` (row-major, rows.len() x cols.len()) at global indices.
    /// Negative indices are ignored by PETSc (used to drop Dirichlet rows/columns).
    pub fn add_values(&mut self, rows: &[Int], cols: &[Int], vals: &[f64]) -> Result<()> {
        assert_eq!(rows.len() * cols.len(), vals.len());
        // SAFETY: slices valid for their lengths.
        unsafe {
            call!(MatSetValues(
                self.raw,
                rows.len() as Int,
                rows.as_ptr(),
                cols.len() as Int,
                cols.as_ptr(),
                vals.as_ptr(),
                sys::ADD_VALUES
            ))
        }
    }

    /// The matrix type name (e.g. `seqaij`, `mpiaij`, `mpibaij`).
    pub fn type_name(&self) -> Result<String> {
        let mut t: sys::MatType = std::ptr::null();
        // SAFETY: valid Mat; PETSc returns a pointer to its own NUL-terminated type name (or NULL).
        unsafe {
            call!(MatGetType(self.raw, &mut t))?;
            if t.is_null() {
                return Ok(String::new());
            }
            Ok(std::ffi::CStr::from_ptr(t).to_string_lossy().into_owned())
        }
    }

    /// Replaces the preallocation by the coordinate list `(rows[k], cols[k])` (global indices,
    /// repeats allowed, entries on other ranks allowed); PETSc may overwrite both arrays.
    /// Collective. The values then come in that order through [`Mat::set_values_coo`] with the
    /// returned layout.
    pub fn set_preallocation_coo(
        &mut self,
        rows: &mut [Int],
        cols: &mut [Int],
    ) -> Result<CooLayout> {
        assert_eq!(rows.len(), cols.len());
        // SAFETY: both arrays hold rows.len() writable indices; PETSc copies what it keeps.
        unsafe {
            call!(MatSetPreallocationCOO(
                self.raw,
                rows.len() as sys::PetscCount,
                rows.as_mut_ptr(),
                cols.as_mut_ptr()
            ))?
        };
        Ok(CooLayout {
            raw: self.raw,
            len: rows.len(),
        })
    }

    /// Sets every value of the coordinate list of `layout` (the latest
    /// [`Mat::set_preallocation_coo`] of this matrix) at once, repeats summed, replacing the old
    /// values, and assembles. Collective. Panics unless `layout` is this matrix's and `vals` has
    /// one value per entry.
    pub fn set_values_coo(&mut self, layout: &CooLayout, vals: &[f64]) -> Result<()> {
        assert!(layout.raw == self.raw, "COO layout of another matrix");
        assert_eq!(vals.len(), layout.len, "one value per COO entry");
        // SAFETY: vals holds one value per entry of the COO list PETSc holds; PETSc only reads it.
        unsafe { call!(MatSetValuesCOO(self.raw, vals.as_ptr(), sys::INSERT_VALUES)) }
    }

    pub fn assemble(&mut self) -> Result<()> {
        // SAFETY: valid Mat.
        unsafe {
            call!(MatAssemblyBegin(self.raw, sys::MAT_FINAL_ASSEMBLY))?;
            call!(MatAssemblyEnd(self.raw, sys::MAT_FINAL_ASSEMBLY))
        }
    }

    /// y = A x
    pub fn mult(&self, x: &Vector, y: &mut Vector) -> Result<()> {
        // SAFETY: valid objects of matching layout (PETSc checks).
        unsafe { call!(MatMult(self.raw, x.raw, y.raw)) }
    }

    pub fn set_near_null_space(&mut self, ns: &NullSpace) -> Result<()> {
        // SAFETY: valid objects; PETSc takes a reference.
        unsafe { call!(MatSetNearNullSpace(self.raw, ns.raw)) }
    }

    /// Non-zeros stored (global) and memory in bytes (global), from MatGetInfo.
    pub fn info_global(&self) -> Result<(f64, f64)> {
        let mut info = std::mem::MaybeUninit::<sys::MatInfo>::zeroed();
        // SAFETY: valid Mat; MatGetInfo fills the struct.
        unsafe {
            call!(MatGetInfo(self.raw, sys::MAT_GLOBAL_SUM, info.as_mut_ptr()))?;
            let info = info.assume_init();
            Ok((info.nz_used, info.memory))
        }
    }
}

/// The COO list a matrix was preallocated with (its length), as [`Mat::set_values_coo`] needs it.
/// Only the latest preallocation of a matrix is valid: the caller keeps just that one.
pub struct CooLayout {
    raw: sys::Mat,
    len: usize,
}

impl Drop for Mat {
    fn drop(&mut self) {
        if self.owned && !self.raw.is_null() {
            // SAFETY: owned Mat destroyed once.
            unsafe {
                sys::MatDestroy(&mut self.raw);
            }
        }
    }
}

/// A (near-)null space, e.g. the rigid-body modes of elasticity for algebraic multigrid.
pub struct NullSpace {
    pub(crate) raw: sys::MatNullSpace,
}

impl NullSpace {
    /// Rigid-body modes from interleaved nodal coordinates (`coords` has block size 2).
    pub fn rigid_body(coords: &Vector) -> Result<NullSpace> {
        let mut ns: sys::MatNullSpace = std::ptr::null_mut();
        // SAFETY: valid Vec with block size set by the caller (PETSc checks).
        unsafe { call!(MatNullSpaceCreateRigidBody(coords.raw, &mut ns))? };
        Ok(NullSpace { raw: ns })
    }

    pub(crate) fn as_object(&self) -> sys::PetscObject {
        self.raw as sys::PetscObject
    }
}

impl Drop for NullSpace {
    fn drop(&mut self) {
        // SAFETY: owned null space, reference counted by PETSc.
        unsafe {
            sys::MatNullSpaceDestroy(&mut self.raw);
        }
    }
}

impl Mat {
    /// Another owning handle to the same matrix (PETSc reference counting): both may be dropped in
    /// any order.
    pub fn share(&self) -> Result<Mat> {
        // SAFETY: valid Mat; the new handle's Drop releases the reference taken here.
        unsafe { call!(PetscObjectReference(self.raw as sys::PetscObject))? };
        Ok(Mat {
            raw: self.raw,
            owned: true,
        })
    }
}
