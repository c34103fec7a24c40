//! The mass balance of the flow rows: measured at every converged step (the largest per-cell
//! and global imbalance over the run), and refined in linear scenes by further solves from a
//! converged state whose flow rows balance worse than `-fp_mass_balance_tol`.

use super::driver::Timer;
use crate::error::AppError;
use crate::petsc::{Snes, Vector};
use crate::solver::{self, setup::option_f64, Gather, Solver};
use crate::system::System;
use mpi::collective::SystemOperation;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use std::collections::BTreeMap;

/// Default of `-fp_mass_balance_tol`: the global mass balance `max_i |R_i| / max_i S_i` of the
/// flow rows that a converged step of a linear scene is refined to. Above the round-off level of
/// the default cases (1e-10 to 5e-9), so that they never pay for it, and far below what a solve
/// that ignores the flow rows leaves (1.5e-2 on Terzaghi with a 1e8 s step).
pub const DEFAULT_BALANCE_TOL: f64 = 1e-8;

/// Mass-balance refinement of the run: steps refined, extra solves, worst balance after it.
#[derive(Default, Debug, Clone, Copy)]
pub struct Correction {
    pub steps: u64,
    pub solves: u64,
    /// Steps above the tolerance left alone because they were at the round-off of the unknowns.
    pub skipped: u64,
    pub worst: f64,
}

/// The largest imbalances over the run's steps.
#[derive(Default)]
pub struct Balance {
    pub per_cell: f64,
    pub global: f64,
    pub floor: f64,
    pub explained: f64,
    pub cells_above_target: u64,
}

/// The mass balance of a run: its controls and what it measured.
pub struct MassBalance {
    /// `-fp_mass_balance`: the full figures, with the resolution floor (a Jacobian per step).
    pub full: bool,
    /// `-fp_mass_balance_tol` and `-fp_mass_balance_corrections` of the refinement.
    pub tol: f64,
    pub max_corrections: usize,
    /// The balance at which a correction last gained less than a digit (the round-off level of
    /// the scene): later steps are refined only when they are well above it.
    floor: f64,
    pub corrections: Correction,
    pub measured: Balance,
}

impl MassBalance {
    /// The controls from the options database.
    pub fn from_options() -> Result<MassBalance, AppError> {
        let full = crate::petsc::Options::has("-fp_mass_balance")?;
        // Mass-balance refinement (linear scenes): a converged step whose flow rows balance worse
        // than max|R_i| / max S_i <= tol gets up to `corrections` further solves from its state.
        // Nonlinear scenes are left to Newton's own tolerances (a further Newton solve from a
        // converged state stops at once).
        let tol = option_f64("-fp_mass_balance_tol", DEFAULT_BALANCE_TOL)?;
        let max_corrections = option_f64("-fp_mass_balance_corrections", 3.0)? as usize;
        Ok(MassBalance {
            full,
            tol,
            max_corrections,
            floor: 0.0,
            corrections: Correction::default(),
            measured: Balance::default(),
        })
    }

