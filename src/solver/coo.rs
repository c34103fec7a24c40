//! Jacobian assembly through PETSc's coordinate (COO) interface.
//!
//! The first assembly records every entry the [`MatSink`] sees, `(row, column)` in call order
//! (entries with a negative index, Dirichlet rows and columns, are dropped), and compresses the list:
//! a counting sort by row and a marker per column give the distinct entries, row by row, and for
//! every recorded entry the slot of its distinct entry ([`compress`]). The distinct list goes to
//! `MatSetPreallocationCOO` (sorted by row and without repeats, PETSc's own sort of it is cheaper).
//! Every assembly then adds each value the sink sees to its slot, in sink order (the same sums, in
//! the same order, as `MatSetValues` with `ADD_VALUES` into a zeroed matrix), and hands the slot
//! values to `MatSetValuesCOO`, which replaces the old values. No per-entry column search, no
//! `MatZeroEntries`, no stash of off-process entries.
//!
//! The order and number of entries must then be the same in every assembly. Each assembly hashes the
//! index arguments of every sink call and counts the entries; when the hash or the count differ from
//! the recorded pattern on any rank, the pattern is recorded again and the matrices are preallocated
//! anew (this costs one extra evaluation of the Jacobian, only when the pattern changed).
//!
//! The fixed-stress Schur preconditioning matrix of the "p" split is filled in the same pass: its
//! entries are the distinct Jacobian entries whose row and column are both pressures (matrix or
//! fracture), so the pattern stores their slots, and its own extra diagonal follows them.

use super::JacobianInput;
use crate::petsc::{self, CooLayout, Mat};
use crate::system::MatSink;
use mpi::collective::SystemOperation;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

pub(crate) const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

#[inline]
fn mix(h: u64, w: u64) -> u64 {
    (h ^ w).wrapping_mul(FNV_PRIME)
}

/// Calls `f(row, its values)` for every non-negative row of a sink call (`vals` row-major).
#[inline]
pub(crate) fn for_each_row(
    rows: &[i32],
    cols: &[i32],
    vals: &[f64],
    mut f: impl FnMut(i32, &[f64]),
) {
    let n = cols.len();
    for (a, &r) in rows.iter().enumerate() {
        if r >= 0 {
            f(r, &vals[a * n..(a + 1) * n]);
        }
    }
}

/// `h` updated with the index arguments of one sink call: FNV-1a steps over their lengths and
/// over a sum of one word per pair of indices, each word scrambled (a multiply-xorshift) with its
/// place in the call, rows then columns. The words do not depend on each other, so a call costs
/// two dependent multiplications instead of one per word (a chain that took about 0.05 s per
/// evaluation at a million cells); the scramble makes the sum tell apart another order of the
/// same indices, which a check of the same calls needs (it guards against accident, not against
/// an adversary).
#[inline]
pub(crate) fn hash_call(h: u64, rows: &[i32], cols: &[i32]) -> u64 {
    #[inline]
    fn word(w: u64, place: u64) -> u64 {
        let z = w.wrapping_add(place.wrapping_mul(0x9e37_79b9_7f4a_7c15));
        let z = (z ^ (z >> 31)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z ^ (z >> 29)
    }
    let mut sum = 0u64;
    let mut place = 0u64;
    for part in [rows, cols] {
        let mut words = part.chunks_exact(2);
        for w in &mut words {
            place += 1;
            sum = sum.wrapping_add(word(
                (w[0] as u32 as u64) | ((w[1] as u32 as u64) << 32),
                place,
            ));
        }
        if let [r] = words.remainder() {
            place += 1;
            sum = sum.wrapping_add(word(*r as u32 as u64 | (1 << 63), place));
        }
    }
    mix(mix(h, ((rows.len() as u64) << 32) | cols.len() as u64), sum)
}

enum Mode<'a> {
    /// Record `(row, column)` and the value of every entry kept.
    Record {
        rows: &'a mut Vec<i32>,
        cols: &'a mut Vec<i32>,
        vals: &'a mut Vec<f64>,
    },
    /// Add entry `k` (in sink order) to `vals[slot[k]]`; entries past the end of `slot` (a changed
    /// pattern, detected by the count) are dropped.
    Values {
        slot: &'a [u32],
        vals: &'a mut [f64],
    },
}

