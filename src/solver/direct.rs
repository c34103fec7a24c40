//! Jacobian assembly straight into PETSc's storage (the default for `seqaij` / `mpiaij`).
//!
//! The first assembly makes the pattern of this rank's rows from the [`MatSink`] calls themselves
//! and the position of every entry of an owned row in the value arrays of the diagonal and
//! off-diagonal blocks ([`super::csr`]), and creates the matrix on that pattern
//! ([`Mat::replace_storage`]: exact, no preallocation, new non-zeros an error). Every assembly
//! (that one too) zeroes those arrays and adds each value at its recorded position, in sink
//! order: the sums, in the same order, of `MatSetValues` with `ADD_VALUES` into a zeroed matrix.
//! Entries of rows owned by another rank (the elements at the partition boundary) still go
//! through `MatSetValues` and PETSc's stash, in the same order as on the `MatSetValues` path, so
//! the matrices are those of that path on any number of ranks, bitwise but for the sign of zeros.
//! No per-entry column search, no stash for the owned rows, no re-preallocation. With
//! `-fp_assembly_first_setvalues` the first assembly goes through `MatSetValues` instead and the
//! second searches the positions in the stored pattern ([`Mat::local_pattern`], a binary search
//! in the stored row).
//!
//! The fixed-stress matrix of the "p" split is the Jacobian's pressure-pressure block plus an
//! extra diagonal: its values are copied from the Jacobian's owned positions (a list of position
//! pairs built once: with the pattern, [`csr::pressure_block`], or from both stored patterns after
//! a first assembly through `MatSetValues`) before the stash of either matrix is processed, then
//! its extra diagonal is added, again in the order of the `MatSetValues` path.
//!
//! In a coupled scene without contact the displacement rows (u-u and u-p blocks, two thirds of
//! the entries) are the same at every step length and in every state
//! ([`crate::system::System::displacement_rows_constant`]). After a full assembly, a later one
//! then zeroes and adds only the other rows (`FpFlowRows`). The full pass records, apart, the
//! hash and positions of the calls that are not displacement-only (`Rest`: a call some of whose
//! rows are flow rows or another rank's); the later pass takes no displacement-only call
//! ([`MatSink::wants_call`]: the mechanics kernel skips its u-u and u-p calls, and the sink
//! ignores any other), checks the others against that record, and skips the kept rows and the
//! other ranks' displacement rows in them. The kept rows hold the sums a full pass would make
//! again, so the matrix is the same, bitwise. Other calls than recorded on any rank send every rank to the
//! search, which assembles every row (and records the calls anew).
//! `-fp_assembly_all_rows` assembles every row every time.
//!
//! Positions are per column unit ([`csr::for_each_unit`]): a pair of columns `c`, `c + 1` (a
//! node's x and y) has one, the second value going to the next position; the search checks that
//! the stored pattern has it there. `-fp_assembly_no_pairs` gives every column a position of its
//! own (the same operators, bitwise).
//!
//! As for COO ([`super::coo`]), every assembly hashes the index arguments of every sink call and
//! counts the owned entries; a mismatch with the recorded pattern searches the positions again. An
//! entry that is not stored at all (a new non-zero) on any rank makes the caller fall back to COO
//! assembly, which preallocates anew.

use super::coo::{for_each_row, hash_call, FNV_OFFSET};
use super::csr;
use super::JacobianInput;
use crate::dof::DofMap;
use crate::petsc::{self, LocalPattern, Mat, PetscError};
use crate::system::MatSink;
use mpi::collective::SystemOperation;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

/// No stored position (a new non-zero).
const NONE: u32 = u32::MAX;

#[inline]
fn add_at(diag: &mut [f64], off: &mut [f64], p: usize, v: f64) {
    let nd = diag.len();
    if p < nd {
        diag[p] += v;
    } else if let Some(x) = off.get_mut(p - nd) {
        *x += v;
    }
}

#[inline]
fn read_at(diag: &[f64], off: &[f64], p: usize) -> f64 {
    let nd = diag.len();
    if p < nd {
        diag[p]
    } else {
        off.get(p - nd).copied().unwrap_or(0.0)
    }
}

/// The rows of other ranks an evaluation produced, whole (with their negative columns), in sink
/// order: they go to PETSc's stash exactly as `MatSetValues` of the sink calls would put them
/// there (its sender-side sort and sum of repeated entries then sees the same list).
#[derive(Default)]
pub(super) struct Remote {
    rows: Vec<(i32, usize, usize)>,
    cols: Vec<i32>,
    vals: Vec<f64>,
}

