//! The PETSc objects of a run: the Jacobian with exact preallocation, the solution and residual
//! vectors with the initial state, the rigid-body near-null space, the SNES with its callbacks
//! and the named field splits "u" and "p" of coupled scenes.

use super::preallocation::{fracture_face_pairs, pressure_preallocation};
use super::recipes::{self, Choice};
use super::{CallbackStats, Callbacks, Gather, StepState};
use crate::error::{AppError, Reporter};
use crate::petsc::{compose_near_null_space, IndexSet, Mat, NullSpace, Options, Snes, Vector};
use crate::physics::flow::dfm::ConnKind;
use crate::scene::Discretization;
use crate::system::{preallocation, System};
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use std::cell::RefCell;
use std::rc::Rc;
use std::time::Instant;

/// The solver of a run, set up and ready for the time loop.
pub struct Solver<'a> {
    pub snes: Snes<'a>,
    /// The index sets of the field splits, alive as long as the SNES.
    _splits: Vec<IndexSet>,
    /// The solution and a residual vector.
    pub x: Vector,
    pub r: Vector,
    /// The ghosted local values of `x` that this rank's terms read.
    pub gather: Gather,
    pub stats: Rc<RefCell<CallbackStats>>,
    pub step_state: Rc<RefCell<StepState>>,
    /// Entries of `StepState::dirichlet` that follow a time-dependent exact solution:
    /// `(index, node, component)`.
    pub moving_bc: Vec<(usize, u32, usize)>,
    /// First global row of this rank.
    pub lo: usize,
    pub choice: Choice,
    _jacobian: Mat,
    _near_null: Option<NullSpace>,
    _schur_pre: Option<Mat>,
}

impl<'a> Solver<'a> {
    /// Chooses the recipe and builds the PETSc objects of `system` (collective).
    pub fn new(
        world: &SimpleCommunicator,
        disc: &Discretization,
        system: &'a System<'a>,
        rep: &Reporter,
    ) -> Result<Solver<'a>, AppError> {
        let choice = recipes::configure(system, rep)?;
        let rank = world.rank() as usize;
        let dofs = &disc.dofs;
        let (mech_on, flow_on) = (dofs.fields.displacement, dofs.fields.pressure);
        let (lo, hi) = dofs.range(rank);
        let nlocal = hi - lo;
        let bs = if mech_on && !flow_on { 2 } else { 1 };
        let fracture_pairs = fracture_pairs(system);
        // The first direct assembly creates the matrices on a pattern of its own
        // (`solver::direct`): they need no preallocation from the mesh graph then.
        let direct =
            super::first_assembly_makes_pattern().map_err(|e| AppError::Run(e.to_string()))?;
        let replaced = |kind: &str| direct && super::coo::coo_supported(kind);
        let mut jac = Mat::new_square(world, "", nlocal, bs, |kind| {
            if replaced(kind) {
                return (vec![0; nlocal / bs], vec![0; nlocal / bs]);
            }
            let mut extra_pairs = fracture_pairs.clone();
            if let Some(fm) = &system.fmech {
                extra_pairs.extend(fracture_face_pairs(system, fm, dofs));
            }
            preallocation(
                disc.mesh(),
                dofs,
                system.flow.as_ref().map(|f| &f.tpfa),
                rank,
                bs,
                &extra_pairs,
            )
        })?;
        let mut x = Vector::mpi(world, nlocal)?;
        if bs == 2 {
            x.set_block_size(2)?;
        }
        let r = x.duplicate()?;
        let mut near_null = None;
        if mech_on {
            let ns = rigid_body_modes(world, disc, rank)?;
            if !flow_on {
                jac.set_near_null_space(&ns)?;
            }
            near_null = Some(ns);
        }
        let (owned_dirichlet, moving_bc) = initial_state(&mut x, disc, rank)?;
        let stats = Rc::new(RefCell::new(CallbackStats::default()));
        let step_state = Rc::new(RefCell::new(StepState::default()));
        let self_comm = SimpleCommunicator::self_comm();
        let gather = Gather::new(&self_comm, &system.layout.global, &x)?;
        step_state.borrow_mut().dirichlet = owned_dirichlet.clone();
        let mut callbacks = Callbacks::new(
            &self_comm,
            system,
            &x,
            !choice.nonlinear,
            step_state.clone(),
            stats.clone(),
        )?;
        // Fixed-stress preconditioning matrix of the Schur complement of the "p" split.
        let mut schur_pre = None;
        if let Some((sp, coef)) =
            fixed_stress_matrix(world, disc, system, &fracture_pairs, &replaced)?
        {
            schur_pre = Some(sp.share()?);
            callbacks.schur_pre = Some((sp, coef));
        }
        install_preconditioner_data(world, disc, system, choice.frame_band)?;
        let mut snes = Snes::new(world, "", Box::new(callbacks), &r, &jac)?;
        snes.set_from_options()?;
        let splits = field_splits(
            world,
            &snes,
            disc,
            rank,
            near_null.as_ref(),
            schur_pre.as_ref(),
        )?;
        Ok(Solver {
            snes,
            _splits: splits,
            x,
            r,
            gather,
            stats,
            step_state,
            moving_bc,
            lo,
            choice,
            _jacobian: jac,
            _near_null: near_null,
            _schur_pre: schur_pre,
        })
    }
}

