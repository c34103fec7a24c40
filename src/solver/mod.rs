//! PETSc side of the solve: distributed matrix and vectors, ghost gathering, SNES callbacks that call
//! the PETSc-free residual/Jacobian of [`crate::system`], the solver recipes and the field splits.

pub mod frame;
pub mod sa;

use crate::petsc::{self, CallbackError, IndexSet, Mat, Options, Scatter, SnesCallbacks, Vector};
use crate::system::{MatSink, StepInfo, System, VecSink};
use std::cell::RefCell;
use std::rc::Rc;
use std::time::Instant;

pub mod coo;
mod csr;
pub mod direct;
pub mod preallocation;
pub mod recipes;
pub mod setup;

pub use setup::Solver;

/// Built-in solver recipes (the files in `petsc-options/`, embedded so the binary works from any
/// directory). They are applied as defaults: command-line options and `-options_file` win.
pub const RECIPES: &[(&str, &str)] = &[
    (
        "mechanics-amg",
        include_str!("../../petsc-options/mechanics-amg.opts"),
    ),
    (
        "mechanics-amg-rbm",
        include_str!("../../petsc-options/mechanics-amg-rbm.opts"),
    ),
    (
        "mechanics-direct",
        include_str!("../../petsc-options/mechanics-direct.opts"),
    ),
    (
        "flow-default",
        include_str!("../../petsc-options/flow-default.opts"),
    ),
    (
        "poro-fieldsplit",
        include_str!("../../petsc-options/poro-fieldsplit.opts"),
    ),
    (
        "mechanics-sa",
        include_str!("../../petsc-options/mechanics-sa.opts"),
    ),
    (
        "poro-fieldsplit-sa",
        include_str!("../../petsc-options/poro-fieldsplit-sa.opts"),
    ),
    (
        "poro-direct",
        include_str!("../../petsc-options/poro-direct.opts"),
    ),
    (
        "poro-schur",
        include_str!("../../petsc-options/poro-schur.opts"),
    ),
];

/// The text of a built-in recipe.
pub fn recipe(name: &str) -> Option<&'static str> {
    RECIPES.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

impl VecSink for Vector {
    fn add(&mut self, rows: &[i32], vals: &[f64]) {
        // Negative rows (Dirichlet) are dropped here; PETSc's MPI vectors reject them.
        let mut r = [0i32; 8];
        let mut v = [0.0f64; 8];
        let mut n = 0;
        for (&row, &val) in rows.iter().zip(vals) {
            if row >= 0 {
                r[n] = row;
                v[n] = val;
                n += 1;
            }
        }
        // Errors here mean an index outside the global range: a broken invariant of the DOF map.
        self.set_values(&r[..n], &v[..n], true)
            .expect("VecSetValues with a valid DOF index");
    }
}

impl MatSink for Mat {
    fn add(&mut self, rows: &[i32], cols: &[i32], vals: &[f64]) {
        self.add_values(rows, cols, vals)
            .expect("MatSetValues within the preallocated pattern");
    }
}

/// Adds the absolute values of the flow rows' residual contributions, as [`LocalVecSink`] adds
/// values: the scale against which the local balance of each cell (accumulation, fluxes,
/// sources) is measured. It takes no displacement rows, so the residual skips the mechanics.
struct AbsFlowSink<'a>(LocalVecSink<'a>);

impl VecSink for AbsFlowSink<'_> {
    fn add(&mut self, rows: &[i32], vals: &[f64]) {
        for (&r, &v) in rows.iter().zip(vals) {
            self.0.add_one(r, v.abs());
        }
    }
    fn takes_displacement_rows(&self) -> bool {
        false
    }
}

/// A [`VecSink`] that adds the entries of this rank's rows (from global row `lo`, as many as
/// `data` holds) straight into the vector's local array, and keeps the other ranks' entries, in
/// call order, for one `VecSetValues` afterwards; negative rows (Dirichlet) are dropped. The sums
/// are those of `VecSetValues` of every call, in the same order, without its cost per call.
struct LocalVecSink<'a> {
    lo: i32,
    data: &'a mut [f64],
    remote: &'a mut Vec<(i32, f64)>,
}

impl LocalVecSink<'_> {
    #[inline]
    fn add_one(&mut self, r: i32, v: f64) {
        if r < 0 {
            return;
        }
        // Rows below `lo` wrap to large indices: outside `data` like those past its end.
        match self.data.get_mut(r.wrapping_sub(self.lo) as u32 as usize) {
            Some(x) => *x += v,
            None => self.remote.push((r, v)),
        }
    }
}