    /// Refines a converged step (linear scenes with flow): further solves from `x` while the
    /// global balance is above the tolerance and improves by a digit or more. `it` is the step's
    /// (Newton, Krylov, residual norm), updated. Returns this rank's balance at the final state.
    pub fn refine(
        &mut self,
        world: &SimpleCommunicator,
        system: &System,
        solver: &mut Solver,
        timer: &mut Timer,
        backup: &mut Vector,
        it: &mut (usize, usize, f64),
    ) -> Result<Option<solver::MassBalance>, AppError> {
        if system.flow.is_none()
            || solver.choice.nonlinear
            || self.tol <= 0.0
            || self.max_corrections == 0
        {
            return Ok(None);
        }
        let Solver {
            snes,
            x,
            r,
            gather,
            step_state,
            ..
        } = solver;
        let mut mb = balance_at(system, gather, x, r, &step_state.borrow(), false)?;
        let (mut g, max_s) = global_balance(world, &mb);
        if g > self.tol.max(10.0 * self.floor) {
            // At the round-off of the unknowns already: remember it, do not solve again.
            let floor = rounding_floor(system, world, snes, x, r, max_s)?;
            if g <= 10.0 * floor {
                self.floor = self.floor.max(g);
                self.corrections.skipped += 1;
            }
        }
        let mut k = 0;
        while g > self.tol.max(10.0 * self.floor) && k < self.max_corrections {
            backup.copy_from(x)?;
            let (rep, rn) = timer.solve(snes, x, r)?;
            k += 1;
            let rep = rep?;
            self.corrections.solves += 1;
            it.0 += rep.newton_iterations;
            it.1 += rep.krylov_iterations;
            let next = if rep.converged && rn.is_finite() {
                let m = balance_at(system, gather, x, r, &step_state.borrow(), false)?;
                Some((global_balance(world, &m).0, m))
            } else {
                None
            };
            let Some((g_new, m_new)) = next.filter(|(g_new, _)| *g_new <= g) else {
                // Worse (or failed): keep the state before this correction.
                x.copy_from(backup)?;
                snes.residual_norm(x, r)?;
                self.floor = self.floor.max(g);
                break;
            };
            mb = m_new;
            it.2 = rn;
            let stalled = g_new > 0.1 * g;
            g = g_new;
            if stalled {
                // Less than a digit gained: the balance is at the round-off of the scene.
                self.floor = self.floor.max(g);
                break;
            }
        }
        if k > 0 {
            self.corrections.steps += 1;
        }
        self.corrections.worst = self.corrections.worst.max(g);
        Ok(Some(mb))
    }

    /// The run's mass-balance figures as quantities of `summary.json`: the measured balance
    /// (flow-only scenes, or with `-fp_mass_balance`) and the refinement's (linear flow scenes).
    pub fn record_into(
        &self,
        qoi: &mut BTreeMap<String, f64>,
        mech_on: bool,
        flow_on: bool,
        nonlinear: bool,
    ) {
        if flow_on && (self.full || !mech_on) {
            let mb = &self.measured;
            let full = [
                ("mass_balance_floor_rel", mb.floor),
                ("mass_balance_explained", mb.explained),
            ];
            for (key, v) in [
                ("mass_balance_max_rel", mb.per_cell),
                ("mass_balance_global_rel", mb.global),
                (
                    "mass_balance_cells_above_1e-12",
                    mb.cells_above_target as f64,
                ),
            ]
            .into_iter()
            .chain(full.into_iter().filter(|_| self.full))
            {
                qoi.insert(key.into(), v);
            }
        }
        if flow_on && !nonlinear && self.tol > 0.0 {
            // Mass-balance refinement (`-fp_mass_balance_tol`): how often it acted, and the worst
            // global balance of the flow rows after it over the steps.
            let c = &self.corrections;
            for (key, v) in [
                ("mass_balance_refined_steps", c.steps as f64),
                ("mass_balance_refinement_solves", c.solves as f64),
                ("mass_balance_at_round_off_steps", c.skipped as f64),
                ("mass_balance_global_refined", c.worst),
            ] {
                qoi.insert(key.into(), v);
            }
        }
    }

