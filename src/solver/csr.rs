//! The pattern of a Jacobian built from its own sink calls, with the position of every entry: what lets the first direct assembly ([`super::direct`]) create the matrix on its
//! own arrays ([`Mat::replace_storage`](crate::petsc::Mat::replace_storage)) and add its values
//! straight into them, instead of going through `MatSetValues` and searching the positions at the
//! next assembly.
//!
//! Two evaluations make it, with no record of the sink calls (fresh memory is slow to touch on
//! this machine, about 1 GB/s, and a record of 56 M entries took longer than an evaluation):
//! the first counts the entries of every owned row; the rows of other ranks go to their owner
//! (one all-to-all of counts, one of the rows). The second puts each column at its row's next
//! free place (a counting sort by row) and lists the places in sink order. Each row's distinct
//! columns are then kept (a marker per column), sorted and split into the diagonal and
//! off-diagonal block, every placed entry becomes its position, and the list of places becomes the
//! list of positions in sink order, which is the order [`super::direct`] adds values in.

use super::coo::{for_each_row, hash_call, FNV_OFFSET};
use super::direct::Remote;
use super::JacobianInput;
use crate::dof::DofMap;
use crate::petsc::SplitCsr;
use crate::system::MatSink;
use mpi::collective::SystemOperation;
use mpi::datatype::{Partition, PartitionMut};
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

/// Marks a position in the off-diagonal block while the diagonal block's length is not known.
const OFF: u32 = 1 << 31;

/// Pass 1: counts the kept (non-negative column) entries of every owned row, keeps the rows of
/// other ranks whole.
struct CountSink<'a> {
    lo: i32,
    hi: i32,
    /// Entries of local row `i` at `count[i + 1]`.
    count: &'a mut [u32],
    remote: &'a mut Remote,
}

impl MatSink for CountSink<'_> {
    fn add(&mut self, rows: &[i32], cols: &[i32], vals: &[f64]) {
        let kept = cols.iter().filter(|&&c| c >= 0).count() as u32;
        let (lo, hi) = (self.lo, self.hi);
        for_each_row(rows, cols, vals, |r, row| {
            if r >= lo && r < hi {
                self.count[(r - lo) as usize + 1] += kept;
            } else {
                self.remote.push(r, cols, row);
            }
        });
    }
}

/// Pass 2: puts every kept column of an owned row at the row's next free place in `entry` and
/// lists those places in sink order; hashes the index arguments of every call.
struct FillSink<'a> {
    lo: i32,
    hi: i32,
    hash: u64,
    /// Next free place of each row, and the end of its places.
    cursor: &'a mut [u32],
    end: &'a [u32],
    entry: &'a mut [i32],
    place: &'a mut Vec<u32>,
    /// A row got more entries than the first evaluation counted (those are dropped).
    overflow: bool,
}

impl MatSink for FillSink<'_> {
    fn add(&mut self, rows: &[i32], cols: &[i32], vals: &[f64]) {
        self.hash = hash_call(self.hash, rows, cols);
        let (lo, hi) = (self.lo, self.hi);
        for_each_row(rows, cols, vals, |r, _| {
            if r < lo || r >= hi {
                return;
            }
            let i = (r - lo) as usize;
            let (c, end) = (&mut self.cursor[i], self.end[i]);
            for &col in cols.iter().filter(|&&col| col >= 0) {
                if *c == end {
                    self.overflow = true;
                    return;
                }
                self.entry[*c as usize] = col;
                self.place.push(*c);
                *c += 1;
            }
        });
    }
}

/// The pattern of this rank's Jacobian rows; the position of every owned entry in sink order
/// (diagonal-block index, or diagonal-block length plus off-diagonal-block index, as
/// [`crate::petsc::LocalPattern`] numbers them); the hash of the sink calls.
pub struct Recorded {
    pub csr: SplitCsr,
    pub slot: Vec<u32>,
    pub hash: u64,
}