impl VecSink for LocalVecSink<'_> {
    fn add(&mut self, rows: &[i32], vals: &[f64]) {
        for (&r, &v) in rows.iter().zip(vals) {
            self.add_one(r, v);
        }
    }
}

/// Adds to `v` what `fill` gives a [`LocalVecSink`] on `v`'s local array: when `fill` succeeds,
/// the other ranks' rows the sink kept go in with one `VecSetValues` (`remote` is scratch that
/// keeps its memory between calls). `v` still needs assembling.
fn fill_locally<E>(
    v: &mut Vector,
    remote: &mut Vec<(i32, f64)>,
    fill: impl FnOnce(LocalVecSink<'_>) -> Result<(), E>,
) -> petsc::Result<Result<(), E>> {
    remote.clear();
    let (lo, _) = v.ownership_range()?;
    let filled = {
        let mut data = v.view_mut()?;
        fill(LocalVecSink {
            lo: lo as i32,
            data: &mut data,
            remote,
        })
    };
    if filled.is_ok() {
        let (rows, vals): (Vec<i32>, Vec<f64>) = remote.iter().copied().unzip();
        v.set_values(&rows, &vals, true)?;
    }
    Ok(filled)
}

/// Adds `|J_ij| |x_j|` of every Jacobian entry to row i of a vector: `(|J| |x|)_i`, the size of
/// the change of residual i that a relative perturbation of the state by one unit round-off
/// (times 1/eps) can cause. `x` is looked up by global column in the rank's local layout.
struct AbsJacobianTimesState<'a> {
    out: &'a mut Vector,
    x: std::collections::HashMap<i32, f64>,
}

impl MatSink for AbsJacobianTimesState<'_> {
    fn add(&mut self, rows: &[i32], cols: &[i32], vals: &[f64]) {
        let xc: Vec<f64> = cols
            .iter()
            .map(|c| self.x.get(c).map_or(0.0, |v| v.abs()))
            .collect();
        let sums: Vec<f64> = (0..rows.len())
            .map(|a| {
                (0..cols.len())
                    .map(|b| vals[a * cols.len() + b].abs() * xc[b])
                    .sum()
            })
            .collect();
        VecSink::add(self.out, rows, &sums);
    }
}

/// Local mass balance at the state `x_local` (the residual `f` already evaluated at it), over this
/// rank's pressure rows (matrix and fracture cells), each row `i` a cell with residual `R_i`
/// (accumulation + fluxes - sources) and terms `r_ik` (storage and Biot change apart, each flux,
/// each source), `S_i = sum_k |r_ik|`, `Q_i = eps (|J| |x|)_i` the change of `R_i` that rounding
/// the state to double precision alone can cause (eps = 2.2e-16), computed only `with_floor` (it
/// costs a Jacobian evaluation; otherwise `floor` and `explained` stay 0). See [`MassBalance`].
/// Rows whose terms are all zero are skipped. All zero without flow.
pub fn local_mass_balance(
    system: &System,
    x_local: &[f64],
    step: &StepState,
    f: &Vector,
    scratch: &mut Vector,
    with_floor: bool,
) -> petsc::Result<MassBalance> {
    let mut mb = MassBalance::default();
    if system.flow.is_none() {
        return Ok(mb);
    }
    let info = StepInfo {
        dt: step.dt,
        time: step.time,
    };
    scratch.set_all(0.0)?;
    let _ = fill_locally(scratch, &mut Vec::new(), |sink| {
        // A domain error leaves the sums made so far (the state is a converged one).
        let _ = system.residual(x_local, &step.x_old, info, &mut AbsFlowSink(sink));
        Ok::<(), ()>(())
    })?;
    scratch.assemble()?;
    // |J| |x| only with the floor (`with_floor` is the same on every rank: the assembly is
    // collective); without it Q_i is 0.
    let jx = if with_floor {
        let mut jx = scratch.duplicate()?;
        jx.set_all(0.0)?;
        system.jacobian(
            x_local,
            info,
            &mut AbsJacobianTimesState {
                out: &mut jx,
                x: system
                    .layout
                    .global
                    .iter()
                    .copied()
                    .zip(x_local.iter().copied())
                    .collect(),
            },
        );
        jx.assemble()?;
        Some(jx)
    } else {
        None
    };
    let (lo, _) = f.ownership_range()?;
    let (p0, np) = system.dofs.p_range_of(system.range);
    let (f0, nf) = system.dofs.pf_range_of(system.range);
    let fv = f.view()?;
    let av = scratch.view()?;
    let qv = jx.as_ref().map(|v| v.view()).transpose()?;
    for i in (p0..p0 + np).chain(f0..f0 + nf) {
        let q = qv.as_ref().map_or(0.0, |q| f64::EPSILON * q[i - lo]);
        let (r, a) = (fv[i - lo].abs(), av[i - lo]);
        mb.max_residual = mb.max_residual.max(r);
        mb.max_scale = mb.max_scale.max(a);
        if a > 0.0 {
            mb.per_cell = mb.per_cell.max(r / a);
            mb.floor = mb.floor.max(q / a);
            if with_floor {
                mb.explained = mb.explained.max(r / (MASS_BALANCE_TARGET * a + q));
            }
            if r > MASS_BALANCE_TARGET * a {
                mb.cells_above_target += 1;
            }
        }
    }
    Ok(mb)
}