impl Remote {
    pub(super) fn clear(&mut self) {
        self.rows.clear();
        self.cols.clear();
        self.vals.clear();
    }

    /// Keeps row `r` of a sink call: its columns (negative ones too) and values.
    #[inline]
    pub(super) fn push(&mut self, r: i32, cols: &[i32], vals: &[f64]) {
        self.rows.push((r, self.cols.len(), cols.len()));
        self.cols.extend_from_slice(cols);
        self.vals.extend_from_slice(vals);
    }

    /// Every kept row with its non-negative columns.
    pub(super) fn for_each_row(&self, mut f: impl FnMut(i32, &mut dyn Iterator<Item = i32>)) {
        for &(r, start, n) in &self.rows {
            f(
                r,
                &mut self.cols[start..start + n]
                    .iter()
                    .copied()
                    .filter(|&c| c >= 0),
            );
        }
    }
}

/// What a [`DirectSink`] does with each entry of an owned row.
enum Mode<'a> {
    /// Search each entry's position in `pattern`, record it and add the value there.
    Search {
        pattern: &'a LocalPattern,
        slot: &'a mut Vec<u32>,
    },
    /// Add entry `k`'s value at position `slot[k]`.
    Values(&'a [u32]),
}

/// The calls of an evaluation that are not displacement-only ([`DirectSink::displacement_only`]),
/// as a full pass records them for the passes of the flow rows alone: their hash and the
/// positions of their owned entries, in sink order.
struct Rest {
    hash: u64,
    slot: Vec<u32>,
}

impl Rest {
    /// Nothing recorded yet (the hash of no call, as a sink starts).
    fn new() -> Rest {
        Rest {
            hash: FNV_OFFSET,
            slot: Vec::new(),
        }
    }
}

/// A [`MatSink`] for this rank's rows (see [`Mode`]) that keeps the other ranks' rows aside and
/// hashes the index arguments of every call.
struct DirectSink<'a> {
    lo: i32,
    hi: i32,
    /// This rank's displacement rows are `lo..u_end`.
    u_end: i32,
    /// Only the flow rows (`dofs` says which of other ranks' rows are displacement rows; see
    /// [`DirectAssembly::assemble`]): displacement-only calls are not taken
    /// ([`MatSink::wants_call`]) and ignored if made; in the others, the owned displacement rows
    /// `lo..u_end` keep their values (counted, not added), and so do the other ranks'
    /// displacement rows (not sent). The positions are those of [`Rest`].
    flow_rows: Option<&'a DofMap>,
    /// A full pass records the [`Rest`] here.
    rest: Option<Rest>,
    /// Columns pair ([`csr::for_each_unit`]).
    pairs: bool,
    mode: Mode<'a>,
    diag: &'a mut [f64],
    off: &'a mut [f64],
    remote: &'a mut Remote,
    hash: u64,
    count: usize,
    missing: usize,
}

impl<'a> DirectSink<'a> {
    fn new(
        (range, pairs): ((i32, i32), bool),
        mode: Mode<'a>,
        diag: &'a mut [f64],
        off: &'a mut [f64],
        remote: &'a mut Remote,
    ) -> DirectSink<'a> {
        remote.clear();
        DirectSink {
            lo: range.0,
            hi: range.1,
            u_end: range.0,
            flow_rows: None,
            rest: None,
            pairs,
            mode,
            diag,
            off,
            remote,
            hash: FNV_OFFSET,
            count: 0,
            missing: 0,
        }
    }

    /// A call whose rows are all this rank's displacement rows (or dropped): the u-u and u-p
    /// element calls. The rule is the same in every pass, so the [`Rest`] a full pass records is
    /// what a pass of the flow rows alone sees, whether its kernels skip such calls or not.
    fn displacement_only(&self, rows: &[i32]) -> bool {
        rows.iter()
            .all(|&r| r < 0 || (r >= self.lo && r < self.u_end))
    }
}