/// The DFM pairs of the flow (global DOFs): matrix-fracture and fracture-fracture connections and
/// the diagonal of every fracture cell.
fn fracture_pairs(system: &System) -> Vec<[i32; 2]> {
    let dofs = system.dofs;
    match system.flow.as_ref().and_then(|f| f.fractures.as_ref()) {
        Some(fr) => fr
            .dfm
            .connections
            .iter()
            .map(|c| match c.kind {
                ConnKind::MatrixFracture => [dofs.p(c.a), dofs.pf(c.b)],
                ConnKind::FractureFracture => [dofs.pf(c.a), dofs.pf(c.b)],
            })
            .chain((0..dofs.num_fracture_dofs() as u32).map(|f| [dofs.pf(f), dofs.pf(f)]))
            .collect(),
        None => Vec::new(),
    }
}

/// The rigid-body modes of the displacements (from the owned nodes' coordinates; plates at the
/// mean of their nodes), for AMG.
fn rigid_body_modes(
    world: &SimpleCommunicator,
    disc: &Discretization,
    rank: usize,
) -> Result<NullSpace, AppError> {
    let (mesh, dofs) = (disc.mesh(), &disc.dofs);
    let (u_first, u_count) = dofs.u_range(rank);
    let mut coords = Vector::mpi(world, u_count)?;
    coords.set_block_size(2)?;
    {
        let mut cv = coords.view_mut()?;
        for v in disc.part.owned_nodes(rank) {
            for c in 0..2 {
                let g = dofs.u(v, c) as usize;
                if g >= u_first && g < u_first + u_count && dofs.u(v, 0) as usize + c == g {
                    cv[g - u_first] = mesh.points[v as usize][c];
                }
            }
        }
        if rank == 0 {
            for (k, pl) in disc.plates.iter().enumerate() {
                let n = pl.nodes.len().max(1) as f64;
                let cx = pl
                    .nodes
                    .iter()
                    .map(|&v| mesh.points[v as usize][0])
                    .sum::<f64>()
                    / n;
                let cy = pl
                    .nodes
                    .iter()
                    .map(|&v| mesh.points[v as usize][1])
                    .sum::<f64>()
                    / n;
                let g = dofs.plate_dof(k) as usize - pl.comp - u_first;
                cv[g] = cx;
                cv[g + 1] = cy;
            }
        }
    }
    Ok(NullSpace::rigid_body(&coords)?)
}

/// Dirichlet rows of this rank.
type OwnedDirichlet = Vec<(i32, f64)>;
/// Entries of [`OwnedDirichlet`] that follow a time-dependent exact solution: (index, node, comp).
type MovingBc = Vec<(usize, u32, usize)>;

/// The initial state in `x`: prescribed displacements, initial pressure. Returns this rank's
/// Dirichlet rows `(global row, value)` and those that move with time.
fn initial_state(
    x: &mut Vector,
    disc: &Discretization,
    rank: usize,
) -> Result<(OwnedDirichlet, MovingBc), AppError> {
    let dofs = &disc.dofs;
    let lo = dofs.range(rank).0;
    let (p_first, p_count) = dofs.p_range(rank);
    let mut owned_dirichlet = Vec::new();
    let mut moving_bc: Vec<(usize, u32, usize)> = Vec::new();
    let time_dependent_bc = disc
        .exact
        .as_ref()
        .is_some_and(|e| e.time_dependent_boundary());
    let mut xv = x.view_mut()?;
    xv.iter_mut().for_each(|v| *v = 0.0);
    if let Some(dir) = &disc.dirichlet {
        for v in disc.part.owned_nodes(rank) {
            for c in 0..2 {
                if let Some(g) = dir[2 * v as usize + c] {
                    let gi = dofs.u(v, c);
                    owned_dirichlet.push((gi, g));
                    xv[gi as usize - lo] = g;
                    if time_dependent_bc && disc.dirichlet_exact[2 * v as usize + c] {
                        moving_bc.push((owned_dirichlet.len() - 1, v, c));
                    }
                }
            }
        }
    }
    for g in dofs.extra_diagonal(rank) {
        owned_dirichlet.push((g, 0.0));
    }
    let (pf_first, nf_local) = dofs.pf_range(rank);
    for i in (0..p_count)
        .map(|i| p_first + i)
        .chain(pf_first..pf_first + nf_local)
    {
        xv[i - lo] = disc.p0;
    }
    Ok((owned_dirichlet, moving_bc))
}