/// The relative local mass balance the issue asks for, `|R_i| <= 1e-12 S_i`.
pub const MASS_BALANCE_TARGET: f64 = 1e-12;

/// Result of [`local_mass_balance`] on one rank (maxima over its cells).
#[derive(Clone, Copy, Debug, Default)]
pub struct MassBalance {
    /// `max_i |R_i| / S_i`: the relative imbalance of the worst cell.
    pub per_cell: f64,
    /// `max_i Q_i / S_i`: the relative imbalance that double-precision pressures alone can cause
    /// (large where a huge transmissibility carries a small flux, or pressures are large and
    /// their differences small).
    pub floor: f64,
    /// `max_i |R_i| / (1e-12 S_i + Q_i)`: at most 1 when every cell balances to 1e-12 or to the
    /// resolution of its pressures.
    pub explained: f64,
    /// Cells with `|R_i| > 1e-12 S_i`.
    pub cells_above_target: u64,
    /// `max_i |R_i|` and `max_i S_i`, for the global figure `max |R| / max S`.
    pub max_residual: f64,
    pub max_scale: f64,
}

/// Time spent in callbacks (s) and counts, shared with the driver.
#[derive(Default, Debug, Clone)]
pub struct CallbackStats {
    pub residual_time: f64,
    pub jacobian_time: f64,
    pub residual_evals: usize,
    pub jacobian_assemblies: usize,
}

/// Gathers the values a rank reads (its ghosted local layout) from a distributed vector.
pub struct Gather {
    scatter: Scatter,
    pub local: Vector,
}

impl Gather {
    pub fn new<C: mpi::traits::AsRaw<Raw = mpi::ffi::MPI_Comm>>(
        selfcomm: &C,
        global_indices: &[i32],
        x: &Vector,
    ) -> petsc::Result<Gather> {
        let is = IndexSet::general(selfcomm, global_indices)?;
        let local = Vector::seq(selfcomm, global_indices.len())?;
        let scatter = Scatter::create(x, &is, &local)?;
        Ok(Gather { scatter, local })
    }

    /// Scatters x into the local array and returns a copy.
    pub fn values(&mut self, x: &Vector) -> petsc::Result<Vec<f64>> {
        self.scatter.forward(x, &mut self.local)?;
        Ok(self.local.view()?.to_vec())
    }
}

/// What changes from one time step to the next: the step length and the old state (local layout).
#[derive(Default, Debug, Clone)]
pub struct StepState {
    pub dt: f64,
    /// Time at the end of the step.
    pub time: f64,
    pub x_old: Vec<f64>,
    /// Owned rows with a unit diagonal and residual x - g at this step: (global index, g).
    pub dirichlet: Vec<(i32, f64)>,
}

