//! The time loop of a run: the undrained step at t = 0 of coupled scenes, then the schedule of
//! [`Stepper`] with step cuts, the mass-balance refinement of every converged step, and the
//! quantities and output at the output times.

use super::balance::MassBalance;
use super::stepper::{Accepted, Stepper};
use crate::case::{self, Case};
use crate::error::{AppError, Reporter};
use crate::mesh::CellLocator;
use crate::output::fields::{gather_fields, Fieldset};
use crate::output::snapshot::{self, Series};
use crate::output::summary::Summary;
use crate::petsc::{self, Snes, Stage, Vector};
use crate::quantities::{History, Quantities};
use crate::scene::Discretization;
use crate::solver::Solver;
use crate::system::System;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use std::path::Path;
use std::time::Instant;

/// What the time loop reads.
pub struct Context<'a> {
    pub world: &'a SimpleCommunicator,
    pub case: &'a Case,
    pub disc: &'a Discretization<'a>,
    pub system: &'a System<'a>,
    pub rep: &'a Reporter,
    pub out_dir: &'a Path,
    /// The PETSc log stages of the solves and of the output.
    pub stage_solve: Stage,
    pub stage_output: Stage,
}

/// What the time loop did, besides the steps, errors and output it recorded in the summary.
pub struct Outcome {
    /// The quantities of interest of every recorded time.
    pub history: History,
    /// The true residual norm after the last converged solve.
    pub final_residual: f64,
    /// SNES and KSP reasons of every solve.
    pub reasons: Vec<String>,
    /// Wall time of the solves (s).
    pub t_solve: f64,
    pub mass_balance: MassBalance,
    /// Why the loop stopped before the end, if it did.
    pub failure: Option<String>,
}

/// Times the SNES solves of a run in their log stage.
pub struct Timer {
    stage: Stage,
    /// Wall time of the solves so far (s).
    pub seconds: f64,
}

impl Timer {
    /// One SNES solve from `x` in the Solve stage: its report and the true residual norm at the
    /// result (into `r`; NaN when the solve failed). Adds its wall time to `seconds`.
    pub fn solve(
        &mut self,
        snes: &mut Snes,
        x: &mut Vector,
        r: &mut Vector,
    ) -> Result<(petsc::Result<petsc::SolveReport>, f64), AppError> {
        self.stage.push()?;
        let t0 = Instant::now();
        let report = snes.solve(x);
        let res = match &report {
            Ok(_) => snes.residual_norm(x, r).unwrap_or(f64::NAN),
            Err(_) => f64::NAN,
        };
        self.seconds += t0.elapsed().as_secs_f64();
        Stage::pop()?;
        Ok((report, res))
    }
}

/// Runs the time loop of `ctx` with `solver`, recording into `summary` and writing into
/// `series`. Collective.
pub fn run(
    ctx: &Context,
    solver: &mut Solver,
    summary: &mut Summary,
    series: &mut Series,
) -> Result<Outcome, AppError> {
    let (case, disc, system) = (ctx.case, ctx.disc, ctx.system);
    let mesh = disc.mesh();
    let balance = MassBalance::from_options()?;
    // The cells of the line samples' points are found through one bucket grid for the whole run
    // (rank 0 writes; the mesh does not change).
    let rank = ctx.world.rank() as usize;
    let line_locator = (rank == 0 && !case.output.lines.is_empty()).then(|| CellLocator::new(mesh));
    let scene = snapshot::Scene {
        mesh,
        part: &disc.part,
        d: disc.d.as_ref(),
        biot: disc.biot,
        p0: disc.p0,
        exact: disc.exact.as_ref(),
        system,
        fracture_lines: &disc.fracture_lines,
        fracture_apertures: &disc.fracture_apertures,
        lines: line_locator
            .as_ref()
            .map(|loc| (&case.output.lines[..], loc)),
    };
    let quantities = Quantities {
        world: ctx.world,
        mesh,
        system,
        exact: disc.exact.as_ref(),
        d: disc.d.as_ref(),
        centres: disc.centres.as_deref(),
        p0: disc.p0,
    };
    let mut driver = Driver {
        ctx,
        scene: &scene,
        quantities: &quantities,
        timer: Timer {
            stage: ctx.stage_solve,
            seconds: 0.0,
        },
        balance,
        reasons: Vec::new(),
        failed_iterations: (0, 0),
        history: Vec::new(),
        final_residual: 0.0,
    };
    let (mech_on, flow_on) = (case.physics.mechanics, case.physics.flow);
    if mech_on && flow_on {
        driver.undrained(solver, summary, series)?;
    }
    let mut stepper = Stepper::new(&case.time, !flow_on);
    let failure = driver.schedule(&mut stepper, solver, summary, series)?;
    summary.step_cuts = stepper.total_cuts as u64;
    summary.failed_newton_iterations = driver.failed_iterations.0 as u64;
    summary.failed_krylov_iterations = driver.failed_iterations.1 as u64;
    Ok(Outcome {
        history: driver.history,
        final_residual: driver.final_residual,
        reasons: driver.reasons,
        t_solve: driver.timer.seconds,
        mass_balance: driver.balance,
        failure,
    })
}

