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
    /// `nnz(type name)` gives `d_nnz[r]` / `o_nnz[r]`, the non-zero (block) columns of local (block)
    /// row r inside / outside the diagonal block (exactly, from the mesh graph; or zeros for a
    /// matrix whose storage [`Mat::replace_storage`] will replace before any value is set).
    pub fn new_square<C: AsRaw<Raw = mpi::ffi::MPI_Comm>>(
        comm: &C,
        prefix: &str,
        local_rows: usize,
        block_size: usize,
        nnz: impl FnOnce(&str) -> (Vec<Int>, Vec<Int>),
    ) -> Result<Mat> {
        assert_eq!(local_rows % block_size, 0);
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
        let (d_nnz, o_nnz) = nnz(&m.type_name()?);
        assert_eq!(d_nnz.len(), local_rows / block_size);
        assert_eq!(o_nnz.len(), local_rows / block_size);
        m.preallocate(block_size, &d_nnz, &o_nnz)?;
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

    /// Whether the matrix has been assembled (it then has its final pattern when new non-zeros
    /// are an error, as with [`Mat::new_square`]).
    pub fn is_assembled(&self) -> Result<bool> {
        let mut b = to_bool(false);
        // SAFETY: valid Mat, out-pointer.
        unsafe { call!(MatAssembled(self.raw, &mut b))? };
        Ok(b == to_bool(true))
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

/// This rank's rows of an assembled `seqaij` / `mpiaij` matrix as PETSc stores them: the diagonal
/// block (columns of the rank's own column range) and, on several ranks, the off-diagonal block. A
/// stored entry's *position* is its index in the diagonal block's value array, or the diagonal
/// block's length plus its index in the off-diagonal block's value array (see
/// [`Mat::with_local_values`]).
pub struct LocalPattern {
    /// Global index of the first local row.
    pub row_start: Int,
    /// First and one-past-last global column of the diagonal block.
    pub col_range: (Int, Int),
    diag_ptr: Vec<Int>,
    /// Diagonal-block columns, local (global minus `col_range.0`), sorted within a row.
    diag_cols: Vec<Int>,
    off_ptr: Vec<Int>,
    /// Off-diagonal-block columns, global, sorted within a row, with their index in the block's
    /// value array.
    off_cols: Vec<(Int, Int)>,
}

impl LocalPattern {
    /// Number of local rows.
    pub fn rows(&self) -> usize {
        self.diag_ptr.len() - 1
    }

    /// Stored entries of the diagonal block (the first positions).
    pub fn diag_len(&self) -> usize {
        *self.diag_ptr.last().unwrap_or(&0) as usize
    }

    /// Stored entries of the diagonal and of the off-diagonal block, as
    /// [`Mat::with_local_values`] takes them.
    pub fn lens(&self) -> (usize, usize) {
        (self.diag_len(), self.off_cols.len())
    }

    /// Stored entries in all.
    pub fn len(&self) -> usize {
        self.diag_len() + self.off_cols.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Where local row `row` starts in the value arrays of the diagonal and the off-diagonal
    /// block (row-major, as PETSc stores them); `row_start(rows())` is their lengths.
    pub fn row_start(&self, row: usize) -> (usize, usize) {
        (self.diag_ptr[row] as usize, self.off_ptr[row] as usize)
    }

    /// The position of the entry at local row `row`, global column `col`, if it is stored.
    #[inline]
    pub fn position(&self, row: usize, col: Int) -> Option<usize> {
        let (c0, c1) = self.col_range;
        if col >= c0 && col < c1 {
            let (a, b) = (self.diag_ptr[row] as usize, self.diag_ptr[row + 1] as usize);
            let i = self.diag_cols[a..b].binary_search(&(col - c0)).ok()?;
            Some(a + i)
        } else {
            let (a, b) = (self.off_ptr[row] as usize, self.off_ptr[row + 1] as usize);
            let row = &self.off_cols[a..b];
            let i = row.binary_search_by_key(&col, |e| e.0).ok()?;
            Some(self.diag_len() + row[i].1 as usize)
        }
    }

    /// Every stored entry of local row `row`: (global column, position).
    pub fn row(&self, row: usize) -> impl Iterator<Item = (Int, usize)> + '_ {
        let (a, b) = (self.diag_ptr[row] as usize, self.diag_ptr[row + 1] as usize);
        let (c, d) = (self.off_ptr[row] as usize, self.off_ptr[row + 1] as usize);
        let c0 = self.col_range.0;
        let nd = self.diag_len();
        (a..b).map(move |k| (self.diag_cols[k] + c0, k)).chain(
            self.off_cols[c..d]
                .iter()
                .map(move |e| (e.0, nd + e.1 as usize)),
        )
    }
}

/// The sequential blocks of a `seqaij` (itself) or `mpiaij` matrix, and the off-diagonal block's
/// global columns.
struct Blocks {
    diag: sys::Mat,
    off: Option<(sys::Mat, *const Int)>,
}

/// Row pointers and columns of a sequential AIJ block (PETSc's own arrays, valid until restored).
struct RowIj {
    mat: sys::Mat,
    n: Int,
    ia: *const Int,
    ja: *const Int,
}

impl RowIj {
    fn get(mat: sys::Mat) -> Result<RowIj> {
        let (mut n, mut ia, mut ja) = (0 as Int, std::ptr::null(), std::ptr::null());
        let mut done = to_bool(false);
        // SAFETY: valid sequential AIJ Mat; PETSc hands out its own arrays (no shift, not
        // symmetrized, no inode compression) until MatRestoreRowIJ below.
        unsafe {
            call!(MatGetRowIJ(
                mat,
                0,
                to_bool(false),
                to_bool(false),
                &mut n,
                &mut ia,
                &mut ja,
                &mut done
            ))?
        };
        if done == to_bool(false) || ia.is_null() {
            return Err(super::PetscError::new(
                "MatGetRowIJ: the matrix does not give its row structure",
            ));
        }
        Ok(RowIj { mat, n, ia, ja })
    }

    fn ptr(&self) -> &[Int] {
        // SAFETY: ia holds n + 1 row pointers while not restored.
        unsafe { std::slice::from_raw_parts(self.ia, self.n as usize + 1) }
    }

    fn cols(&self) -> &[Int] {
        let nnz = self.ptr()[self.n as usize] as usize;
        if nnz == 0 {
            return &[];
        }
        // SAFETY: ja holds ia[n] column indices while not restored.
        unsafe { std::slice::from_raw_parts(self.ja, nnz) }
    }
}

impl Drop for RowIj {
    fn drop(&mut self) {
        let mut done = to_bool(false);
        // SAFETY: restores exactly what MatGetRowIJ handed out, once.
        unsafe {
            sys::MatRestoreRowIJ(
                self.mat,
                0,
                to_bool(false),
                to_bool(false),
                &mut self.n,
                &mut self.ia,
                &mut self.ja,
                &mut done,
            );
        }
    }
}

/// The value array of a sequential AIJ block, borrowed until dropped.
struct Values {
    mat: sys::Mat,
    a: *mut f64,
}

impl Values {
    fn get(mat: sys::Mat) -> Result<Values> {
        let mut a = std::ptr::null_mut();
        // SAFETY: valid sequential AIJ Mat; the array is PETSc's until MatSeqAIJRestoreArray.
        unsafe { call!(MatSeqAIJGetArray(mat, &mut a))? };
        Ok(Values { mat, a })
    }

    fn slice(&mut self, len: usize) -> &mut [f64] {
        if len == 0 {
            return &mut [];
        }
        // SAFETY: the block stores `len` values (its ia[n], checked by the caller); the array is
        // borrowed exclusively through `self`.
        unsafe { std::slice::from_raw_parts_mut(self.a, len) }
    }
}

impl Drop for Values {
    fn drop(&mut self) {
        // SAFETY: restores the array taken in `get`, once; this also marks the block changed.
        unsafe {
            sys::MatSeqAIJRestoreArray(self.mat, &mut self.a);
        }
    }
}

impl Mat {
    fn blocks(&self) -> Result<Blocks> {
        match self.type_name()?.as_str() {
            "seqaij" => Ok(Blocks {
                diag: self.raw,
                off: None,
            }),
            "mpiaij" => {
                let (mut d, mut o, mut g) =
                    (std::ptr::null_mut(), std::ptr::null_mut(), std::ptr::null());
                // SAFETY: valid assembled MPIAIJ Mat; the blocks and column map stay PETSc's.
                unsafe { call!(MatMPIAIJGetSeqAIJ(self.raw, &mut d, &mut o, &mut g))? };
                Ok(Blocks {
                    diag: d,
                    off: Some((o, g)),
                })
            }
            t => Err(super::PetscError::new(&format!(
                "direct access to the storage of a `{t}` matrix (only seqaij and mpiaij)"
            ))),
        }
    }

    /// The stored pattern of this rank's rows (the matrix must be assembled).
    pub fn local_pattern(&self) -> Result<LocalPattern> {
        let b = self.blocks()?;
        let (mut c0, mut c1, mut r0, mut r1) = (0, 0, 0, 0);
        // SAFETY: valid Mat, out-pointers.
        unsafe {
            call!(MatGetOwnershipRangeColumn(self.raw, &mut c0, &mut c1))?;
            call!(MatGetOwnershipRange(self.raw, &mut r0, &mut r1))?;
        }
        let d = RowIj::get(b.diag)?;
        let (diag_ptr, diag_cols) = (d.ptr().to_vec(), d.cols().to_vec());
        let rows = diag_ptr.len() - 1;
        let (mut off_ptr, mut off_cols) = (vec![0 as Int; rows + 1], Vec::new());
        if let Some((o, garray)) = b.off {
            let r = RowIj::get(o)?;
            let (ptr, cols) = (r.ptr(), r.cols());
            if ptr.len() != rows + 1 {
                return Err(super::PetscError::new(
                    "the off-diagonal block has another number of rows",
                ));
            }
            let ncols = cols.iter().map(|&c| c + 1).max().unwrap_or(0) as usize;
            // SAFETY: garray maps each of the block's ncols compressed columns to a global one.
            let g = unsafe { std::slice::from_raw_parts(garray, ncols) };
            off_cols.reserve(cols.len());
            for i in 0..rows {
                let (a, e) = (ptr[i] as usize, ptr[i + 1] as usize);
                let start = off_cols.len();
                off_cols.extend((a..e).map(|k| (g[cols[k] as usize], k as Int)));
                off_cols[start..].sort_unstable();
                off_ptr[i + 1] = off_cols.len() as Int;
            }
        }
        if diag_ptr.len() != (r1 - r0) as usize + 1 {
            return Err(super::PetscError::new(
                "the diagonal block has another number of rows than the rank owns",
            ));
        }
        Ok(LocalPattern {
            row_start: r0,
            col_range: (c0, c1),
            diag_ptr,
            diag_cols,
            off_ptr,
            off_cols,
        })
    }

    /// Calls `f` with the value arrays of this rank's diagonal and off-diagonal blocks (the
    /// latter empty on one rank), which must hold `lens` entries ([`LocalPattern::lens`] of this
    /// matrix's current pattern; an error otherwise). The matrix must be assembled again
    /// afterwards ([`Mat::assemble`]) for PETSc to see the new values.
    pub fn with_local_values<R>(
        &mut self,
        lens: (usize, usize),
        f: impl FnOnce(&mut [f64], &mut [f64]) -> R,
    ) -> Result<R> {
        let b = self.blocks()?;
        let nd = RowIj::get(b.diag)?.cols().len();
        let no = match b.off {
            Some((o, _)) => RowIj::get(o)?.cols().len(),
            None => 0,
        };
        if (nd, no) != lens {
            return Err(super::PetscError::new(
                "the matrix no longer has the stored pattern it was read with",
            ));
        }
        let mut dv = Values::get(b.diag)?;
        let mut ov = match b.off {
            Some((o, _)) => Some(Values::get(o)?),
            None => None,
        };
        let mut empty: [f64; 0] = [];
        let off = match ov.as_mut() {
            Some(v) => v.slice(no),
            None => &mut empty[..],
        };
        Ok(f(dv.slice(nd), off))
    }
}

/// One rank's rows of an AIJ matrix, split the way PETSc stores them in parallel: the diagonal
/// block (columns of the rank's own range, numbered from its first) and the off-diagonal block
/// (the other columns, global); columns sorted within a row, no repeats. Row pointers start at 0.
#[derive(Debug, Default, Clone, PartialEq, Eq)]
pub struct SplitCsr {
    pub diag_ptr: Vec<Int>,
    pub diag_cols: Vec<Int>,
    pub off_ptr: Vec<Int>,
    pub off_cols: Vec<Int>,
}

impl SplitCsr {
    pub fn rows(&self) -> usize {
        self.diag_ptr.len().saturating_sub(1)
    }

    /// Entries of the diagonal and off-diagonal block.
    pub fn lens(&self) -> (usize, usize) {
        (self.diag_cols.len(), self.off_cols.len())
    }
}

/// Whether `ptr` / `cols` are a CSR block PETSc can work on: row pointers from 0 to the number
/// of columns, never decreasing; columns in `lo..hi`, increasing within a row.
fn csr_block_fits(ptr: &[Int], cols: &[Int], lo: Int, hi: Int) -> bool {
    ptr.first() == Some(&0)
        && ptr.last().map(|&e| e as usize) == Some(cols.len())
        && ptr.windows(2).all(|w| {
            w[0] <= w[1]
                && w[1] as usize <= cols.len()
                && cols[w[0] as usize..w[1] as usize]
                    .windows(2)
                    .all(|c| c[0] < c[1])
        })
        && cols.iter().all(|&c| c >= lo && c < hi)
}

/// Arrays a sequential AIJ block works on in place (created on them, not copied): they live in a
/// PETSc container composed on the block, so they go when the block goes.
struct BlockArrays {
    ptr: Vec<Int>,
    cols: Vec<Int>,
    vals: Vec<f64>,
}

impl BlockArrays {
    /// The block's arrays, its values in `vals` (any contents: zeroed, sized to the block; a
    /// capacity beyond the block's stays untouched).
    fn new(ptr: Vec<Int>, cols: Vec<Int>, mut vals: Vec<f64>) -> Box<BlockArrays> {
        vals.clear();
        vals.reserve_exact(cols.len());
        super::prefault_first(&mut vals, cols.len());
        vals.resize(cols.len(), 0.0);
        Box::new(BlockArrays { ptr, cols, vals })
    }
}

unsafe extern "C" fn free_block_arrays(ctx: *mut std::ffi::c_void) -> sys::PetscErrorCode {
    if !ctx.is_null() {
        // SAFETY: `ctx` is the Box leaked by `keep_with`, handed back once, when PETSc destroys
        // the container (after the block that used the arrays).
        drop(unsafe { Box::from_raw(ctx as *mut BlockArrays) });
    }
    0
}

/// Makes `block` the owner of `arrays` (a container composed on it).
fn keep_with(block: sys::Mat, arrays: Box<BlockArrays>) -> Result<()> {
    let mut comm = std::mem::MaybeUninit::<mpi::ffi::MPI_Comm>::uninit();
    let mut c: sys::PetscContainer = std::ptr::null_mut();
    let ptr = Box::into_raw(arrays);
    let key = CString::new("fp_block_arrays").unwrap_or_default();
    // SAFETY: valid Mat; the container takes the Box (freed by `free_block_arrays`, also when a
    // call below fails after the destroy callback is set); composing takes a reference, so
    // dropping ours leaves the block the only owner.
    unsafe {
        let made = call!(PetscObjectGetComm(
            block as sys::PetscObject,
            comm.as_mut_ptr()
        ))
        .and_then(|_| call!(PetscContainerCreate(comm.assume_init(), &mut c)));
        if let Err(e) = made {
            drop(Box::from_raw(ptr));
            return Err(e);
        }
        call!(PetscContainerSetPointer(c, ptr as *mut std::ffi::c_void))?;
        call!(PetscContainerSetUserDestroy(c, Some(free_block_arrays)))?;
        let composed = call!(PetscObjectCompose(
            block as sys::PetscObject,
            key.as_ptr(),
            c as sys::PetscObject
        ));
        call!(PetscContainerDestroy(&mut c))?;
        composed
    }
}

impl Mat {
    /// Gives this `seqaij` / `mpiaij` matrix the pattern `csr` (this rank's rows), all values zero,
    /// assembled, in place of what it stored: PETSc works on the arrays of `csr` (no copy, no
    /// row-by-row insertion), which the matrix owns from now on. The object stays the same (what
    /// SNES, KSP or another handle refer to), and so do its options prefix, block sizes and near
    /// null space; new non-zeros are an error. The diagonal block's values go to `spare` (any
    /// contents; memory the caller has touched already is faster to use on this kind of machine
    /// than fresh pages, which an empty vector gives). Collective.
    pub fn replace_storage(&mut self, csr: SplitCsr, spare: Vec<f64>) -> Result<()> {
        let kind = self.type_name()?;
        let (mut r0, mut r1, mut c0, mut c1, mut cn) = (0, 0, 0, 0, 0);
        let (mut rbs, mut cbs) = (1, 1);
        let mut comm = std::mem::MaybeUninit::<mpi::ffi::MPI_Comm>::uninit();
        let mut prefix: *const std::os::raw::c_char = std::ptr::null();
        let mut ns: sys::MatNullSpace = std::ptr::null_mut();
        // SAFETY: valid Mat, out-pointers; the prefix and null space stay the old matrix's until
        // it is replaced below (the new one takes its own copy and reference first).
        unsafe {
            call!(MatGetOwnershipRange(self.raw, &mut r0, &mut r1))?;
            call!(MatGetOwnershipRangeColumn(self.raw, &mut c0, &mut c1))?;
            call!(MatGetSize(self.raw, std::ptr::null_mut(), &mut cn))?;
            call!(MatGetBlockSizes(self.raw, &mut rbs, &mut cbs))?;
            call!(PetscObjectGetComm(
                self.raw as sys::PetscObject,
                comm.as_mut_ptr()
            ))?;
            call!(MatGetOptionsPrefix(self.raw, &mut prefix))?;
            call!(MatGetNearNullSpace(self.raw, &mut ns))?;
        }
        let rows = (r1 - r0) as usize;
        let bad = |what: &str| Err(super::PetscError::new(&format!("replace_storage: {what}")));
        if csr.rows() != rows || csr.off_ptr.len() != rows + 1 {
            return bad("the pattern has another number of rows than the rank owns");
        }
        if !csr_block_fits(&csr.diag_ptr, &csr.diag_cols, 0, c1 - c0)
            || !csr_block_fits(&csr.off_ptr, &csr.off_cols, 0, cn)
            || csr.off_cols.iter().any(|&c| c >= c0 && c < c1)
        {
            return bad("row pointers, columns or their order do not fit the matrix");
        }
        let split = match kind.as_str() {
            "seqaij" if csr.off_cols.is_empty() => false,
            "mpiaij" => true,
            t => {
                return bad(&format!(
                    "a `{t}` matrix (seqaij without other ranks' columns, or mpiaij)"
                ))
            }
        };
        let mut d = BlockArrays::new(csr.diag_ptr, csr.diag_cols, spare);
        let mut o = BlockArrays::new(csr.off_ptr, csr.off_cols, Vec::new());
        let mut new: sys::Mat = std::ptr::null_mut();
        // SAFETY: `comm` was filled by PetscObjectGetComm above. The arrays are checked above and
        // live on the heap (moving a Box does not move them) until the blocks that use them are
        // destroyed (`keep_with`); on an error before that, `fresh` (declared after them) is
        // destroyed first, and destroying a block never reads arrays it does not own.
        unsafe {
            let comm = comm.assume_init();
            // No `-mat_view` of the matrix as it is created (empty, without the block sizes and
            // near null space set below): the viewer options are off for this call only.
            call!(PetscOptionsPushGetViewerOff(to_bool(true)))?;
            let made = if split {
                call!(MatCreateMPIAIJWithSplitArrays(
                    comm,
                    rows as Int,
                    c1 - c0,
                    sys::PETSC_DETERMINE as Int,
                    sys::PETSC_DETERMINE as Int,
                    d.ptr.as_mut_ptr(),
                    d.cols.as_mut_ptr(),
                    d.vals.as_mut_ptr(),
                    o.ptr.as_mut_ptr(),
                    o.cols.as_mut_ptr(),
                    o.vals.as_mut_ptr(),
                    &mut new
                ))
            } else {
                call!(MatCreateSeqAIJWithArrays(
                    comm,
                    rows as Int,
                    c1 - c0,
                    d.ptr.as_mut_ptr(),
                    d.cols.as_mut_ptr(),
                    d.vals.as_mut_ptr(),
                    &mut new
                ))
            };
            let fresh = Mat {
                raw: new,
                owned: true,
            };
            call!(PetscOptionsPopGetViewerOff())?;
            made?;
            if split {
                let (mut a, mut b, mut g) =
                    (std::ptr::null_mut(), std::ptr::null_mut(), std::ptr::null());
                call!(MatMPIAIJGetSeqAIJ(fresh.raw, &mut a, &mut b, &mut g))?;
                keep_with(a, d)?;
                keep_with(b, o)?;
            } else {
                keep_with(fresh.raw, d)?;
                drop(o);
            }
            call!(MatSetBlockSizes(fresh.raw, rbs, cbs))?;
            if !prefix.is_null() {
                call!(MatSetOptionsPrefix(fresh.raw, prefix))?;
            }
            if !ns.is_null() {
                call!(MatSetNearNullSpace(fresh.raw, ns))?;
            }
            call!(MatSetOption(
                fresh.raw,
                sys::MAT_NEW_NONZERO_ALLOCATION_ERR,
                to_bool(true)
            ))?;
            call!(MatSetOption(
                fresh.raw,
                sys::MAT_NO_OFF_PROC_ENTRIES,
                to_bool(false)
            ))?;
            let mut taken = fresh.raw;
            std::mem::forget(fresh);
            call!(MatHeaderReplace(self.raw, &mut taken))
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Two local rows (global 4 and 5) of a matrix whose diagonal block is columns 4..6: row 0
    /// stores columns 1, 4, 5, 9 and row 1 columns 5, 7 (1, 9, 7 in the off-diagonal block, stored
    /// there as 7 | 1, 9 with the block's own order, compressed column numbers not sorted by the
    /// global ones).
    fn pattern() -> LocalPattern {
        LocalPattern {
            row_start: 4,
            col_range: (4, 6),
            diag_ptr: vec![0, 2, 3],
            diag_cols: vec![0, 1, 1],
            off_ptr: vec![0, 2, 3],
            off_cols: vec![(1, 1), (9, 2), (7, 0)],
        }
    }

    #[test]
    fn only_proper_csr_blocks_fit() {
        /// Row pointers, columns, bound of the columns, whether they fit, what the case is.
        type Case<'a> = (&'a [Int], &'a [Int], Int, bool, &'a str);
        let cases: [Case; 10] = [
            (&[0, 2, 3], &[0, 4, 1], 5, true, "two rows"),
            (&[0, 0], &[], 5, true, "an empty row"),
            (&[0], &[], 0, true, "no rows"),
            (&[0, 2, 3], &[4, 0, 1], 5, false, "unsorted row"),
            (&[0, 2, 3], &[0, 0, 1], 5, false, "repeated column"),
            (&[0, 2, 3], &[0, 4, 5], 5, false, "column out of range"),
            (&[0, 5, 3], &[0, 1, 2], 5, false, "pointer past the end"),
            (&[0, 2, 2], &[0, 1, 2], 5, false, "last pointer short"),
            (&[1, 3], &[0, 1], 5, false, "not from 0"),
            (&[], &[], 5, false, "no row pointers"),
        ];
        for (ptr, cols, hi, fits, what) in cases {
            assert_eq!(csr_block_fits(ptr, cols, 0, hi), fits, "{what}");
        }
    }

    #[test]
    fn positions_index_the_diagonal_block_then_the_off_diagonal_block() {
        let p = pattern();
        assert_eq!((p.rows(), p.lens(), p.len()), (2, (3, 3), 6));
        assert_eq!(p.position(0, 4), Some(0));
        assert_eq!(p.position(0, 5), Some(1));
        assert_eq!(p.position(1, 5), Some(2));
        // Off-diagonal entries: 3 + their index in the block's value array.
        assert_eq!(p.position(0, 1), Some(4));
        assert_eq!(p.position(0, 9), Some(5));
        assert_eq!(p.position(1, 7), Some(3));
        // Not stored: in the diagonal range, outside it, in the other row.
        assert_eq!(p.position(1, 4), None);
        assert_eq!(p.position(0, 7), None);
        assert_eq!(p.position(1, 9), None);
        let row0: Vec<_> = p.row(0).collect();
        assert_eq!(row0, [(4, 0), (5, 1), (1, 4), (9, 5)]);
        let row1: Vec<_> = p.row(1).collect();
        assert_eq!(row1, [(5, 2), (7, 3)]);
        // Every position once.
        let mut all: Vec<usize> = row0.iter().chain(&row1).map(|e| e.1).collect();
        all.sort_unstable();
        assert_eq!(all, (0..6).collect::<Vec<_>>());
    }
}