/// SNES callbacks of a [`System`].
pub struct Callbacks<'a> {
    pub system: &'a System<'a>,
    gather: Gather,
    step: Rc<RefCell<StepState>>,
    first: usize,
    /// The Jacobian depends only on the step length (linear scene): reassemble only when it changes.
    pub linear: bool,
    assembled_dt: Option<f64>,
    pub stats: Rc<RefCell<CallbackStats>>,
    event_residual: petsc::Event,
    event_jacobian: petsc::Event,
    /// Fixed-stress Schur-complement preconditioning matrix of the "p" split and the coefficient
    /// b^2 / K_dr (1/Pa) of its extra diagonal, rebuilt with the Jacobian.
    pub schur_pre: Option<(Mat, f64)>,
    /// How the Jacobian is assembled, chosen at the first assembly ([`Callbacks::choose_assembly`]).
    assembly: Option<Assembly>,
    /// Fixed-stress extra diagonal: "p"-split rows of the owned cells and their values.
    fs_diagonal: (Vec<i32>, Vec<f64>),
    /// Residual entries of other ranks' rows (kept between calls for their memory).
    remote_residual: Vec<(i32, f64)>,
}

/// What an assembly evaluates: the Jacobian of `system` at `x` for `step`, with a unit diagonal
/// on the (Dirichlet) rows `dirichlet`.
pub struct JacobianInput<'a, 's> {
    pub system: &'a System<'s>,
    pub x: &'a [f64],
    pub step: StepInfo,
    pub dirichlet: &'a [i32],
}

impl JacobianInput<'_, '_> {
    /// Feeds every entry to `sink`, Jacobian first, then the unit diagonals.
    pub fn evaluate(&self, sink: &mut dyn MatSink) {
        self.system.jacobian(self.x, self.step, sink);
        for &g in self.dirichlet {
            sink.add(&[g], &[g], &[1.0]);
        }
    }
}

/// The ways to assemble the Jacobian.
enum Assembly {
    /// `MatSetValues` every time.
    SetValues,
    /// PETSc's coordinate interface ([`coo`]).
    Coo(coo::CooAssembly),
    /// Straight into PETSc's storage once a `MatSetValues` assembly gave the pattern ([`direct`]).
    Direct(direct::DirectAssembly),
}

/// Adds the pressure-pressure entries of a Jacobian into a matrix numbered like the "p" split,
/// and, with `jac`, every entry into the Jacobian too (one evaluation fills both).
struct PSplitSink<'a> {
    mat: &'a mut Mat,
    dofs: &'a crate::dof::DofMap,
    jac: Option<&'a mut Mat>,
}

impl MatSink for PSplitSink<'_> {
    fn add(&mut self, rows: &[i32], cols: &[i32], vals: &[f64]) {
        if let Some(j) = &mut self.jac {
            MatSink::add(*j, rows, cols, vals);
        }
        const N: usize = 16;
        if rows.len() > N || cols.len() > N {
            let map = |g: &[i32]| -> Vec<i32> {
                g.iter().map(|&g| self.dofs.p_split_of_global(g)).collect()
            };
            let (r, c) = (map(rows), map(cols));
            if r.iter().any(|&x| x >= 0) && c.iter().any(|&x| x >= 0) {
                self.mat
                    .add_values(&r, &c, vals)
                    .expect("MatSetValues within the p-split pattern");
            }
            return;
        }
        let (mut r, mut c) = ([-1i32; N], [-1i32; N]);
        let mut any = false;
        for (o, &g) in r.iter_mut().zip(rows) {
            *o = self.dofs.p_split_of_global(g);
            any |= *o >= 0;
        }
        if !any {
            return;
        }
        any = false;
        for (o, &g) in c.iter_mut().zip(cols) {
            *o = self.dofs.p_split_of_global(g);
            any |= *o >= 0;
        }
        if any {
            self.mat
                .add_values(&r[..rows.len()], &c[..cols.len()], vals)
                .expect("MatSetValues within the p-split pattern");
        }
    }
}

impl<'a> Callbacks<'a> {
    pub fn new<C: mpi::traits::AsRaw<Raw = mpi::ffi::MPI_Comm>>(
        selfcomm: &C,
        system: &'a System<'a>,
        x: &Vector,
        linear: bool,
        step: Rc<RefCell<StepState>>,
        stats: Rc<RefCell<CallbackStats>>,
    ) -> petsc::Result<Self> {
        let gather = Gather::new(selfcomm, &system.layout.global, x)?;
        let first = x.ownership_range()?.0;
        Ok(Callbacks {
            system,
            gather,
            step,
            first,
            linear,
            assembled_dt: None,
            stats,
            event_residual: petsc::Event::register("FpResidual")?,
            event_jacobian: petsc::Event::register("FpJacobian")?,
            schur_pre: None,
            assembly: None,
            fs_diagonal: (Vec::new(), Vec::new()),
            remote_residual: Vec::new(),
        })
    }
}