/// A [`MatSink`] that records the pattern or adds values into slots, hashing the index arguments of
/// every call and counting the entries kept.
pub struct CooSink<'a> {
    mode: Mode<'a>,
    hash: u64,
    count: usize,
}

impl<'a> CooSink<'a> {
    /// A sink that records the pattern and the values (the three vectors are cleared).
    pub fn recording(
        rows: &'a mut Vec<i32>,
        cols: &'a mut Vec<i32>,
        vals: &'a mut Vec<f64>,
    ) -> CooSink<'a> {
        rows.clear();
        cols.clear();
        vals.clear();
        CooSink {
            mode: Mode::Record { rows, cols, vals },
            hash: FNV_OFFSET,
            count: 0,
        }
    }

    /// A sink that adds the values of entry `k` into `vals[slot[k]]` (`vals` is zeroed first).
    pub fn values(slot: &'a [u32], vals: &'a mut [f64]) -> CooSink<'a> {
        vals.iter_mut().for_each(|v| *v = 0.0);
        CooSink {
            mode: Mode::Values { slot, vals },
            hash: FNV_OFFSET,
            count: 0,
        }
    }

    /// The hash of the index arguments of every call so far, and the number of entries kept.
    pub fn signature(&self) -> (u64, usize) {
        (self.hash, self.count)
    }
}

impl MatSink for CooSink<'_> {
    fn add(&mut self, rows: &[i32], cols: &[i32], vals: &[f64]) {
        debug_assert_eq!(rows.len() * cols.len(), vals.len());
        self.hash = hash_call(self.hash, rows, cols);
        let (mode, count) = (&mut self.mode, &mut self.count);
        for_each_row(rows, cols, vals, |r, row| {
            let kept = cols.iter().zip(row).filter(|e| *e.0 >= 0);
            match mode {
                Mode::Record {
                    rows,
                    cols: cs,
                    vals,
                } => {
                    for (&c, &v) in kept {
                        rows.push(r);
                        cs.push(c);
                        vals.push(v);
                        *count += 1;
                    }
                }
                Mode::Values { slot, vals } => {
                    for (_, &v) in kept {
                        if let Some(&s) = slot.get(*count) {
                            vals[s as usize] += v;
                        }
                        *count += 1;
                    }
                }
            }
        });
    }
}