/// Sends each rank the pattern of the rows in `remote` that it owns (`firsts[k]` is rank k's
/// first row, one more entry at the end) and returns what this rank received: row, count,
/// columns, row after row. Collective over `world`.
fn exchange(world: &SimpleCommunicator, firsts: &[usize], remote: &Remote) -> Vec<i32> {
    let size = world.size() as usize;
    if size == 1 {
        return Vec::new();
    }
    let mut send: Vec<Vec<i32>> = vec![Vec::new(); size];
    remote.for_each_row(|r, cols| {
        let owner = firsts
            .partition_point(|&f| f <= r as usize)
            .saturating_sub(1)
            .min(size - 1);
        let buf = &mut send[owner];
        buf.push(r);
        let at = buf.len();
        buf.push(0);
        buf.extend(cols);
        buf[at] = (buf.len() - at - 1) as i32;
    });
    let counts: Vec<i32> = send.iter().map(|b| b.len() as i32).collect();
    let mut rcounts = vec![0i32; size];
    world.all_to_all_into(&counts[..], &mut rcounts[..]);
    let displs = |c: &[i32]| -> Vec<i32> {
        c.iter()
            .scan(0, |acc, &n| {
                let d = *acc;
                *acc += n;
                Some(d)
            })
            .collect()
    };
    let (sd, rd) = (displs(&counts), displs(&rcounts));
    let flat: Vec<i32> = send.concat();
    let mut received = vec![0i32; rcounts.iter().map(|&n| n as usize).sum()];
    let out = Partition::new(&flat[..], &counts[..], &sd[..]);
    let mut inp = PartitionMut::new(&mut received[..], &rcounts[..], &rd[..]);
    world.all_to_all_varcount_into(&out, &mut inp);
    received
}

/// Whether `flag` holds on any rank (collective over `world`).
fn any_rank(world: &SimpleCommunicator, flag: bool) -> bool {
    let mut any = 0i32;
    world.all_reduce_into(&(flag as i32), &mut any, SystemOperation::max());
    any > 0
}

/// Calls `f(local row, columns)` for every row in `rows` (row, count, columns; rows global, `lo`
/// subtracted).
fn for_each_flat_row(rows: &[i32], lo: i32, mut f: impl FnMut(usize, &[i32])) {
    let mut k = 0;
    while k + 1 < rows.len() {
        let (r, n) = (rows[k], rows[k + 1] as usize);
        f((r - lo) as usize, &rows[k + 2..k + 2 + n]);
        k += 2 + n;
    }
}

/// Builds the pattern of this rank's rows (`range`, square: the diagonal block's columns are the
/// same range; `firsts` every rank's first row, `ncols` the global size) from two evaluations of
/// `input` (count, then place), and the positions of its entries. The rows of other ranks are left
/// in `remote`. An error on every rank when one has more entries than 32-bit positions reach, or
/// when the two evaluations made other calls. Collective over `world`.
pub fn record(
    input: &JacobianInput,
    range: (usize, usize),
    firsts: &[usize],
    ncols: usize,
    remote: &mut Remote,
    world: &SimpleCommunicator,
) -> Result<Recorded, String> {
    let (lo, hi) = range;
    let n = hi - lo;
    remote.clear();
    // Entries per row (the other ranks' rows they send included), then where each row starts.
    let mut start = vec![0u32; n + 1];
    input.evaluate(&mut CountSink {
        lo: lo as i32,
        hi: hi as i32,
        count: &mut start,
        remote,
    });
    let received = exchange(world, firsts, remote);
    for_each_flat_row(&received, lo as i32, |r, cs| {
        start[r + 1] += cs.len() as u32
    });
    let mut total = 0u64;
    for i in 0..n {
        total += start[i + 1] as u64;
        start[i + 1] = total.min(u32::MAX as u64) as u32;
    }
    if any_rank(world, total >= OFF as u64) {
        return Err(format!(
            "{total} Jacobian entries on this rank: more than 32-bit positions reach (2^31); \
             run on more ranks"
        ));
    }
    let mut cursor = start[..n].to_vec();
    let mut entry = vec![0i32; total as usize];
    for_each_flat_row(&received, lo as i32, |r, cs| {
        let c = &mut cursor[r];
        entry[*c as usize..*c as usize + cs.len()].copy_from_slice(cs);
        *c += cs.len() as u32;
    });
    drop(received);
    let mut slot = Vec::with_capacity(total as usize);
    let mut fill = FillSink {
        lo: lo as i32,
        hi: hi as i32,
        hash: FNV_OFFSET,
        cursor: &mut cursor,
        end: &start[1..],
        entry: &mut entry,
        place: &mut slot,
        overflow: false,
    };
    input.evaluate(&mut fill);
    let (hash, overflow) = (fill.hash, fill.overflow);
    // Every row filled exactly: the second evaluation made the calls the first one counted.
    let short = cursor.iter().zip(&start[1..]).any(|(c, e)| c != e);
    drop(cursor);
    if any_rank(world, overflow || short) {
        return Err(
            "the Jacobian's sink calls changed between two evaluations of one state \
                    (a kernel whose calls are not deterministic)"
                .to_string(),
        );
    }
    let csr = split_rows(&mut entry, &start, range, ncols, world.size() > 1);
    to_positions(&mut slot, &entry, csr.diag_cols.len() as u32);
    Ok(Recorded { csr, slot, hash })
}