impl Callbacks<'_> {
    /// Direct assembly ([`direct`]), COO ([`coo`]) or `MatSetValues`. Direct and COO need both
    /// matrices of type `seqaij` or `mpiaij`; then `-fp_assembly_coo` asks for COO,
    /// `-fp_assembly_setvalues` for `MatSetValues` every time, and by default the assembly is
    /// direct: the first one with `MatSetValues`, which fixes the pattern, every later one into
    /// PETSc's storage (measured, docs/performance.md: a direct assembly costs a fraction of a
    /// `MatSetValues` one and needs no recording, so it pays from the second assembly, in linear
    /// and nonlinear scenes alike). Also fills the fixed-stress extra diagonal.
    fn choose_assembly(&mut self, jac: &Mat) -> petsc::Result<Assembly> {
        if let (Some((_, coef)), Some(f)) = (&self.schur_pre, &self.system.flow) {
            if self.fs_diagonal.0.is_empty() {
                self.fs_diagonal = self
                    .system
                    .cells
                    .iter()
                    .map(|&c| {
                        let v = f.row_scale * *coef * f.tpfa.cell_volumes[c as usize];
                        (self.system.dofs.p_split(c), v)
                    })
                    .unzip();
            }
        }
        let mut supported = coo::coo_supported(&jac.type_name()?);
        if let Some((sp, _)) = &self.schur_pre {
            supported &= coo::coo_supported(&sp.type_name()?);
        }
        if !supported || Options::has("-fp_assembly_setvalues")? {
            return Ok(Assembly::SetValues);
        }
        if Options::has("-fp_assembly_coo")? {
            return Ok(Assembly::Coo(coo::CooAssembly::new(Options::has(
                "-fp_assembly_coo_rebuild",
            )?)));
        }
        Ok(Assembly::Direct(direct::DirectAssembly::new(
            Options::has("-fp_assembly_direct_search")?,
            !first_assembly_makes_pattern()?,
            self.system.displacement_rows_constant() && !Options::has("-fp_assembly_all_rows")?,
            !Options::has("-fp_assembly_no_pairs")?,
        )?))
    }

    /// One assembly the way `assembly` says. Direct assembly goes through `MatSetValues` until
    /// the Jacobian has its pattern (is assembled), and switches the run to COO when an entry
    /// falls outside that pattern.
    fn assemble_by(
        &mut self,
        assembly: &mut Assembly,
        xl: &[f64],
        info: StepInfo,
        jac: &mut Mat,
    ) -> petsc::Result<()> {
        match assembly {
            Assembly::SetValues => return self.assemble_set_values(xl, info, jac),
            Assembly::Direct(d) if d.first_by_set_values && !jac.is_assembled()? => {
                return self.assemble_set_values(xl, info, jac)
            }
            _ => {}
        }
        let dirichlet: Vec<i32> = self.step.borrow().dirichlet.iter().map(|d| d.0).collect();
        let input = JacobianInput {
            system: self.system,
            x: xl,
            step: info,
            dirichlet: &dirichlet,
        };
        let world = mpi::topology::SimpleCommunicator::world();
        let mut fs = self
            .schur_pre
            .as_mut()
            .map(|(sp, _)| (sp, &self.fs_diagonal.0[..], &self.fs_diagonal.1[..]));
        if let Assembly::Direct(d) = assembly {
            let fs_direct = fs.as_mut().map(|(sp, r, v)| (&mut **sp, *r, *v));
            if d.assemble(&input, jac, fs_direct, &world)? == direct::Outcome::Assembled {
                return Ok(());
            }
            *assembly = Assembly::Coo(coo::CooAssembly::new(false));
        }
        if let Assembly::Coo(c) = assembly {
            c.assemble(&input, jac, fs, &world)?;
        }
        Ok(())
    }

    /// The `MatSetValues` assembly: Jacobian and, in the same pass, the fixed-stress matrix; then
    /// the unit Dirichlet diagonals and the fixed-stress extra diagonal.
    fn assemble_set_values(
        &mut self,
        xl: &[f64],
        info: StepInfo,
        jac: &mut Mat,
    ) -> petsc::Result<()> {
        jac.zero_entries()?;
        match &mut self.schur_pre {
            Some((sp, _)) => {
                sp.zero_entries()?;
                self.system.jacobian(
                    xl,
                    info,
                    &mut PSplitSink {
                        mat: sp,
                        dofs: self.system.dofs,
                        jac: Some(jac),
                    },
                );
                for (&i, &v) in self.fs_diagonal.0.iter().zip(&self.fs_diagonal.1) {
                    sp.add_values(&[i], &[i], &[v])?;
                }
                sp.assemble()?;
            }
            None => self.system.jacobian(xl, info, jac),
        }
        for &(g, _) in &self.step.borrow().dirichlet {
            jac.add_values(&[g], &[g], &[1.0])?;
        }
        jac.assemble()?;
        Ok(())
    }
}

