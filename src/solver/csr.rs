//! The pattern of a Jacobian built from its own sink calls, with the position of every entry: what lets the first direct assembly ([`super::direct`]) create the matrix on its
//! own arrays ([`Mat::replace_storage`](crate::petsc::Mat::replace_storage)) and add its values
//! straight into them, instead of going through `MatSetValues` and searching the positions at the
//! next assembly.
//!
//! Two evaluations make it, with no record of the sink calls (fresh memory is slow to touch on
//! this machine, about 1 GB/s, and a record of 56 M entries took longer than an evaluation);
//! their sinks read no values ([`MatSink::wants_values`]), so the kernels skip computing the
//! element stiffness:
//! the first counts the entries of every owned row; the rows of other ranks go to their owner
//! (one all-to-all of counts, one of the rows). The second puts each column at its row's next
//! free place (a counting sort by row) and lists the places in sink order. Each row's distinct
//! columns are then kept (a marker per column), sorted and split into the diagonal and
//! off-diagonal block, every placed entry becomes its position, and the list of places becomes the
//! list of positions in sink order, which is the order [`super::direct`] adds values in.
//!
//! A row that every call has right after the row before it, and only so (a node's y displacement
//! row after its x row), is that row's twin: the first evaluation flags the rows a call has
//! without such a neighbour, the second only lists a twin's places, and the twin gets the row
//! before's columns and its entries their positions shifted past that row's, instead of being
//! sorted out again (two thirds of the entries of a coupled scene are displacement rows). The
//! memory the entries were placed in becomes the values of the diagonal block: already touched,
//! it is cheaper than fresh pages.
//!
//! Columns pair the same way ([`for_each_unit`]): a call's column followed by the next one
//! (a node's x and y displacement columns), both inside or both outside this rank's, takes one
//! place, marked [`PAIR`], and one position, the second's being the next; the values pass reads
//! one position per pair. Together with the twin rows, a displacement block of an element call
//! takes a quarter of its entries' places (33 M places instead of 56 M at a million cells).
//!
//! The fixed-stress matrix of the "p" split gets the pressure block of the pattern, with the
//! pairs of positions its values are copied along ([`pressure_block`]).

use super::coo::{hash_call, FNV_OFFSET};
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

/// Marks a placed column that stands for itself and the next one (a column pair, [`for_each_unit`]).
const PAIR: u32 = 1 << 31;

/// Calls `f(j, pair)` for each unit of the kept (non-negative) columns of a sink call, in order:
/// column `cols[j]` alone, or with `pair` the two columns `cols[j]` and `cols[j + 1] =
/// cols[j] + 1`, both inside or both outside this rank's columns `lo..hi` (a node's x and y
/// displacements). Columns pair from the first on. In a row with both, the second's position is
/// the first's plus one (a row's columns are sorted in each block), so a pair takes one place in
/// the pattern passes and one position in the values pass: half the places and positions of the
/// displacement columns. Every sink that numbers entries by unit uses this one rule. Without
/// `pairs` (`-fp_assembly_no_pairs`) every column is a unit of its own.
#[inline]
pub(super) fn for_each_unit(
    cols: &[i32],
    (lo, hi): (i32, i32),
    pairs: bool,
    mut f: impl FnMut(usize, bool),
) {
    let n = cols.len();
    let mut j = 0;
    while j < n {
        let c = cols[j];
        if c < 0 {
            j += 1;
            continue;
        }
        let pair = pairs
            && j + 1 < n
            && c < i32::MAX
            && cols[j + 1] == c + 1
            && c + 1 != lo
            && c + 1 != hi;
        f(j, pair);
        j += 1 + pair as usize;
    }
}

/// The number of units ([`for_each_unit`]) of a sink call's columns.
#[inline]
pub(super) fn units(cols: &[i32], range: (i32, i32), pairs: bool) -> usize {
    let mut n = 0;
    for_each_unit(cols, range, pairs, |_, _| n += 1);
    n
}

/// A row that some call has without the row after it (`NOT_FOLLOWED`) or without the row before
/// it (`NOT_PRECEDED`), right beside it in the call's rows.
const NOT_FOLLOWED: u8 = 1;
const NOT_PRECEDED: u8 = 2;