/// The distinct entries of a recorded list `(rows[k], cols[k])`, sorted by row (this rank's rows
/// `lo..hi` first, then the other rows in increasing order), within a row in the order in which
/// their columns first appear, and the slot (index into the distinct list) of every recorded entry.
pub fn compress(rows: &[i32], cols: &[i32], lo: i32, hi: i32) -> (Vec<u32>, Vec<i32>, Vec<i32>) {
    assert_eq!(rows.len(), cols.len());
    let nloc = (hi - lo) as usize;
    let mut others: Vec<i32> = rows
        .iter()
        .copied()
        .filter(|&r| r < lo || r >= hi)
        .collect();
    others.sort_unstable();
    others.dedup();
    let row_index = |r: i32| -> usize {
        if r >= lo && r < hi {
            (r - lo) as usize
        } else {
            nloc + others.binary_search(&r).expect("row listed")
        }
    };
    let nrows = nloc + others.len();
    // Counting sort by row: start[i]..start[i + 1] is row i's range in `bucket`.
    let mut start = vec![0usize; nrows + 1];
    for &r in rows {
        start[row_index(r) + 1] += 1;
    }
    for i in 0..nrows {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut bucket = vec![(0i32, 0u32); rows.len()];
    for (k, (&r, &c)) in rows.iter().zip(cols).enumerate() {
        let i = row_index(r);
        bucket[fill[i]] = (c, k as u32);
        fill[i] += 1;
    }
    drop(fill);
    // Distinct columns of each row in order of first appearance (PETSc sorts each row itself):
    // `seen[c]` is the last row that had column c, `at[c]` its slot there.
    let ncols = cols.iter().map(|&c| c as usize + 1).max().unwrap_or(0);
    let (mut seen, mut at) = (vec![u32::MAX; ncols], vec![0u32; ncols]);
    let mut slot = vec![0u32; rows.len()];
    let (mut urows, mut ucols) = (Vec::new(), Vec::new());
    for i in 0..nrows {
        let row = if i < nloc {
            lo + i as i32
        } else {
            others[i - nloc]
        };
        for &(c, k) in &bucket[start[i]..start[i + 1]] {
            let cu = c as usize;
            if seen[cu] != i as u32 {
                seen[cu] = i as u32;
                at[cu] = ucols.len() as u32;
                urows.push(row);
                ucols.push(c);
            }
            slot[k as usize] = at[cu];
        }
    }
    (slot, urows, ucols)
}

/// The fixed-stress entries among distinct entries grouped by row: the positions `k` whose row and
/// column both map to the "p" split (`p_split(g) >= 0`), with their "p"-split indices.
pub fn fixed_stress_entries(
    rows: &[i32],
    cols: &[i32],
    p_split: impl Fn(i32) -> i32,
) -> (Vec<u32>, Vec<i32>, Vec<i32>) {
    let (mut src, mut fr, mut fc) = (Vec::new(), Vec::new(), Vec::new());
    let mut row = (i32::MIN, -1);
    for (k, (&r, &c)) in rows.iter().zip(cols).enumerate() {
        if r != row.0 {
            row = (r, p_split(r));
        }
        if row.1 < 0 {
            continue;
        }
        let b = p_split(c);
        if b >= 0 {
            src.push(k as u32);
            fr.push(row.1);
            fc.push(b);
        }
    }
    (src, fr, fc)
}

/// What one recorded assembly saw: hash and count of its entries, the slot of each entry, the
/// number of distinct entries, and which of them (slots) go to the fixed-stress matrix.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CooPattern {
    pub hash: u64,
    pub slot: Vec<u32>,
    pub distinct: usize,
    pub fs_source: Vec<u32>,
}

/// COO assembly state of the Jacobian (and of the fixed-stress matrix) of one run.
#[derive(Default)]
pub struct CooAssembly {
    pattern: Option<CooPattern>,
    /// The COO layouts of the Jacobian and of the fixed-stress matrix.
    layouts: Option<(CooLayout, Option<CooLayout>)>,
    vals: Vec<f64>,
    fs_vals: Vec<f64>,
    /// Record the pattern anew at every assembly (`-fp_assembly_coo_rebuild`: tests the fallback).
    pub rebuild_always: bool,
    /// Number of times the pattern was recorded.
    pub recordings: usize,
}

/// The matrix types whose COO assembly is native in PETSc 3.18 (others take the `MatSetValues` path).
pub fn coo_supported(type_name: &str) -> bool {
    matches!(type_name, "seqaij" | "mpiaij")
}

impl CooAssembly {
    pub fn new(rebuild_always: bool) -> CooAssembly {
        CooAssembly {
            rebuild_always,
            ..Default::default()
        }
    }