/// The pattern of the rows whose entries (columns) are `entry[start[i]..start[i + 1]]`, rows
/// `range` (the diagonal block's columns too), columns below `ncols`: each row's distinct columns,
/// sorted and split into the two blocks; each entry becomes its position in its block (an
/// off-diagonal one marked with [`OFF`]). `off` says whether there may be off-diagonal columns
/// (room is reserved for them).
fn split_rows(
    entry: &mut [i32],
    start: &[u32],
    range: (usize, usize),
    ncols: usize,
    off: bool,
) -> SplitCsr {
    let n = start.len() - 1;
    let total = entry.len();
    // As many columns as entries at most: capacity that is never written costs no memory, and
    // growing a vector of this size would copy it into fresh memory again and again.
    let mut csr = SplitCsr {
        diag_ptr: Vec::with_capacity(n + 1),
        diag_cols: Vec::with_capacity(total),
        off_ptr: Vec::with_capacity(n + 1),
        off_cols: Vec::with_capacity(if off { total } else { 0 }),
    };
    csr.diag_ptr.push(0);
    csr.off_ptr.push(0);
    // The last row that kept each column, and the column's position in that row.
    let mut seen_in = vec![u32::MAX; ncols];
    let mut position = vec![0u32; ncols];
    let mut distinct = Vec::new();
    let (lo, hi) = (range.0 as i32, range.1 as i32);
    for i in 0..n {
        let row = &mut entry[start[i] as usize..start[i + 1] as usize];
        distinct.clear();
        for &c in row.iter() {
            let s = &mut seen_in[c as usize];
            if *s != i as u32 {
                *s = i as u32;
                distinct.push(c);
            }
        }
        distinct.sort_unstable();
        for &c in &distinct {
            position[c as usize] = if c >= lo && c < hi {
                csr.diag_cols.push(c - lo);
                (csr.diag_cols.len() - 1) as u32
            } else {
                csr.off_cols.push(c);
                OFF | (csr.off_cols.len() - 1) as u32
            };
        }
        csr.diag_ptr.push(csr.diag_cols.len() as i32);
        csr.off_ptr.push(csr.off_cols.len() as i32);
        for e in row.iter_mut() {
            *e = position[*e as usize] as i32;
        }
    }
    csr.diag_cols.shrink_to_fit();
    csr.off_cols.shrink_to_fit();
    csr
}

/// Each place in `slot` (an index into `entry`, as [`split_rows`] left it) becomes the position of
/// its entry, off-diagonal ones after the `nd` of the diagonal block.
fn to_positions(slot: &mut [u32], entry: &[i32], nd: u32) {
    for s in slot.iter_mut() {
        let p = entry[*s as usize] as u32;
        *s = if p & OFF != 0 { nd + (p & !OFF) } else { p };
    }
}