/// Pass 1: counts the units ([`for_each_unit`]) of every owned row, keeps the rows of
/// other ranks whole, and flags the owned rows a call has without their neighbour row beside them
/// (what [`twin_rows`] needs).
struct CountSink<'a> {
    lo: i32,
    hi: i32,
    /// Units of local row `i` at `count[i + 1]`.
    count: &'a mut [u32],
    /// [`NOT_FOLLOWED`] and [`NOT_PRECEDED`] of local row `i`.
    alone: &'a mut [u8],
    remote: &'a mut Remote,
    /// Columns pair ([`for_each_unit`]).
    pairs: bool,
    /// Entries (columns, not units) of the owned rows, repeated ones too: at least as many as
    /// the rows' distinct columns.
    values: u64,
}

impl MatSink for CountSink<'_> {
    fn add(&mut self, rows: &[i32], cols: &[i32], vals: &[f64]) {
        let (lo, hi, n) = (self.lo, self.hi, cols.len());
        let kept = units(cols, (lo, hi), self.pairs) as u32;
        let entries = cols.iter().filter(|&&c| c >= 0).count() as u64;
        for (a, &r) in rows.iter().enumerate() {
            if r < 0 {
                continue;
            }
            if r < lo || r >= hi {
                self.remote.push(r, cols, &vals[a * n..(a + 1) * n]);
                continue;
            }
            let i = (r - lo) as usize;
            self.count[i + 1] += kept;
            self.values += entries;
            if rows.get(a + 1) != Some(&(r + 1)) {
                self.alone[i] |= NOT_FOLLOWED;
            }
            if a == 0 || rows[a - 1] != r - 1 {
                self.alone[i] |= NOT_PRECEDED;
            }
        }
    }
    fn wants_values(&self, _rows: &[i32]) -> bool {
        false
    }
}

/// Marks each row that is the twin of the row before: neither is ever without the other beside
/// it (`alone`; rows that got rows from other ranks are flagged both ways), the first right before
/// the second, so the twin's columns are those of the row before, call by call (a node's x and y
/// displacement rows, which every element call has side by side). Rows pair from the first on.
fn twin_rows(alone: &[u8]) -> Vec<bool> {
    let n = alone.len();
    let mut twin = vec![false; n];
    let mut i = 0;
    while i + 1 < n {
        if alone[i] & NOT_FOLLOWED == 0 && alone[i + 1] & NOT_PRECEDED == 0 {
            twin[i + 1] = true;
            i += 2;
        } else {
            i += 1;
        }
    }
    twin
}

/// Pass 2: puts every unit of an owned row ([`for_each_unit`]: its column, marked with [`PAIR`]
/// for a pair) at the row's next free place in `entry` and lists those places in sink order; a
/// twin row ([`twin_rows`]) only takes and lists its places ([`split_rows`] fills them from the
/// row before). Hashes the index arguments of every call.
struct FillSink<'a> {
    lo: i32,
    hi: i32,
    hash: u64,
    /// Next free place of each row, and the end of its places.
    cursor: &'a mut [u32],
    end: &'a [u32],
    entry: &'a mut [i32],
    place: &'a mut Vec<u32>,
    twin: &'a [bool],
    pairs: bool,
    /// A row got more entries than the first evaluation counted (those are dropped), or a twin
    /// came without its row before.
    overflow: bool,
}

impl<'a> FillSink<'a> {
    /// For owned rows `lo..hi`, rows placed from `cursor` up to `end`.
    fn new(
        (lo, hi): (i32, i32),
        (cursor, end): (&'a mut [u32], &'a [u32]),
        entry: &'a mut [i32],
        place: &'a mut Vec<u32>,
        (twin, pairs): (&'a [bool], bool),
    ) -> FillSink<'a> {
        FillSink {
            lo,
            hi,
            hash: FNV_OFFSET,
            cursor,
            end,
            entry,
            place,
            twin,
            pairs,
            overflow: false,
        }
    }
}