/// The state of the time loop.
struct Driver<'c, 'a> {
    ctx: &'c Context<'a>,
    scene: &'c snapshot::Scene<'c>,
    quantities: &'c Quantities<'c>,
    timer: Timer,
    balance: MassBalance,
    reasons: Vec<String>,
    /// Newton and Krylov iterations of failed (cut) attempts.
    failed_iterations: (usize, usize),
    history: History,
    final_residual: f64,
}

impl Driver<'_, '_> {
    /// Undrained response to the load applied at t = 0: a step of zero length (no flow).
    fn undrained(
        &mut self,
        solver: &mut Solver,
        summary: &mut Summary,
        series: &mut Series,
    ) -> Result<(), AppError> {
        self.ctx.rep.progress("step 0 (undrained, t = 0) ...");
        match self.solve_step(solver, 0.0, 0.0)? {
            Some((n, k, res)) => {
                summary.record_step(n as u64, k as u64);
                self.final_residual = res;
            }
            None => return Err(AppError::Run(format!("the undrained step at t = 0 did not converge ({}); try -options_file petsc-options/poro-direct.opts", self.reasons.last().cloned().unwrap_or_default()))),
        }
        let fs = self.gather(solver)?;
        self.quantities.record(0.0, &fs, summary, &mut self.history);
        if self.ctx.case.output.vtu {
            self.emit(0.0, &fs, series, summary)?;
        }
        Ok(())
    }

    /// The steps of the schedule; returns why the loop stopped early, if it did.
    fn schedule(
        &mut self,
        stepper: &mut Stepper,
        solver: &mut Solver,
        summary: &mut Summary,
        series: &mut Series,
    ) -> Result<Option<String>, AppError> {
        let case = self.ctx.case;
        let flow_on = case.physics.flow;
        let t_end = case.time.end;
        let mut step_index = 0usize;
        let mut newton = 0;
        let mut krylov = 0;
        while !stepper.done() {
            let t_start = stepper.time();
            if let Some(signal) = interrupted(self.ctx.world) {
                return Err(AppError::Interrupted {
                    signal,
                    msg: format!(
                        "interrupted by signal {signal} at t = {t_start:e} s after {step_index} steps; outputs written so far are kept in {}",
                        self.ctx.out_dir.display()
                    ),
                });
            }
            let step = stepper.propose();
            let (step_dt, step_end) = if flow_on {
                (step, t_start + step)
            } else {
                (0.0, t_end)
            };
            match self.solve_step(solver, step_dt, step_end)? {
                Some((n, kr, res)) => {
                    newton += n;
                    krylov += kr;
                    self.final_residual = res;
                    let acc = stepper.accept(step, n, kr);
                    if flow_on {
                        summary.dt_history.push(step);
                    }
                    if !acc.closes_step {
                        continue;
                    }
                    step_index += 1;
                    summary.record_step(newton as u64, krylov as u64);
                    let of = stepper
                        .planned_steps()
                        .map(|n| format!("/{n}"))
                        .unwrap_or_default();
                    self.ctx.rep.progress(&format!(
                        "step {step_index}{of}: t = {:.4e} s, dt = {step:.3e} s, Newton {newton}, Krylov {krylov}, |R| = {:.3e}",
                        acc.t, self.final_residual
                    ));
                    newton = 0;
                    krylov = 0;
                    self.after_step(&acc, solver, summary, series)?;
                    if step_index >= case::MAX_STEPS && !stepper.done() {
                        return Ok(Some(format!(
                            "stopped at t = {:e} s after {step_index} steps, the most a run may take; increase time.dt_min or time.grow; outputs written so far are kept in {}",
                            acc.t,
                            self.ctx.out_dir.display()
                        )));
                    }
                }
                None => {
                    if let Err(g) = stepper.reject(step) {
                        return Ok(Some(format!(
                            "step {} from t = {:e} s (dt = {:e} s) failed after {} step cuts ({}): {}; outputs written so far are kept in {}",
                            step_index + 1,
                            g.t,
                            g.dt,
                            g.cuts,
                            self.reasons.last().cloned().unwrap_or_default(),
                            g.why,
                            self.ctx.out_dir.display()
                        )));
                    }
                    self.ctx.rep.progress(&format!(
                        "  step cut: retrying from t = {t_start:e} s with dt = {:e} s",
                        stepper.propose()
                    ));
                }
            }
        }
        Ok(None)
    }