fn fatal(e: petsc::PetscError) -> CallbackError {
    CallbackError::Fatal(e.to_string())
}

impl SnesCallbacks for Callbacks<'_> {
    fn residual(&mut self, x: &Vector, f: &mut Vector) -> Result<(), CallbackError> {
        let t0 = Instant::now();
        self.event_residual.begin().map_err(fatal)?;
        let xl = self.gather.values(x).map_err(fatal)?;
        if let Some(i) = xl.iter().position(|v| !v.is_finite()) {
            return Err(CallbackError::Domain(format!(
                "non-finite value in the state (global DOF {})",
                self.system.layout.global[i]
            )));
        }
        f.set_all(0.0).map_err(fatal)?;
        let mut remote = std::mem::take(&mut self.remote_residual);
        {
            let st = self.step.borrow();
            let info = StepInfo {
                dt: st.dt,
                time: st.time,
            };
            fill_locally(f, &mut remote, |mut sink| {
                self.system.residual(&xl, &st.x_old, info, &mut sink)
            })
            .map_err(fatal)?
            .map_err(|e| CallbackError::Domain(e.0))?;
        }
        self.remote_residual = remote;
        f.assemble().map_err(fatal)?;
        {
            let xv = x.view().map_err(fatal)?;
            let mut fv = f.view_mut().map_err(fatal)?;
            for &(g, val) in &self.step.borrow().dirichlet {
                let i = g as usize - self.first;
                fv[i] = xv[i] - val;
            }
        }
        self.event_residual.end().map_err(fatal)?;
        let mut s = self.stats.borrow_mut();
        s.residual_time += t0.elapsed().as_secs_f64();
        s.residual_evals += 1;
        Ok(())
    }

    fn jacobian(&mut self, x: &Vector, jac: &mut Mat) -> Result<(), CallbackError> {
        let (dt, time) = {
            let st = self.step.borrow();
            (st.dt, st.time)
        };
        if self.linear && self.assembled_dt == Some(dt) {
            // Nothing changed: leave the matrix untouched so its state (and the preconditioner) is reused.
            return Ok(());
        }
        let t0 = Instant::now();
        self.event_jacobian.begin().map_err(fatal)?;
        let xl = self.gather.values(x).map_err(fatal)?;
        let info = StepInfo { dt, time };
        let mut assembly = match self.assembly.take() {
            Some(a) => a,
            None => self.choose_assembly(jac).map_err(fatal)?,
        };
        let assembled = self.assemble_by(&mut assembly, &xl, info, jac);
        if let (Assembly::Direct(d), true) =
            (&mut assembly, self.linear && self.system.flow.is_none())
        {
            // A linear scene without flow is one static step: its Jacobian is not assembled again.
            d.release_positions();
        }
        self.assembly = Some(assembly);
        assembled.map_err(fatal)?;
        self.event_jacobian.end().map_err(fatal)?;
        self.assembled_dt = Some(dt);
        let mut s = self.stats.borrow_mut();
        s.jacobian_time += t0.elapsed().as_secs_f64();
        s.jacobian_assemblies += 1;
        Ok(())
    }
}

/// Whether the first Jacobian assembly creates the Jacobian and the fixed-stress matrix on a
/// pattern of its own (`DirectAssembly::create` in [`direct`]); they then need no
/// preallocation. It takes direct assembly (no `-fp_assembly_setvalues` or `-fp_assembly_coo`)
/// and both matrices of an AIJ type (`-mat_type` and `-fs_mat_type` absent, `aij`, `seqaij` or
/// `mpiaij`; [`Callbacks::choose_assembly`] decides from the types the matrices got, which these
/// options give); `-fp_assembly_first_setvalues` says no. Also in a linear scene without flow,
/// which assembles once (or once per step length): since the twin rows of [`csr`], making the
/// pattern there costs less than `MatSetValues` into the mesh graph's exact preallocation plus
/// that preallocation (`FpJacobian` plus set-up 1.79 to 1.99 s against 2.04 to 2.14 s at 1.1M
/// triangles, docs/performance.md).
pub fn first_assembly_makes_pattern() -> petsc::Result<bool> {
    for key in [
        "-fp_assembly_setvalues",
        "-fp_assembly_coo",
        "-fp_assembly_first_setvalues",
    ] {
        if Options::has(key)? {
            return Ok(false);
        }
    }
    for key in ["-mat_type", "-fs_mat_type"] {
        if let Some(t) = Options::get_string(key)? {
            if !matches!(t.as_str(), "aij" | "seqaij" | "mpiaij") {
                return Ok(false);
            }
        }
    }
    Ok(true)
}