    /// Local mass balance of every cell at the converged state (`r` holds the residual at `x`):
    /// the largest |R_i| / sum_k |r_ik| over cells and steps, and max |R| / max sum |r| for
    /// comparison; flow-only scenes, or every flow scene with `-fp_mass_balance`, which adds the
    /// resolution floor (a Jacobian evaluation per step). Without the floor, the refinement's
    /// figures at this x (`refined`) are the same.
    pub fn measure(
        &mut self,
        world: &SimpleCommunicator,
        system: &System,
        solver: &mut Solver,
        refined: Option<solver::MassBalance>,
    ) -> Result<(), AppError> {
        if system.flow.is_none() || !(self.full || system.mech.is_none()) {
            return Ok(());
        }
        let mb = match refined.filter(|_| !self.full) {
            Some(mb) => mb,
            None => balance_at(
                system,
                &mut solver.gather,
                &solver.x,
                &solver.r,
                &solver.step_state.borrow(),
                self.full,
            )?,
        };
        let local = [
            mb.per_cell,
            mb.max_residual,
            mb.max_scale,
            mb.floor,
            mb.explained,
        ];
        let mut g = [0.0; 5];
        world.all_reduce_into(&local[..], &mut g[..], SystemOperation::max());
        let mut above = 0u64;
        world.all_reduce_into(&mb.cells_above_target, &mut above, SystemOperation::sum());
        let m = &mut self.measured;
        m.per_cell = m.per_cell.max(g[0]);
        if g[2] > 0.0 {
            m.global = m.global.max(g[1] / g[2]);
        }
        m.floor = m.floor.max(g[3]);
        m.explained = m.explained.max(g[4]);
        m.cells_above_target += above;
        Ok(())
    }
}

/// This rank's local mass balance at `x` (`r` is the residual at `x`); with the round-off floor
/// `with_floor` (a Jacobian evaluation).
fn balance_at(
    system: &System,
    gather: &mut Gather,
    x: &Vector,
    r: &Vector,
    st: &solver::StepState,
    with_floor: bool,
) -> Result<solver::MassBalance, AppError> {
    let xl = gather.values(x)?;
    let mut scratch = r.duplicate()?;
    Ok(solver::local_mass_balance(
        system,
        &xl,
        st,
        r,
        &mut scratch,
        with_floor,
    )?)
}

/// `max_i |R_i| / max_i S_i` over the flow rows of every rank, and `max_i S_i`, from each rank's
/// [`balance_at`].
fn global_balance(world: &SimpleCommunicator, mb: &solver::MassBalance) -> (f64, f64) {
    let mut g = [0.0; 2];
    world.all_reduce_into(
        &[mb.max_residual, mb.max_scale][..],
        &mut g[..],
        SystemOperation::max(),
    );
    (if g[1] > 0.0 { g[0] / g[1] } else { 0.0 }, g[1])
}

/// The global balance that rounding the unknowns alone can cause, estimated with one residual
/// evaluation: every entry of `x` moved by one unit in the last place (sign from a hash of its
/// global index, so the same on any number of ranks), `max_i |R_i(x~) - R_i(x)|` over the flow rows,
/// over `max_s`. A correction cannot gain below it, so the refinement does not try.
fn rounding_floor(
    system: &System,
    world: &SimpleCommunicator,
    snes: &mut Snes,
    x: &Vector,
    r: &Vector,
    max_s: f64,
) -> Result<f64, AppError> {
    let mut xt = x.duplicate()?;
    xt.copy_from(x)?;
    let (lo, _) = xt.ownership_range()?;
    {
        let mut v = xt.view_mut()?;
        for (k, e) in v.iter_mut().enumerate() {
            if e.is_finite() && *e != 0.0 {
                let h = ((lo + k) as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 63;
                let b = e.to_bits();
                *e = f64::from_bits(if h == 1 { b + 1 } else { b - 1 });
            }
        }
    }
    let mut rt = r.duplicate()?;
    snes.residual_norm(&xt, &mut rt)?;
    let (p0, np) = system.dofs.p_range_of(system.range);
    let (f0, nf) = system.dofs.pf_range_of(system.range);
    let (rv, tv) = (r.view()?, rt.view()?);
    let q = (p0..p0 + np)
        .chain(f0..f0 + nf)
        .map(|i| (tv[i - lo] - rv[i - lo]).abs())
        .fold(0.0, f64::max);
    let mut qg = 0.0;
    world.all_reduce_into(&q, &mut qg, SystemOperation::max());
    Ok(if max_s > 0.0 { qg / max_s } else { 0.0 })
}