    /// After a closed step: its quantities and errors (at every step when the scene has an
    /// exact solution) and its output, at the output times.
    fn after_step(
        &mut self,
        acc: &Accepted,
        solver: &mut Solver,
        summary: &mut Summary,
        series: &mut Series,
    ) -> Result<(), AppError> {
        let time = &self.ctx.case.time;
        let outputs = &time.output_times;
        let is_output = |t: f64| -> bool {
            t == time.end
                || outputs.is_empty()
                || outputs
                    .iter()
                    .any(|&o| (o - t).abs() <= 1e-12 * t.abs().max(1.0))
        };
        let output_now = acc.on_target && is_output(acc.t) || !acc.on_target && outputs.is_empty();
        if self.ctx.disc.exact.is_some() || output_now {
            let fs = self.gather(solver)?;
            self.quantities
                .record(acc.t, &fs, summary, &mut self.history);
            if self.ctx.case.output.vtu && output_now {
                self.emit(acc.t, &fs, series, summary)?;
            }
        }
        Ok(())
    }

    /// One solve of a step of length `dt` ending at `t_end` from the current state; returns
    /// (Newton, Krylov, residual norm) or None on failure (the state is then restored).
    fn solve_step(
        &mut self,
        solver: &mut Solver,
        dt: f64,
        t_end: f64,
    ) -> Result<Option<(usize, usize, f64)>, AppError> {
        self.begin_step(solver, dt, t_end)?;
        let mut backup = solver.x.duplicate()?;
        backup.copy_from(&solver.x)?;
        let (report, res) = self
            .timer
            .solve(&mut solver.snes, &mut solver.x, &mut solver.r)?;
        let report = report?;
        let ksp_reason = solver.snes.ksp()?.converged_reason()?;
        self.reasons
            .push(format!("SNES {} / KSP {}", report.reason, ksp_reason));
        if !report.converged || ksp_reason.starts_with("DIVERGED") || !res.is_finite() {
            self.failed_iterations.0 += report.newton_iterations;
            self.failed_iterations.1 += report.krylov_iterations;
            solver.x.copy_from(&backup)?;
            return Ok(None);
        }
        let mut it = (report.newton_iterations, report.krylov_iterations, res);
        let (world, system) = (self.ctx.world, self.ctx.system);
        let refined =
            self.balance
                .refine(world, system, solver, &mut self.timer, &mut backup, &mut it)?;
        self.balance.measure(world, system, solver, refined)?;
        Ok(Some(it))
    }

    /// The step's length, end time and old state; boundary values at the end of the step, also
    /// put into the initial guess so that the symmetric elimination of the constrained rows
    /// stays exact.
    fn begin_step(&self, solver: &mut Solver, dt: f64, t_end: f64) -> Result<(), AppError> {
        let old = solver.gather.values(&solver.x)?;
        let mut st = solver.step_state.borrow_mut();
        st.dt = dt;
        st.time = t_end;
        st.x_old = old;
        if !solver.moving_bc.is_empty() {
            let ex = self
                .ctx
                .disc
                .exact
                .as_ref()
                .expect("time-dependent boundary values need the exact solution");
            let mesh = self.ctx.disc.mesh();
            let mut xv = solver.x.view_mut()?;
            for &(k, v, c) in &solver.moving_bc {
                let g = ex.displacement(mesh.points[v as usize], t_end)[c];
                st.dirichlet[k].1 = g;
                xv[st.dirichlet[k].0 as usize - solver.lo] = g;
            }
        }
        Ok(())
    }

    /// The fields of the current state on every rank.
    fn gather(&self, solver: &Solver) -> Result<Fieldset, AppError> {
        let disc = self.ctx.disc;
        let rank = self.ctx.world.rank() as usize;
        Ok(gather_fields(
            self.ctx.world,
            disc.mesh(),
            &disc.part,
            &disc.dofs,
            rank,
            &solver.x,
        )?)
    }

    /// Writes one output time (every rank: collective) inside the Output stage, and the summary
    /// so far (`status` "running") on rank 0.
    fn emit(
        &self,
        t: f64,
        fs: &Fieldset,
        series: &mut Series,
        summary: &Summary,
    ) -> Result<(), AppError> {
        self.ctx.stage_output.push()?;
        series.write(self.ctx.world, t, fs, self.scene)?;
        let written = if self.ctx.world.rank() == 0 {
            let path = self.ctx.out_dir.join("summary.json");
            summary
                .write(&path)
                .map_err(|e| AppError::Run(format!("cannot write {}: {e}", path.display())))
        } else {
            Ok(())
        };
        crate::error::collective(self.ctx.world, "progress", written)?;
        Stage::pop()?;
        Ok(())
    }
}

/// The signal (SIGINT, SIGTERM) caught on any rank so far, the same on every rank (collective).
fn interrupted(world: &SimpleCommunicator) -> Option<i32> {
    let mine = petsc::caught_signal().unwrap_or(0);
    let mut any = 0;
    world.all_reduce_into(&mine, &mut any, mpi::collective::SystemOperation::max());
    (any != 0).then_some(any)
}