/// A PETSc option holding a number >= 0, `default` when absent; a bad value is an error naming
/// the option and the value.
pub fn option_f64(key: &str, default: f64) -> Result<f64, String> {
    match Options::get_string(key).map_err(|e| e.to_string())? {
        None => Ok(default),
        Some(v) => match v.trim().parse::<f64>() {
            Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
            _ => Err(format!(
                "PETSc option {key}: `{v}` is not a number >= 0; give e.g. {key} {default}"
            )),
        },
    }
}

/// A PETSc option holding a whole number >= `min`, `default` when absent.
pub fn option_usize(key: &str, default: usize, min: usize) -> Result<usize, String> {
    match Options::get_string(key).map_err(|e| e.to_string())? {
        None => Ok(default),
        Some(v) => match v.trim().parse::<usize>() {
            Ok(n) if n >= min => Ok(n),
            _ => Err(format!(
                "PETSc option {key}: `{v}` is not a whole number >= {min}; give e.g. {key} {default}"
            )),
        },
    }
}

/// A PETSc on/off option (`1`, `true`, `yes`, `on` or no value; `0`, `false`, `no`, `off`),
/// `default` when absent. A bad value is an error: "is not 0 or 1; give `hint`".
pub fn option_switch(key: &str, default: bool, hint: &str) -> Result<bool, String> {
    match Options::get_string(key).map_err(|e| e.to_string())? {
        None => Ok(default),
        Some(v) => match v.trim() {
            "" | "1" | "true" | "yes" | "on" => Ok(true),
            "0" | "false" | "no" | "off" => Ok(false),
            _ => Err(format!(
                "PETSc option {key}: `{v}` is not 0 or 1; give {hint}"
            )),
        },
    }
}

/// Applies a recipe's options as defaults (the user's options win).
pub fn apply_recipe(name: &str) -> Result<(), String> {
    let text = recipe(name).ok_or_else(|| format!("unknown solver recipe `{name}`"))?;
    Options::apply_defaults_text(text).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Owned rows are summed in place in call order; rows of other ranks (below and above the
    /// range) are kept in call order; negative (Dirichlet) rows are dropped.
    #[test]
    fn local_vec_sink_adds_owned_rows_and_keeps_the_others_in_order() {
        let mut data = vec![0.0; 3];
        let mut remote = Vec::new();
        let mut sink = LocalVecSink {
            lo: 10,
            data: &mut data,
            remote: &mut remote,
        };
        sink.add(&[10, 9, -1, 12], &[1.0, 2.0, 3.0, 4.0]);
        sink.add(&[13, 12, 0], &[5.0, 0.5, 6.0]);
        sink.add(&[11, 9], &[7.0, 8.0]);
        assert_eq!(data, [1.0, 7.0, 4.5]);
        assert_eq!(remote, [(9, 2.0), (13, 5.0), (0, 6.0), (9, 8.0)]);
    }

    /// The mass balance's sink adds sizes (|v|) the way [`LocalVecSink`] adds values, and takes
    /// no displacement rows.
    #[test]
    fn abs_flow_sink_adds_sizes_and_takes_no_displacement_rows() {
        let mut data = vec![0.0; 2];
        let mut remote = Vec::new();
        let mut sink = AbsFlowSink(LocalVecSink {
            lo: 4,
            data: &mut data,
            remote: &mut remote,
        });
        assert!(!sink.takes_displacement_rows());
        sink.add(&[4, 5, -1, 7], &[-1.0, 2.0, -3.0, -4.0]);
        sink.add(&[5, 3], &[-0.5, 6.0]);
        assert_eq!(data, [1.0, 2.5]);
        assert_eq!(remote, [(7, 4.0), (3, 6.0)]);
    }
}