impl MatSink for DirectSink<'_> {
    fn wants_call(&self, rows: &[i32]) -> bool {
        !(self.flow_rows.is_some() && self.displacement_only(rows))
    }

    fn add(&mut self, rows: &[i32], cols: &[i32], vals: &[f64]) {
        debug_assert_eq!(rows.len() * cols.len(), vals.len());
        let u_only = self.displacement_only(rows);
        if u_only && self.flow_rows.is_some() {
            return;
        }
        self.hash = hash_call(self.hash, rows, cols);
        let from = match &self.mode {
            Mode::Search { slot, .. } => slot.len(),
            Mode::Values(_) => self.count,
        };
        let (lo, hi) = (self.lo, self.hi);
        // Positions per row (units of the non-negative columns, [`csr::for_each_unit`]).
        let (kept_n, pairs) = (csr::units(cols, (lo, hi), self.pairs), self.pairs);
        let keep_below = if self.flow_rows.is_some() {
            self.u_end
        } else {
            lo
        };
        for_each_row(rows, cols, vals, |r, row| {
            if r < lo || r >= hi {
                if !self.flow_rows.is_some_and(|d| d.p_split_of_global(r) < 0) {
                    self.remote.push(r, cols, row);
                }
                return;
            }
            if r < keep_below {
                self.count += kept_n;
                return;
            }
            let lr = (r - lo) as usize;
            let (diag, off) = (&mut *self.diag, &mut *self.off);
            self.count += kept_n;
            match &mut self.mode {
                Mode::Search { pattern, slot } => {
                    let missing = &mut self.missing;
                    csr::for_each_unit(cols, (lo, hi), pairs, |j, pair| {
                        let at = |c: i32| pattern.position(lr, c).map_or(NONE, |p| p as u32);
                        let mut p = at(cols[j]);
                        // A pair's second column right after its first (else it is not stored).
                        if pair && p != NONE && at(cols[j] + 1) != p + 1 {
                            p = NONE;
                        }
                        slot.push(p);
                        if p == NONE {
                            *missing += 1;
                            return;
                        }
                        add_at(diag, off, p as usize, row[j]);
                        if pair {
                            add_at(diag, off, p as usize + 1, row[j + 1]);
                        }
                    });
                }
                Mode::Values(slot) => {
                    // Past the end of the positions (other calls than recorded, which the count
                    // tells): dropped. A position past both blocks adds nowhere.
                    let first = self.count - kept_n;
                    let mut at = slot.get(first..self.count).unwrap_or(&[]).iter();
                    csr::for_each_unit(cols, (lo, hi), pairs, |j, pair| {
                        if let Some(&p) = at.next() {
                            add_at(diag, off, p as usize, row[j]);
                            if pair {
                                add_at(diag, off, p as usize + 1, row[j + 1]);
                            }
                        }
                    });
                }
            }
        });
        if let (Some(rest), false) = (self.rest.as_mut(), u_only) {
            rest.hash = hash_call(rest.hash, rows, cols);
            rest.slot.extend_from_slice(match &self.mode {
                Mode::Search { slot, .. } => &slot[from..],
                Mode::Values(slot) => slot.get(from..self.count).unwrap_or(&[]),
            });
        }
    }
}

/// Where this rank's Jacobian entries go: the hash of the sink calls, the position of every owned
/// entry in sink order, and the block lengths they index.
struct Slots {
    hash: u64,
    slot: Vec<u32>,
    lens: (usize, usize),
    /// The displacement rows (the first of this rank's rows), and where the rows after them
    /// start in the diagonal and the off-diagonal block's values.
    u_rows: usize,
    tail: (usize, usize),
    /// The calls that are not displacement-only, for the passes of the flow rows alone
    /// (recorded by the last full pass when the displacement rows are kept).
    rest: Option<Rest>,
}

/// The fixed-stress matrix as Jacobian positions: (Jacobian position, fixed-stress position) of
/// every owned pressure-pressure entry, the positions of its extra diagonal, its block lengths.
struct FsMap {
    pairs: Vec<(u32, u32)>,
    diag: Vec<u32>,
    lens: (usize, usize),
}

/// What an assembly did.
#[derive(Debug, PartialEq, Eq)]
pub enum Outcome {
    Assembled,
    /// Some rank saw an entry its matrix does not store; nothing usable was assembled.
    OutsidePattern,
}

/// Direct assembly state of one run.
pub struct DirectAssembly {
    slots: Option<Slots>,
    fs: Option<FsMap>,
    remote: Remote,
    event_search: petsc::Event,
    event_pattern: petsc::Event,
    /// The first assembly through `MatSetValues` into the preallocated matrix, the positions
    /// searched at the second ([`super::first_assembly_makes_pattern`] says when).
    pub first_by_set_values: bool,
    /// Search the positions at every assembly (`-fp_assembly_direct_search`: tests that path).
    search_always: bool,
    /// The displacement rows are the same at every assembly (a coupled scene without contact,
    /// [`crate::system::System::displacement_rows_constant`]; not with `-fp_assembly_all_rows`):
    /// once assembled, only the other rows are (`FpFlowRows`).
    keep_u_rows: bool,
    /// The displacement rows of the Jacobian hold the values of the current positions.
    u_rows_done: bool,
    /// The matrix was just created on the pattern: its values are zeros.
    zeroed: bool,
    /// Column pairs take one place and one position ([`csr::for_each_unit`]; not with
    /// `-fp_assembly_no_pairs`).
    pairs: bool,
    event_flow_rows: petsc::Event,
}