/// The pattern of this rank's rows of the fixed-stress matrix (numbered like the "p" split, rows
/// `p_rows`): the pressure-pressure entries of the Jacobian pattern `jac` (this rank's rows from
/// global row `lo`) and the diagonal of every pressure row. An error when a "p"-split row is
/// outside `p_rows` or missing.
pub fn pressure_block(
    jac: &SplitCsr,
    lo: usize,
    dofs: &DofMap,
    p_rows: (usize, usize),
) -> Result<SplitCsr, String> {
    let (first, end) = (p_rows.0 as i32, p_rows.1 as i32);
    let n = p_rows.1 - p_rows.0;
    // Each "p"-split row's columns (sorted, no repeats) as (start, length) in `cols`.
    let mut order: Vec<Option<(usize, usize)>> = vec![None; n];
    let (mut cols, mut row) = (Vec::new(), Vec::new());
    for i in 0..jac.rows() {
        let pr = dofs.p_split_of_global((lo + i) as i32);
        if pr < 0 {
            continue;
        }
        if pr < first || pr >= end {
            return Err(format!(
                "pressure row {pr} of Jacobian row {} is not on this rank",
                lo + i
            ));
        }
        let d = &jac.diag_cols[jac.diag_ptr[i] as usize..jac.diag_ptr[i + 1] as usize];
        let o = &jac.off_cols[jac.off_ptr[i] as usize..jac.off_ptr[i + 1] as usize];
        row.clear();
        row.push(pr);
        row.extend(
            d.iter()
                .map(|&c| c + lo as i32)
                .chain(o.iter().copied())
                .map(|c| dofs.p_split_of_global(c))
                .filter(|&pc| pc >= 0),
        );
        row.sort_unstable();
        row.dedup();
        if order[(pr - first) as usize]
            .replace((cols.len(), row.len()))
            .is_some()
        {
            return Err(format!("pressure row {pr} twice"));
        }
        cols.extend_from_slice(&row);
    }
    let mut out = SplitCsr {
        diag_ptr: vec![0],
        off_ptr: vec![0],
        ..SplitCsr::default()
    };
    for (r, o) in order.iter().enumerate() {
        let (s, m) =
            o.ok_or_else(|| format!("no Jacobian row for pressure row {}", r as i32 + first))?;
        for &c in &cols[s..s + m] {
            if c >= first && c < end {
                out.diag_cols.push(c - first);
            } else {
                out.off_cols.push(c);
            }
        }
        out.diag_ptr.push(out.diag_cols.len() as i32);
        out.off_ptr.push(out.off_cols.len() as i32);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows 2 and 3 of a 6-column matrix (diagonal block: columns 2 and 3), entries with repeats
    /// in both blocks, placed row by row; the sink visited them in another order.
    #[test]
    fn rows_are_split_sorted_without_repeats_and_every_entry_finds_its_position() {
        let mut entry = vec![3, 0, 3, 5, 2, 2, 2, 4];
        let start = [0u32, 5, 8];
        let csr = split_rows(&mut entry, &start, (2, 4), 6, true);
        assert_eq!(csr.diag_ptr, [0, 2, 3]);
        assert_eq!(csr.diag_cols, [0, 1, 0]);
        assert_eq!(csr.off_ptr, [0, 2, 3]);
        assert_eq!(csr.off_cols, [0, 5, 4]);
        assert_eq!(csr.lens(), (3, 3));
        // Sink order: row 3's entries first, then row 2's backwards.
        let mut slot = vec![5, 6, 7, 4, 3, 2, 1, 0];
        to_positions(&mut slot, &entry, 3);
        // (3,2) -> 2 twice, (3,4) -> 3 + 2; (2,2) -> 0, (2,5) -> 3 + 1, (2,3) -> 1, (2,0) -> 3,
        // (2,3) -> 1.
        assert_eq!(slot, [2, 2, 5, 0, 4, 1, 3, 1]);
    }

    /// Rows 0 and 1 of 3 owned (row 2 and up elsewhere): the count pass counts kept columns per
    /// row and keeps the other row whole; the fill pass places columns and lists the places in
    /// sink order, and drops (and flags) entries beyond what was counted instead of panicking.
    #[test]
    fn the_two_passes_count_then_place_and_catch_calls_that_changed() {
        let calls = |sink: &mut dyn MatSink| {
            sink.add(&[0, 2], &[1, -1, 0], &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
            sink.add(&[-1, 1], &[1], &[7.0, 8.0]);
        };
        let mut count = vec![0u32; 3];
        let mut remote = Remote::default();
        calls(&mut CountSink {
            lo: 0,
            hi: 2,
            count: &mut count,
            remote: &mut remote,
        });
        assert_eq!(count, [0, 2, 1]);
        let mut kept = Vec::new();
        remote.for_each_row(|r, cols| kept.push((r, cols.collect::<Vec<_>>())));
        assert_eq!(kept, [(2, vec![1, 0])]);
        let (mut cursor, end) = (vec![0u32, 2], [2u32, 3]);
        let (mut entry, mut place) = (vec![-9; 3], Vec::new());
        let mut fill = FillSink {
            lo: 0,
            hi: 2,
            hash: FNV_OFFSET,
            cursor: &mut cursor,
            end: &end,
            entry: &mut entry,
            place: &mut place,
            overflow: false,
        };
        calls(&mut fill);
        assert!(!fill.overflow);
        // One call more than counted: flagged, nothing written past the row.
        fill.add(&[1], &[0], &[9.0]);
        assert!(fill.overflow);
        assert_eq!(entry, [1, 0, 1]);
        assert_eq!(place, [0, 1, 2]);
        assert_eq!(cursor, [2, 3]);
    }

    #[test]
    fn one_rank_rows_have_no_off_diagonal_block() {
        let mut entry = vec![1, 0, 1, 0, 0];
        let csr = split_rows(&mut entry, &[0, 3, 5], (0, 2), 2, false);
        assert_eq!(
            (csr.diag_ptr, csr.diag_cols),
            (vec![0, 2, 3], vec![0, 1, 0])
        );
        assert_eq!((csr.off_ptr, csr.off_cols), (vec![0, 0, 0], vec![]));
        assert_eq!(entry, [1, 0, 1, 2, 2]);
    }
}