impl MatSink for FillSink<'_> {
    fn add(&mut self, rows: &[i32], cols: &[i32], _vals: &[f64]) {
        self.hash = hash_call(self.hash, rows, cols);
        let (lo, hi) = (self.lo, self.hi);
        for (a, &r) in rows.iter().enumerate() {
            if r < lo || r >= hi {
                continue;
            }
            let i = (r - lo) as usize;
            let twin = self.twin[i];
            if twin && (a == 0 || rows[a - 1] != r - 1) {
                self.overflow = true;
                return;
            }
            let (c, end) = (&mut self.cursor[i], self.end[i]);
            let (entry, place) = (&mut *self.entry, &mut *self.place);
            let mut full = false;
            for_each_unit(cols, (lo, hi), self.pairs, |j, pair| {
                if *c == end {
                    full = true;
                    return;
                }
                if !twin {
                    entry[*c as usize] = (cols[j] as u32 | if pair { PAIR } else { 0 }) as i32;
                }
                place.push(*c);
                *c += 1;
            });
            if full {
                self.overflow = true;
                return;
            }
        }
    }
    fn wants_values(&self, _rows: &[i32]) -> bool {
        false
    }
}

/// The pattern of this rank's Jacobian rows; the position of every owned entry in sink order
/// (diagonal-block index, or diagonal-block length plus off-diagonal-block index, as
/// [`crate::petsc::LocalPattern`] numbers them); the hash of the sink calls.
pub struct Recorded {
    pub csr: SplitCsr,
    pub slot: Vec<u32>,
    pub hash: u64,
    /// The memory the pattern was made in (touched, its contents of no use): room for the values
    /// of the diagonal block.
    pub spare: Vec<f64>,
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
/// in `remote`; columns pair when `pairs` says so ([`for_each_unit`]). An error on every rank when one has more entries than 32-bit positions reach, or
/// when the two evaluations made other calls. Collective over `world`.
pub fn record(
    input: &JacobianInput,
    range: (usize, usize),
    firsts: &[usize],
    ncols: usize,
    remote: &mut Remote,
    pairs: bool,
    world: &SimpleCommunicator,
) -> Result<Recorded, String> {
    let (lo, hi) = range;
    let n = hi - lo;
    remote.clear();
    // Entries per row (the other ranks' rows they send included), then where each row starts.
    let mut start = vec![0u32; n + 1];
    let mut alone = vec![0u8; n];
    let mut counter = CountSink {
        lo: lo as i32,
        hi: hi as i32,
        count: &mut start,
        alone: &mut alone,
        remote,
        pairs,
        values: 0,
    };
    input.evaluate(&mut counter);
    let mut values = counter.values;
    let received = exchange(world, firsts, remote);
    for_each_flat_row(&received, lo as i32, |r, cs| {
        start[r + 1] += cs.len() as u32;
        values += cs.len() as u64;
        alone[r] = NOT_FOLLOWED | NOT_PRECEDED;
    });
    let twin = twin_rows(&alone);
    drop(alone);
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
    // Entries in memory that the values of the diagonal block reuse. Its capacity is room for as
    // many values as the rows have entries (so it is never moved to grow): only the pages of the
    // entries are faulted in now, those of the values past them when their number is known;
    // capacity that is never touched costs no memory.
    let placed = (total as usize).div_ceil(2);
    let mut spare = vec![0.0f64; placed.max(values as usize)];
    crate::petsc::prefault_first(&mut spare, placed);
    let entry = &mut bytemuck::cast_slice_mut::<f64, i32>(&mut spare)[..total as usize];
    for_each_flat_row(&received, lo as i32, |r, cs| {
        let c = &mut cursor[r];
        entry[*c as usize..*c as usize + cs.len()].copy_from_slice(cs);
        *c += cs.len() as u32;
    });
    drop(received);
    let mut slot = Vec::with_capacity(total as usize);
    crate::petsc::prefault(&mut slot);
    let mut fill = FillSink::new(
        (lo as i32, hi as i32),
        (&mut cursor, &start[1..]),
        entry,
        &mut slot,
        (&twin, pairs),
    );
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
    let csr = split_rows(entry, &start, &twin, range, ncols, world.size() > 1);
    to_positions(&mut slot, entry, csr.diag_cols.len() as u32);
    // With column pairs there are fewer entries than values: the pages past them are faulted in
    // now, in one call, rather than one by one when the values are zeroed.
    if csr.diag_cols.len() > placed {
        crate::petsc::prefault_first(&mut spare, csr.diag_cols.len());
    }
    Ok(Recorded {
        csr,
        slot,
        hash,
        spare,
    })
}

/// The pattern of the rows whose entries (columns, a pair's first marked with [`PAIR`]) are
/// `entry[start[i]..start[i + 1]]`, rows `range` (the diagonal block's columns too), columns
/// below `ncols`: each row's distinct columns (a pair's two), sorted and split into the two
/// blocks; each entry becomes its (first) column's position in its block (an off-diagonal one
/// marked with [`OFF`]). A twin row (`twin`, its entries not filled: those of
/// the row before, in the same order) gets the columns of the row before, and its entries their
/// positions, shifted past that row's. `off` says whether there may be off-diagonal columns (room
/// is reserved for them).
fn split_rows(
    entry: &mut [i32],
    start: &[u32],
    twin: &[bool],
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
        if twin[i] && i > 0 {
            // The row before is the last one pushed.
            let (d0, d1) = (csr.diag_ptr[i - 1], csr.diag_ptr[i]);
            let (o0, o1) = (csr.off_ptr[i - 1], csr.off_ptr[i]);
            csr.diag_cols.extend_from_within(d0 as usize..d1 as usize);
            csr.off_cols.extend_from_within(o0 as usize..o1 as usize);
            csr.diag_ptr.push(csr.diag_cols.len() as i32);
            csr.off_ptr.push(csr.off_cols.len() as i32);
            let (d, o) = ((d1 - d0) as u32, (o1 - o0) as u32);
            let (before, here) = entry.split_at_mut(start[i] as usize);
            let lead = &before[start[i - 1] as usize..];
            let own = &mut here[..(start[i + 1] - start[i]) as usize];
            for (e, &p) in own.iter_mut().zip(lead) {
                let p = p as u32;
                *e = (if p & OFF != 0 { p + o } else { p + d }) as i32;
            }
            continue;
        }
        let row = &mut entry[start[i] as usize..start[i + 1] as usize];
        distinct.clear();
        for e in row.iter_mut() {
            let u = *e as u32;
            let c = (u & !PAIR) as usize;
            *e = c as i32;
            let mut keep = |c: usize| {
                let s = &mut seen_in[c];
                if *s != i as u32 {
                    *s = i as u32;
                    distinct.push(c as i32);
                }
            };
            keep(c);
            if u & PAIR != 0 {
                keep(c + 1);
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

/// The fixed-stress matrix of the "p" split as [`pressure_block`] makes it: its pattern, the
/// (Jacobian position, fixed-stress position) of every pressure-pressure entry of the Jacobian
/// in the order of the "p"-split rows, and the position of each row's diagonal (positions as
/// [`crate::petsc::LocalPattern`] numbers them).
pub struct PressureBlock {
    pub csr: SplitCsr,
    pub pairs: Vec<(u32, u32)>,
    pub diag: Vec<u32>,
}

/// The pattern of this rank's rows of the fixed-stress matrix (numbered like the "p" split, rows
/// `p_rows`): the pressure-pressure entries of the Jacobian pattern `jac` (this rank's rows from
/// global row `lo`) and the diagonal of every pressure row, with where each Jacobian entry goes.
/// The "p"-split numbering keeps the order of the global one (ranks in turn, each rank's
/// pressures in their global order), so the rows come in order and each row's columns stay
/// sorted: one pass, no sort. An error when a "p"-split row is outside `p_rows`, missing or out
/// of order.
pub fn pressure_block(
    jac: &SplitCsr,
    lo: usize,
    dofs: &DofMap,
    p_rows: (usize, usize),
) -> Result<PressureBlock, String> {
    let (first, end) = (p_rows.0 as i32, p_rows.1 as i32);
    let n = p_rows.1 - p_rows.0;
    let nd = jac.diag_cols.len();
    // The "p"-split index of each of this rank's rows (the diagonal block's columns), or -1.
    let local: Vec<i32> = (0..jac.rows())
        .map(|i| dofs.p_split_of_global((lo + i) as i32))
        .collect();
    // Capacity for every Jacobian entry and a diagonal per row, of which only what is written
    // costs memory: growing vectors of this size would copy them into fresh memory again and again.
    let cap = nd + jac.off_cols.len() + n;
    let mut out = PressureBlock {
        csr: SplitCsr {
            diag_ptr: Vec::with_capacity(n + 1),
            diag_cols: Vec::with_capacity(cap),
            off_ptr: Vec::with_capacity(n + 1),
            off_cols: Vec::with_capacity(cap),
        },
        pairs: Vec::with_capacity(cap),
        diag: vec![0; n],
    };
    let csr = &mut out.csr;
    csr.diag_ptr.push(0);
    csr.off_ptr.push(0);
    // One row's (column, Jacobian position), sorted; the diagonal's position NONE when the
    // Jacobian does not store it.
    const NONE: u32 = u32::MAX;
    let mut row: Vec<(i32, u32)> = Vec::new();
    for (i, &pr) in local.iter().enumerate() {
        if pr < 0 {
            continue;
        }
        let expected = first + csr.diag_ptr.len() as i32 - 1;
        if pr < first || pr >= end {
            return Err(format!(
                "pressure row {pr} of Jacobian row {} is not on this rank",
                lo + i
            ));
        }
        if pr != expected {
            return Err(format!(
                "pressure row {pr} of Jacobian row {} out of order (row {expected} expected)",
                lo + i
            ));
        }
        let (d0, d1) = (jac.diag_ptr[i] as usize, jac.diag_ptr[i + 1] as usize);
        let (o0, o1) = (jac.off_ptr[i] as usize, jac.off_ptr[i + 1] as usize);
        // Sorted: other ranks' columns below this rank's, this rank's, those above.
        let off = |j: usize| (dofs.p_split_of_global(jac.off_cols[j]), (nd + j) as u32);
        row.clear();
        row.extend((o0..o1).map(off).filter(|e| e.0 >= 0 && e.0 < first));
        row.extend(
            (d0..d1)
                .map(|j| (local[jac.diag_cols[j] as usize], j as u32))
                .filter(|e| e.0 >= 0),
        );
        row.extend((o0..o1).map(off).filter(|e| e.0 >= end));
        if let Err(k) = row.binary_search_by_key(&pr, |e| e.0) {
            row.insert(k, (pr, NONE));
        }
        for &(c, j) in &row {
            let at = if c >= first && c < end {
                csr.diag_cols.push(c - first);
                (csr.diag_cols.len() - 1) as u32
            } else {
                csr.off_cols.push(c);
                OFF | (csr.off_cols.len() - 1) as u32
            };
            if j != NONE {
                out.pairs.push((j, at));
            }
            if c == pr {
                out.diag[(pr - first) as usize] = at;
            }
        }
        csr.diag_ptr.push(csr.diag_cols.len() as i32);
        csr.off_ptr.push(csr.off_cols.len() as i32);
    }
    if csr.diag_ptr.len() != n + 1 {
        return Err(format!(
            "no Jacobian row for pressure row {}",
            first + csr.diag_ptr.len() as i32 - 1
        ));
    }
    csr.diag_cols.shrink_to_fit();
    csr.off_cols.shrink_to_fit();
    out.pairs.shrink_to_fit();
    let nd = csr.diag_cols.len() as u32;
    let position = |p: u32| if p & OFF != 0 { nd + (p & !OFF) } else { p };
    for (_, at) in out.pairs.iter_mut() {
        *at = position(*at);
    }
    for at in out.diag.iter_mut() {
        *at = position(*at);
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
        let csr = split_rows(&mut entry, &start, &[false; 2], (2, 4), 6, true);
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
        let mut alone = vec![0u8; 2];
        let mut remote = Remote::default();
        let mut counter = CountSink {
            lo: 0,
            hi: 2,
            count: &mut count,
            alone: &mut alone,
            remote: &mut remote,
            pairs: true,
            values: 0,
        };
        calls(&mut counter);
        // Entries of the owned rows, whatever the pairs: columns 1 and 0 of row 0, 1 of row 1.
        assert_eq!(counter.values, 3);
        assert_eq!(count, [0, 2, 1]);
        let mut kept = Vec::new();
        remote.for_each_row(|r, cols| kept.push((r, cols.collect::<Vec<_>>())));
        assert_eq!(kept, [(2, vec![1, 0])]);
        let (mut cursor, end) = (vec![0u32, 2], [2u32, 3]);
        let (mut entry, mut place) = (vec![-9; 3], Vec::new());
        let mut fill = FillSink::new(
            (0, 2),
            (&mut cursor, &end),
            &mut entry,
            &mut place,
            (&[false; 2], true),
        );
        calls(&mut fill);
        assert!(!fill.overflow);
        // One call more than counted: flagged, nothing written past the row.
        fill.add(&[1], &[0], &[9.0]);
        assert!(fill.overflow);
        assert_eq!(entry, [1, 0, 1]);
        assert_eq!(place, [0, 1, 2]);
        assert_eq!(cursor, [2, 3]);
    }

    /// Rows 0 to 3 of 6 (columns 4 and 5 in the off-diagonal block): rows 0 and 1 always side by
    /// side, row 1 once followed by row 2; rows 2 and 3 once together, row 3 once alone.
    fn four_calls(sink: &mut dyn MatSink) {
        sink.add(&[0, 1], &[1, 5, 0], &[0.0; 6]);
        sink.add(&[2, 3], &[2, -1, 3], &[0.0; 6]);
        sink.add(&[0, 1, 2], &[0, 2, 4], &[0.0; 9]);
        sink.add(&[3], &[3, 5], &[0.0; 2]);
    }

    /// [`four_calls`] and one that has row 1 before row 0.
    fn five_calls(sink: &mut dyn MatSink) {
        four_calls(sink);
        sink.add(&[1, 0], &[0], &[0.0; 2]);
    }

    /// The count pass of `calls` on rows 0 to 3: entries per row (at `i + 1`) and flags.
    fn count_four_rows(calls: fn(&mut dyn MatSink)) -> (Vec<u32>, Vec<u8>) {
        let (mut count, mut alone) = (vec![0u32; 5], vec![0u8; 4]);
        calls(&mut CountSink {
            lo: 0,
            hi: 4,
            count: &mut count,
            alone: &mut alone,
            remote: &mut Remote::default(),
            pairs: true,
            values: 0,
        });
        (count, alone)
    }

    /// The units per row (at `i + 1`), twin rows, pattern and positions of `calls` on rows
    /// `lo..hi` of `ncols` (one rank) as [`record`] makes them, rows paired into twins or not
    /// (`twins`), columns paired or not (`pairs`).
    fn pattern_of(
        calls: fn(&mut dyn MatSink),
        (lo, hi): (i32, i32),
        ncols: usize,
        (twins, pairs): (bool, bool),
    ) -> (Vec<u32>, Vec<bool>, SplitCsr, Vec<u32>) {
        let n = (hi - lo) as usize;
        let (mut count, mut alone) = (vec![0u32; n + 1], vec![0u8; n]);
        calls(&mut CountSink {
            lo,
            hi,
            count: &mut count,
            alone: &mut alone,
            remote: &mut Remote::default(),
            pairs,
            values: 0,
        });
        let twin = if twins {
            twin_rows(&alone)
        } else {
            vec![false; n]
        };
        let mut start = count.clone();
        for i in 0..n {
            start[i + 1] += start[i];
        }
        let mut cursor = start[..n].to_vec();
        let (mut entry, mut slot) = (vec![-9; start[n] as usize], Vec::new());
        let mut fill = FillSink::new(
            (lo, hi),
            (&mut cursor, &start[1..]),
            &mut entry,
            &mut slot,
            (&twin, pairs),
        );
        calls(&mut fill);
        assert!(!fill.overflow);
        assert_eq!(cursor, start[1..]);
        let range = (lo as usize, hi as usize);
        let csr = split_rows(&mut entry, &start, &twin, range, ncols, true);
        to_positions(&mut slot, &entry, csr.diag_cols.len() as u32);
        (count, twin, csr, slot)
    }

    /// The pattern and positions of `calls` on rows 0 to 3 of 6 (one rank) as [`record`] makes
    /// them, the rows paired or (`pair` false) not.
    fn one_rank_pattern(calls: fn(&mut dyn MatSink), pair: bool) -> (SplitCsr, Vec<u32>) {
        let (_, _, csr, slot) = pattern_of(calls, (0, 4), 6, (pair, true));
        (csr, slot)
    }

    /// Each row is flagged by the calls that have it without its neighbour beside it. With a call
    /// that has row 1 before row 0, no rows pair; without it, rows 0 and 1 do (2 and 3 do not: 3
    /// is alone in a call). The pattern and every position are then those of the rows placed one
    /// by one, the twin's taken from row 0 with its shift in both blocks.
    #[test]
    fn twin_rows_take_the_pattern_and_positions_of_the_row_before() {
        let (_, alone) = count_four_rows(five_calls);
        // Row 0: first in three calls, last in one; row 1: last in one, before 0 in one; row 2:
        // first of one call and last of another; row 3: last of one, alone in one.
        assert_eq!(alone, [NOT_PRECEDED | NOT_FOLLOWED; 4]);
        assert_eq!(twin_rows(&alone), [false; 4]);
        let (_, alone) = count_four_rows(four_calls);
        assert_eq!(twin_rows(&alone), [false, true, false, false]);
        let (paired, slot_paired) = one_rank_pattern(four_calls, true);
        let (single, slot_single) = one_rank_pattern(four_calls, false);
        assert_eq!(paired.diag_ptr, single.diag_ptr);
        assert_eq!(paired.diag_cols, single.diag_cols);
        assert_eq!(paired.off_ptr, single.off_ptr);
        assert_eq!(paired.off_cols, single.off_cols);
        assert_eq!(slot_paired, slot_single);
        // Rows 0 and 1: diagonal columns 0, 1, 2 and off-diagonal 4, 5; the twin's after them.
        assert_eq!(paired.diag_ptr[..3], [0, 3, 6]);
        assert_eq!(paired.off_cols[..4], [4, 5, 4, 5]);
        let nd = paired.diag_cols.len() as u32;
        // Sink order: (0,1) (0,5) (0,0), then row 1's; row 1's (1,5) is after row 0's two
        // off-diagonal entries.
        assert_eq!(slot_paired[..6], [1, nd + 1, 0, 4, nd + 3, 3]);
        // The same on a call list whose pairs break: nothing pairs, the pattern is the same.
        let (broken, _) = one_rank_pattern(five_calls, true);
        let (plain, _) = one_rank_pattern(five_calls, false);
        assert_eq!(broken.diag_cols, plain.diag_cols);
    }

    /// A twin that comes without its row before in the second evaluation is caught.
    #[test]
    fn a_twin_without_its_row_before_is_a_changed_call() {
        let (mut cursor, end) = (vec![0u32, 1], [1u32, 2]);
        let (mut entry, mut place) = (vec![0; 2], Vec::new());
        let mut fill = FillSink::new(
            (0, 2),
            (&mut cursor, &end),
            &mut entry,
            &mut place,
            (&[false, true], true),
        );
        fill.add(&[0, 1], &[0], &[0.0; 2]);
        assert!(!fill.overflow);
        fill.add(&[1], &[1], &[0.0]);
        assert!(fill.overflow);
    }

    /// Units of a call: pairs from the first column on, not across a negative column, a rank's
    /// first column or the first column past it.
    #[test]
    fn columns_pair_with_the_next_one_inside_or_outside_the_rank_alike() {
        let of = |cols: &[i32], range| {
            let mut u = Vec::new();
            for_each_unit(cols, range, true, |j, pair| u.push((j, pair)));
            assert_eq!(units(cols, range, true), u.len());
            u
        };
        // 4-5 pair, 6 alone (6-7 is no pair: no 7), 8-9 pair, 10 alone (9 is taken).
        let u = of(&[4, 5, 6, 8, 9, 10], (0, 100));
        assert_eq!(u, [(0, true), (2, false), (3, true), (5, false)]);
        // Nothing pairs across a negative column, and a negative column is no unit.
        assert_eq!(of(&[-1, 3, -1, 4], (0, 100)), [(1, false), (3, false)]);
        // Rank 10..20: 9-10 and 19-20 straddle its bounds; 8-9 (outside) and 20-21 (outside)
        // pair.
        assert_eq!(
            of(&[9, 10, 19, 20], (10, 20)),
            [(0, false), (1, false), (2, false), (3, false)]
        );
        assert_eq!(of(&[8, 9, 20, 21], (10, 20)), [(0, true), (2, true)]);
        assert_eq!(of(&[i32::MAX], (0, 1)), [(0, false)]);
    }

    /// Rows 2 and 3 (twins) of 8, columns 2 and 3 in the diagonal block: pairs in both blocks.
    fn pair_calls(sink: &mut dyn MatSink) {
        sink.add(&[2, 3], &[2, 3, 6, 7], &[0.0; 8]);
        sink.add(&[2, 3], &[0, 1, 2], &[0.0; 6]);
        sink.add(&[2, 3], &[7, 3], &[0.0; 4]);
    }

    /// The units per row, pattern and positions of [`pair_calls`] as [`record`] makes them on one
    /// rank, columns paired or not.
    fn pair_pattern(pairs: bool) -> (Vec<u32>, SplitCsr, Vec<u32>) {
        let (count, twin, csr, slot) = pattern_of(pair_calls, (2, 4), 8, (true, pairs));
        assert_eq!(twin, [false, true]);
        (count, csr, slot)
    }

    /// Pairs take one place and one position: the pattern is that of the columns one by one,
    /// and each pair's position is that of its first column, its second's the next one, in both
    /// blocks, on a twin row too: the positions without pairs, one per pair.
    #[test]
    fn a_column_pair_takes_one_place_and_one_position() {
        let (count, csr, slot) = pair_pattern(true);
        // Units per row: 2 + 2 + 2 (columns: 4 + 3 + 2).
        assert_eq!(count, [0, 6, 6]);
        // Row 2: diagonal 2, 3; off-diagonal 0, 1, 6, 7. Row 3 the same.
        assert_eq!(csr.diag_cols, [0, 1, 0, 1]);
        assert_eq!(csr.off_cols, [0, 1, 6, 7, 0, 1, 6, 7]);
        let nd = csr.diag_cols.len() as u32;
        // In sink order, call by call and row by row: (2-3) -> 0, (6-7) -> nd + 2 in row 2,
        // the same past row 2's in row 3; (0-1) -> nd, (2) -> 0; (7) -> nd + 3, (3) -> 1.
        assert_eq!(
            slot,
            [0, nd + 2, 2, nd + 6, nd, 0, nd + 4, 2, nd + 3, 1, nd + 7, 3]
        );
        let (count1, csr1, slot1) = pair_pattern(false);
        assert_eq!(count1, [0, 9, 9]);
        assert_eq!(
            (csr1.diag_ptr, csr1.diag_cols),
            (csr.diag_ptr, csr.diag_cols)
        );
        assert_eq!((csr1.off_ptr, csr1.off_cols), (csr.off_ptr, csr.off_cols));
        // Each pair's position and the next one, in the same order: the positions one by one.
        // Units in sink order (call by call, row 2 then row 3), pair or not.
        let pair = [
            true, true, true, true, true, false, true, false, false, false, false, false,
        ];
        let mut expanded = Vec::new();
        for (&p, &two) in slot.iter().zip(&pair) {
            expanded.push(p);
            if two {
                expanded.push(p + 1);
            }
        }
        assert_eq!(expanded, slot1);
    }

    #[test]
    fn one_rank_rows_have_no_off_diagonal_block() {
        let mut entry = vec![1, 0, 1, 0, 0];
        let csr = split_rows(&mut entry, &[0, 3, 5], &[false; 2], (0, 2), 2, false);
        assert_eq!(
            (csr.diag_ptr, csr.diag_cols),
            (vec![0, 2, 3], vec![0, 1, 0])
        );
        assert_eq!((csr.off_ptr, csr.off_cols), (vec![0, 0, 0], vec![]));
        assert_eq!(entry, [1, 0, 1, 2, 2]);
    }
}