/// The fixed-stress positions of the Jacobian's owned pressure-pressure entries (`jp`, the
/// Jacobian's pattern) and of the extra diagonal at "p"-split rows `diag_rows`.
fn fs_map(jp: &LocalPattern, sp: &Mat, diag_rows: &[i32], dofs: &DofMap) -> petsc::Result<FsMap> {
    let spp = sp.local_pattern()?;
    let local = |r: i32| -> petsc::Result<usize> {
        let i = r - spp.row_start;
        if i < 0 || i as usize >= spp.rows() {
            return Err(PetscError::new(&format!(
                "fixed-stress row {r} is not on this rank"
            )));
        }
        Ok(i as usize)
    };
    let missing = |r: i32, c: i32| {
        PetscError::new(&format!(
            "the fixed-stress matrix does not store ({r}, {c}) of the pressure block"
        ))
    };
    let mut pairs = Vec::new();
    for lr in 0..jp.rows() {
        let pr = dofs.p_split_of_global(jp.row_start + lr as i32);
        if pr < 0 {
            continue;
        }
        let i = local(pr)?;
        for (c, pos) in jp.row(lr) {
            let pc = dofs.p_split_of_global(c);
            if pc >= 0 {
                let s = spp.position(i, pc).ok_or_else(|| missing(pr, pc))?;
                pairs.push((pos as u32, s as u32));
            }
        }
    }
    let mut diag = Vec::with_capacity(diag_rows.len());
    for &r in diag_rows {
        let s = spp.position(local(r)?, r).ok_or_else(|| missing(r, r))?;
        diag.push(s as u32);
    }
    Ok(FsMap {
        pairs,
        diag,
        lens: spp.lens(),
    })
}

impl DirectAssembly {
    pub fn new(
        search_always: bool,
        first_by_set_values: bool,
        keep_u_rows: bool,
        pairs: bool,
    ) -> petsc::Result<DirectAssembly> {
        Ok(DirectAssembly {
            slots: None,
            fs: None,
            remote: Remote::default(),
            event_search: petsc::Event::register("FpSlotSearch")?,
            event_pattern: petsc::Event::register("FpPattern")?,
            first_by_set_values,
            search_always,
            keep_u_rows,
            u_rows_done: false,
            zeroed: false,
            pairs,
            event_flow_rows: petsc::Event::register("FpFlowRows")?,
        })
    }

    /// Before the first assembly: the pattern of `input`'s entries and their positions from two
    /// evaluations ([`csr::record`]); `jac` (and the fixed-stress matrix `sp` with its extra
    /// diagonal at "p"-split rows `rows`: the pressure block of that pattern plus the diagonal)
    /// created on that pattern, on arrays of its own ([`Mat::replace_storage`]). Collective over
    /// `world`.
    fn create(
        &mut self,
        input: &JacobianInput,
        jac: &mut Mat,
        sp: Option<(&mut Mat, &[i32])>,
        world: &SimpleCommunicator,
    ) -> petsc::Result<()> {
        self.event_pattern.begin()?;
        let dofs = input.system.dofs;
        let rank = world.rank() as usize;
        let range = dofs.range(rank);
        let rec = csr::record(
            input,
            range,
            &dofs.rank_offset,
            dofs.global_size(),
            &mut self.remote,
            self.pairs,
            world,
        )
        .map_err(|e| PetscError::new(&e))?;
        let lens = rec.csr.lens();
        // The displacements are the first of a rank's rows.
        let u_rows = dofs.u_range(rank).1;
        let tail = (
            rec.csr.diag_ptr[u_rows] as usize,
            rec.csr.off_ptr[u_rows] as usize,
        );
        let block = match &sp {
            Some(_) => {
                let rows = (dofs.p_split_first(rank), dofs.p_split_first(rank + 1));
                let p = csr::pressure_block(&rec.csr, range.0, dofs, rows)
                    .map_err(|e| PetscError::new(&format!("fixed-stress pattern: {e}")))?;
                Some((p, rows.0))
            }
            None => None,
        };
        jac.replace_storage(rec.csr, rec.spare)?;
        if let (Some((sp, rows)), Some((p, first))) = (sp, block) {
            let lens = p.csr.lens();
            let diag = rows
                .iter()
                .map(|&r| {
                    let i = (r as usize).wrapping_sub(first);
                    p.diag.get(i).copied().ok_or_else(|| {
                        PetscError::new(&format!("fixed-stress row {r} is not on this rank"))
                    })
                })
                .collect::<petsc::Result<Vec<u32>>>()?;
            sp.replace_storage(p.csr, Vec::new())?;
            self.fs = Some(FsMap {
                pairs: p.pairs,
                diag,
                lens,
            });
        }
        self.slots = Some(Slots {
            hash: rec.hash,
            slot: rec.slot,
            lens,
            u_rows,
            tail,
            rest: None,
        });
        self.u_rows_done = false;
        self.zeroed = true;
        self.event_pattern.end()
    }