    /// Assembles `input` into `jac` and, with `fs = Some((matrix, rows, values))`, the
    /// fixed-stress matrix: the pressure block of the Jacobian plus `values[k]` on the diagonal at
    /// "p"-split row `rows[k]`. Collective over `world`.
    pub fn assemble(
        &mut self,
        input: &JacobianInput,
        jac: &mut Mat,
        mut fs: Option<(&mut Mat, &[i32], &[f64])>,
        world: &SimpleCommunicator,
    ) -> petsc::Result<()> {
        let system = input.system;
        let mut same = false;
        if let (Some(p), false) = (&self.pattern, self.rebuild_always) {
            let mut sink = CooSink::values(&p.slot, &mut self.vals);
            input.evaluate(&mut sink);
            same = sink.signature() == (p.hash, p.slot.len());
        }
        // Collective decision: every rank preallocates anew when any rank's pattern changed.
        let mut all_same = same as i32;
        world.all_reduce_into(&(same as i32), &mut all_same, SystemOperation::min());
        if all_same == 0 {
            let (mut rows, mut cols, mut raw) = (Vec::new(), Vec::new(), Vec::new());
            if let Some(p) = &self.pattern {
                rows.reserve(p.slot.len());
                cols.reserve(p.slot.len());
                raw.reserve(p.slot.len());
            }
            let mut sink = CooSink::recording(&mut rows, &mut cols, &mut raw);
            input.evaluate(&mut sink);
            let (hash, _) = sink.signature();
            let (lo, hi) = system.range;
            let (slot, mut urows, mut ucols) = compress(&rows, &cols, lo as i32, hi as i32);
            drop((rows, cols));
            let (mut fs_source, mut fs_layout) = (Vec::new(), None);
            if let Some((sp, fs_rows, _)) = fs.as_mut() {
                let (src, mut fr, mut fc) =
                    fixed_stress_entries(&urows, &ucols, |g| system.dofs.p_split_of_global(g));
                fr.extend_from_slice(fs_rows);
                fc.extend_from_slice(fs_rows);
                fs_layout = Some(sp.set_preallocation_coo(&mut fr, &mut fc)?);
                fs_source = src;
            }
            let distinct = urows.len();
            let jac_layout = jac.set_preallocation_coo(&mut urows, &mut ucols)?;
            self.layouts = Some((jac_layout, fs_layout));
            drop((urows, ucols));
            // The recorded values summed into their slots in sink order, as a values pass would.
            self.vals = vec![0.0; distinct];
            for (&s, &v) in slot.iter().zip(&raw) {
                self.vals[s as usize] += v;
            }
            drop(raw);
            self.pattern = Some(CooPattern {
                hash,
                slot,
                distinct,
                fs_source,
            });
            self.recordings += 1;
        }
        let (Some(p), Some((jl, fl))) = (&self.pattern, &self.layouts) else {
            unreachable!("a COO pattern is recorded above");
        };
        jac.set_values_coo(jl, &self.vals)?;
        if let (Some((sp, _, diag)), Some(fl)) = (fs, fl) {
            self.fs_vals.clear();
            self.fs_vals
                .extend(p.fs_source.iter().map(|&k| self.vals[k as usize]));
            self.fs_vals.extend_from_slice(diag);
            sp.set_values_coo(fl, &self.fs_vals)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::system::DenseSink;

    /// The hash of a call tells apart calls with other indices, another order, another split
    /// between rows and columns, an odd last index or a sign, and is the same for the same call.
    #[test]
    fn the_call_hash_tells_index_arguments_apart() {
        let h = |rows: &[i32], cols: &[i32]| hash_call(FNV_OFFSET, rows, cols);
        let base = h(&[4, 5, 6], &[1, 2]);
        assert_eq!(base, h(&[4, 5, 6], &[1, 2]));
        for other in [
            h(&[5, 4, 6], &[1, 2]),
            h(&[4, 5, 6], &[2, 1]),
            h(&[4, 5], &[6, 1, 2]),
            h(&[4, 5, 7], &[1, 2]),
            h(&[4, 5, 6], &[1, -2]),
            h(&[4, 5, 6], &[1, 2, 0]),
        ] {
            assert_ne!(base, other);
        }
        // Two calls are not one call with both calls' indices.
        let two = hash_call(h(&[4], &[1]), &[5], &[2]);
        assert_ne!(two, h(&[4, 5], &[1, 2]));
    }

    /// Three calls; with `dirichlet_col` one column of the second is dropped (index -1).
    fn feed(sink: &mut dyn MatSink, dirichlet_col: bool) {
        sink.add(&[0, 1], &[0, 1], &[1.0, 2.0, 3.0, 4.0]);
        let c = if dirichlet_col { -1 } else { 2 };
        sink.add(&[-1, 2], &[1, c], &[9.0, 9.0, 5.0, 6.0]);
        sink.add(&[2, 1], &[2, 1], &[7.0, 0.5, 0.25, 8.0]);
    }

    fn record(dirichlet_col: bool) -> (Vec<i32>, Vec<i32>, (u64, usize)) {
        let (mut r, mut c, mut v) = (Vec::new(), Vec::new(), Vec::new());
        let mut s = CooSink::recording(&mut r, &mut c, &mut v);
        feed(&mut s, dirichlet_col);
        let sig = s.signature();
        assert_eq!(v.len(), r.len());
        (r, c, sig)
    }

    #[test]
    fn slots_sum_the_recorded_entries_like_a_dense_matrix() {
        let (r, c, sig) = record(true);
        assert_eq!(r, [0, 0, 1, 1, 2, 2, 2, 1, 1]);
        assert_eq!(c, [0, 1, 0, 1, 1, 2, 1, 2, 1]);
        assert_eq!(sig.1, 9);
        // Rank owns rows 1..3: its rows first, then row 0.
        let (slot, ur, uc) = compress(&r, &c, 1, 3);
        assert_eq!(ur, [1, 1, 1, 2, 2, 0, 0]);
        assert_eq!(uc, [0, 1, 2, 1, 2, 0, 1]);
        assert_eq!(slot, [5, 6, 0, 1, 3, 4, 3, 2, 1]);
        let mut vals = vec![0.0; ur.len()];
        let mut s = CooSink::values(&slot, &mut vals);
        feed(&mut s, true);
        assert_eq!(s.signature(), sig);
        let mut d = DenseSink::new_matrix(3);
        feed(&mut d, true);
        let mut coo = vec![0.0; 9];
        for k in 0..vals.len() {
            coo[ur[k] as usize * 3 + uc[k] as usize] += vals[k];
        }
        assert_eq!(coo, d.data);
    }

    #[test]
    fn a_changed_pattern_is_detected_even_at_the_same_length() {
        let (r, c, sig) = record(true);
        let (slot, ur, _) = compress(&r, &c, 0, 3);
        let mut vals = vec![0.0; ur.len()];
        // Another Dirichlet column: one more entry (dropped, not written out of bounds).
        let mut s = CooSink::values(&slot, &mut vals);
        feed(&mut s, false);
        assert_ne!(s.signature(), sig);
        assert_eq!(s.signature().1, sig.1 + 1);
        // Same number of entries, other columns.
        let mut s = CooSink::values(&slot, &mut vals);
        s.add(&[0, 1], &[1, 0], &[1.0, 2.0, 3.0, 4.0]);
        s.add(&[-1, 2], &[1, -1], &[9.0, 9.0, 5.0, 6.0]);
        s.add(&[2, 1], &[2, 1], &[7.0, 0.5, 0.25, 8.0]);
        assert_eq!(s.signature().1, sig.1);
        assert_ne!(s.signature().0, sig.0);
        // The same calls in another order.
        let mut s = CooSink::values(&slot, &mut vals);
        s.add(&[2, 1], &[2, 1], &[7.0, 0.5, 0.25, 8.0]);
        s.add(&[0, 1], &[0, 1], &[1.0, 2.0, 3.0, 4.0]);
        s.add(&[-1, 2], &[1, -1], &[9.0, 9.0, 5.0, 6.0]);
        assert_ne!(s.signature().0, sig.0);
    }

    #[test]
    fn fixed_stress_entries_keep_pressure_pairs_in_order() {
        // Global DOFs 0..4 are u, 4.. are pressures (split index g - 4).
        let ps = |g: i32| if g >= 4 { g - 4 } else { -1 };
        let rows = [0, 1, 4, 4, 4, 5, 5];
        let cols = [4, 1, 0, 4, 5, 4, 5];
        let (src, r, c) = fixed_stress_entries(&rows, &cols, ps);
        assert_eq!(src, [3, 4, 5, 6]);
        assert_eq!(r, [0, 0, 1, 1]);
        assert_eq!(c, [0, 1, 0, 1]);
    }
}