/// Fixed-stress preconditioning matrix for the Schur complement of the "p" split and its
/// coefficient: A_pp + b^2 / K_dr |cell| (K_dr = lambda + mu, the plane-strain drained bulk
/// modulus), unless the user chose another Schur preconditioner.
fn fixed_stress_matrix(
    world: &SimpleCommunicator,
    disc: &Discretization,
    system: &System,
    fracture_pairs: &[[i32; 2]],
    replaced: &dyn Fn(&str) -> bool,
) -> Result<Option<(Mat, f64)>, AppError> {
    let dofs = &disc.dofs;
    let rank = world.rank() as usize;
    let (mech_on, flow_on) = (dofs.fields.displacement, dofs.fields.pressure);
    let schur = Options::get_string("-pc_fieldsplit_type")?.as_deref() == Some("schur");
    if !(mech_on && flow_on && schur && !Options::has("-pc_fieldsplit_schur_precondition")?) {
        return Ok(None);
    }
    let d = disc.d.expect("mechanics");
    let k_dr = 0.5 * (d[(0, 0)] + d[(0, 1)]);
    let coef = fixed_stress_scale()? * disc.biot * disc.biot / k_dr;
    let n = dofs.p_range(rank).1 + dofs.pf_range(rank).1;
    let sp = Mat::new_square(world, "fs_", n, 1, |kind| {
        if replaced(kind) {
            return (vec![0; n], vec![0; n]);
        }
        let tpfa = &system.flow.as_ref().expect("flow").tpfa;
        pressure_preallocation(tpfa, dofs, rank, fracture_pairs)
    })?;
    Ok(Some((sp, coef)))
}

/// The mesh data of the PC types fpframe and fpsa, when some option asks for them.
fn install_preconditioner_data(
    world: &SimpleCommunicator,
    disc: &Discretization,
    system: &System,
    frame_band: usize,
) -> Result<(), AppError> {
    let rank = world.rank() as usize;
    let (mesh, dofs, part) = (disc.mesh(), &disc.dofs, &disc.part);
    let fpframe_named = Options::names_pc_type("fpframe")?;
    if let (Some(fm), true) = (&system.fmech, fpframe_named) {
        // The rotation of PC type fpframe (solver/frame.rs), in the numbering of the u DOFs, only
        // when some option (or `-fp_fracture_frame_pc 1`'s recipe) asks for that PC.
        let d = disc.dirichlet.as_deref();
        super::frame::install(world, mesh, fm, dofs, part, frame_band, d).map_err(AppError::Run)?;
    }
    if dofs.fields.displacement && Options::names_pc_type("fpsa")? {
        // The aggregates of PC type fpsa (solver/sa.rs), only when some option asks for that PC.
        let limits = super::sa::limits().map_err(AppError::Input)?;
        let t_sa = Instant::now();
        let sizes = super::sa::install(world, mesh, dofs, part, limits).map_err(AppError::Run)?;
        if rank == 0 && Options::has("-fp_sa_view")? {
            let t = t_sa.elapsed().as_secs_f64();
            println!("fpsa: unknowns per level {sizes:?}, aggregates built in {t:.3} s");
        }
    }
    Ok(())
}

/// The named field splits "u" (block size 2, with the rigid-body modes) and "p" (matrix and
/// fracture pressures) of a coupled scene, and the fixed-stress Schur preconditioner.
fn field_splits(
    world: &SimpleCommunicator,
    snes: &Snes,
    disc: &Discretization,
    rank: usize,
    near_null: Option<&NullSpace>,
    schur_pre: Option<&Mat>,
) -> Result<Vec<IndexSet>, AppError> {
    let dofs = &disc.dofs;
    if !(dofs.fields.displacement && dofs.fields.pressure) {
        return Ok(Vec::new());
    }
    let (u_first, u_count) = dofs.u_range(rank);
    let (p_first, p_count) = dofs.p_range(rank);
    let pc = snes.ksp()?.pc()?;
    let mut is_u = IndexSet::stride(world, u_count, u_first)?;
    is_u.set_block_size(2)?;
    if let Some(ns) = near_null {
        compose_near_null_space(&is_u, ns)?;
    }
    let is_p = IndexSet::stride(world, p_count + dofs.pf_range(rank).1, p_first)?;
    pc.field_split_set_is("u", &is_u)?;
    pc.field_split_set_is("p", &is_p)?;
    if let Some(sp) = schur_pre {
        pc.field_split_set_schur_pre_user(sp)?;
    }
    Ok(vec![is_u, is_p])
}

/// [`super::option_f64`], a bad value being an input error.
pub fn option_f64(key: &str, default: f64) -> Result<f64, AppError> {
    super::option_f64(key, default).map_err(AppError::Input)
}

/// Multiplier of the fixed-stress term b^2 / K_dr (PETSc option `-fp_fixed_stress_scale`, default 1).
fn fixed_stress_scale() -> Result<f64, AppError> {
    option_f64("-fp_fixed_stress_scale", 1.0)
}