    /// Gives back the memory kept for later assemblies (the position of every entry, the buffers
    /// of other ranks' rows) when the run assembles no more: a linear scene without flow, one
    /// static step. An assembly after it would search the positions again (`FpSlotSearch`).
    pub fn release_positions(&mut self) {
        self.slots = None;
        self.remote = Remote::default();
    }

    /// Assembles `input` into `jac` and, with `fs = Some((matrix, rows, values))`, the
    /// fixed-stress matrix: the pressure block of the Jacobian plus `values[k]` on the diagonal at
    /// "p"-split row `rows[k]`. The matrices are created on the pattern of `input` at the first
    /// assembly (`DirectAssembly::create`); with `first_by_set_values` they must have been
    /// assembled before, with their final pattern. Collective over `world`.
    pub fn assemble(
        &mut self,
        input: &JacobianInput,
        jac: &mut Mat,
        mut fs: Option<(&mut Mat, &[i32], &[f64])>,
        world: &SimpleCommunicator,
    ) -> petsc::Result<Outcome> {
        if self.slots.is_none() && !self.first_by_set_values && !jac.is_assembled()? {
            let sp = fs.as_mut().map(|f| (&mut *f.0, f.1));
            self.create(input, jac, sp, world)?;
        }
        let system = input.system;
        let range = (system.range.0 as i32, system.range.1 as i32);
        let pairs = self.pairs;
        let mut same = false;
        let mut recorded = None;
        if let (Some(s), false) = (&self.slots, self.search_always) {
            // The displacement rows kept as the last assembly left them when they cannot have
            // changed: the same sums, so the same matrix as a full pass, bitwise. Only the calls
            // that are not displacement-only are made, at the positions the last full pass
            // recorded for them.
            let rest = s
                .rest
                .as_ref()
                .filter(|_| self.keep_u_rows && self.u_rows_done);
            let keep = rest.is_some();
            let (list, want) = match rest {
                Some(r) => (&r.slot, (r.hash, r.slot.len())),
                None => (&s.slot, (s.hash, s.slot.len())),
            };
            let from = if keep { s.tail } else { (0, 0) };
            if keep {
                self.event_flow_rows.begin()?;
            }
            let remote = &mut self.remote;
            // Values just created are zeros already (`Mat::replace_storage`).
            let zeroed = std::mem::take(&mut self.zeroed);
            let signature = jac.with_local_values(s.lens, |diag, off| {
                if !zeroed {
                    diag[from.0..].fill(0.0);
                    off[from.1..].fill(0.0);
                }
                let mut sink =
                    DirectSink::new((range, pairs), Mode::Values(list), diag, off, remote);
                sink.u_end = range.0 + s.u_rows as i32;
                if keep {
                    sink.flow_rows = Some(system.dofs);
                } else if self.keep_u_rows {
                    sink.rest = Some(Rest::new());
                }
                input.evaluate(&mut sink);
                (sink.hash, sink.count, sink.rest.take())
            })?;
            if keep {
                self.event_flow_rows.end()?;
            }
            same = (signature.0, signature.1) == want;
            recorded = signature.2;
            if self.keep_u_rows {
                // Every rank keeps its displacement rows or none does: a search on one rank
                // assembles every row, and sends the rows it makes for another rank, which must
                // then have zeroed them.
                let mut all = 0i32;
                world.all_reduce_into(&(same as i32), &mut all, SystemOperation::min());
                same = all > 0;
            }
        }
        if let (true, Some(s), Some(r)) = (same, self.slots.as_mut(), recorded) {
            s.rest = Some(r);
        }
        let mut missing = 0usize;
        if !same {
            self.u_rows_done = false;
            self.zeroed = false;
            self.event_search.begin()?;
            let pattern = jac.local_pattern()?;
            // Each stored entry is hit about twice (element blocks overlap): reserve that much
            // (untouched capacity costs no memory), and give back what is left over.
            let reserve = self
                .slots
                .as_ref()
                .map_or(2 * pattern.len(), |s| s.slot.len());
            let mut slot = Vec::with_capacity(reserve);
            let remote = &mut self.remote;
            let u_rows = system.dofs.u_range(world.rank() as usize).1;
            let record = self.keep_u_rows;
            let (hash, miss, rest) = jac.with_local_values(pattern.lens(), |diag, off| {
                diag.fill(0.0);
                off.fill(0.0);
                let mode = Mode::Search {
                    pattern: &pattern,
                    slot: &mut slot,
                };
                let mut sink = DirectSink::new((range, pairs), mode, diag, off, remote);
                sink.u_end = range.0 + u_rows as i32;
                if record {
                    sink.rest = Some(Rest::new());
                }
                input.evaluate(&mut sink);
                (sink.hash, sink.missing, sink.rest.take())
            })?;
            missing = miss;
            slot.shrink_to_fit();
            if miss == 0 {
                if let (None, Some((sp, rows, _))) = (&self.fs, fs.as_ref()) {
                    self.fs = Some(fs_map(&pattern, sp, rows, system.dofs)?);
                }
            }
            self.slots = Some(Slots {
                hash,
                slot,
                lens: pattern.lens(),
                u_rows,
                tail: pattern.row_start(u_rows),
                rest,
            });
            self.event_search.end()?;
        }
        // Collective: every rank falls back when any rank saw an entry outside its pattern.
        let mut any_missing = 0i32;
        world.all_reduce_into(
            &((missing > 0) as i32),
            &mut any_missing,
            SystemOperation::max(),
        );
        if any_missing > 0 {
            self.slots = None;
            self.fs = None;
            self.u_rows_done = false;
            return Ok(Outcome::OutsidePattern);
        }
        // Every rank made the same calls as recorded (or searched them anew, every row).
        self.u_rows_done = true;
        let jl = self.slots.as_ref().map_or((0, 0), |s| s.lens);
        if let (Some((sp, _, values)), Some(map)) = (fs.as_mut(), &self.fs) {
            jac.with_local_values(jl, |jd, jo| {
                sp.with_local_values(map.lens, |sd, so| {
                    sd.fill(0.0);
                    so.fill(0.0);
                    for &(j, s) in &map.pairs {
                        add_at(sd, so, s as usize, read_at(jd, jo, j as usize));
                    }
                    for (&p, &v) in map.diag.iter().zip(values.iter()) {
                        add_at(sd, so, p as usize, v);
                    }
                })
            })??;
        }
        self.flush_remote(system.dofs, jac, fs.as_mut().map(|f| &mut *f.0), false)?;
        if let Some((sp, _, _)) = fs {
            sp.assemble()?;
        }
        jac.assemble()?;
        Ok(Outcome::Assembled)
    }

    /// Sends the rows of other ranks kept by the last evaluation to PETSc's stash (zeros instead
    /// of their values with `zeros`), and their pressure-pressure entries to `sp`'s.
    fn flush_remote(
        &self,
        dofs: &DofMap,
        jac: &mut Mat,
        mut sp: Option<&mut Mat>,
        zeros: bool,
    ) -> petsc::Result<()> {
        let rm = &self.remote;
        let mut mapped = Vec::new();
        let zero = vec![0.0; rm.rows.iter().map(|r| r.2).max().unwrap_or(0)];
        for &(r, start, n) in &rm.rows {
            let cols = &rm.cols[start..start + n];
            let vals = if zeros {
                &zero[..n]
            } else {
                &rm.vals[start..start + n]
            };
            jac.add_values(&[r], cols, vals)?;
            if let Some(sp) = sp.as_mut() {
                let pr = dofs.p_split_of_global(r);
                if pr < 0 {
                    continue;
                }
                mapped.clear();
                mapped.extend(cols.iter().map(|&c| dofs.p_split_of_global(c)));
                if mapped.iter().any(|&c| c >= 0) {
                    sp.add_values(&[pr], &mapped, vals)?;
                }
            }
        }
        Ok(())
    }
}
