//! The spine of a run: case → mesh → partition → scene → system → solver → time loop → output →
//! summary. Each stage is a call into the module that owns it (ARCHITECTURE.md has the map).

pub use crate::error::{AppError, Reporter};

use crate::error::collective;

use crate::case::{self, Case};
use crate::mesh::{self, mesher::MeshQuality};
use crate::output::run_dir::RunDir;
use crate::output::snapshot::Series;
use crate::output::summary::{ErrorRecord, MeshInfo, Summary};
use crate::partition;
use crate::petsc::{self, Stage};
use crate::scene::{self, Discretization};
use crate::solver::Solver;
use crate::stepping::{self, Outcome};
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `fracporo run`.
#[derive(Clone, Debug, Default)]
pub struct RunArgs {
    pub case: PathBuf,
    pub out: Option<PathBuf>,
    pub sets: Vec<String>,
    /// The `-options_file` arguments of the command line, in order (PETSc reads them at
    /// initialization and keeps no record of them in its options database).
    pub options_files: Vec<String>,
    /// `--force`: run even when the estimated peak memory exceeds the available memory.
    pub force: bool,
}

/// Runs one case. PETSc must be initialized on `world`.
pub fn run(world: &SimpleCommunicator, args: &RunArgs) -> Result<Summary, AppError> {
    let clock = Clock {
        total: Instant::now(),
    };
    let rank = world.rank() as usize;
    let stages = Stages::register()?;
    petsc::catch_termination();
    stages.mesh.push()?;
    let case = case::load(&args.case, &args.sets).map_err(|e| AppError::Input(e.to_string()));
    let case = collective(world, "case", case)?;
    // Refused before meshing (and before the run takes its directory) when the estimated peak
    // memory exceeds what the node has.
    let memory = crate::resources::check_memory(world, &case, args.force);
    collective(world, "memory", memory)?;
    // The output directory belongs to this run from now on (rank 0 holds its lock).
    let (case_name, out_dir) = output_names(&case, args);
    let claimed = (rank == 0).then(|| claim_output(&out_dir, &case_name, &case));
    let run_dir = collective(world, "output", claimed.transpose())?;
    let result = run_case(world, args, &case, &stages, &clock);
    if let (Some(dir), Err(e)) = (&run_dir, &result) {
        // The summary says how the run ended (best effort: the error itself is reported).
        let _ = dir.set_status(&case_name, &ended_status(e));
    }
    result
}

/// The stages of a run from the mesh on: mesh → partition → scene → system → solver → time loop
/// (with the output) → summary.
fn run_case(
    world: &SimpleCommunicator,
    args: &RunArgs,
    case: &Case,
    stages: &Stages,
    clock: &Clock,
) -> Result<Summary, AppError> {
    let rank = world.rank() as usize;
    let rep = Reporter {
        rank0: rank == 0,
        terminal: std::io::stderr().is_terminal(),
    };
    let mesh = collective(world, "mesh", mesh::build_mesh(case))?;
    let quality = mesh::mesher::quality(&mesh);
    let t_mesh = clock.total.elapsed().as_secs_f64();
    Stage::pop()?;
    let (case_name, out_dir) = output_names(case, args);

    // Partition (METIS on rank 0 while every rank builds the scene's physics data), then the
    // scene on the partition: split fracture nodes, owners, DOFs.
    stages.setup.push()?;
    let t_setup0 = Instant::now();
    let (part, scene, t_partition) =
        partition::distribute(world, &mesh, || scene::build(case, &mesh))?;
    let scene = collective(world, "scene", scene.map_err(AppError::Input))?;
    let discretized = Discretization::new(case, &mesh, part, scene, &rep);
    let (disc, physics) = collective(world, "discretization", discretized)?;
    // System: residual and Jacobian of this rank's cells. Solver: recipe, PETSc objects, SNES.
    let system = disc.system(physics, rank);
    // Every rigid motion and every pressure level held, or the scene is refused before the solve.
    let held = crate::singular::check(case, disc.geometry_mesh, &system, &disc.plates);
    collective(world, "scene", held.map_err(AppError::Input))?;
    let mut solver = collective(world, "solver", Solver::new(world, &disc, &system, &rep))?;
    Stage::pop()?;
    let t_setup = t_setup0.elapsed().as_secs_f64() - t_partition;

    // Time loop, with the quantities and the output at the output times.
    let mut summary = Summary::new(&case_name, case.title.as_deref().unwrap_or(&case_name));
    summary.status = "running".into();
    let mut series = Series::new(out_dir.clone(), case_name.clone());
    let ctx = stepping::Context {
        world,
        case,
        disc: &disc,
        system: &system,
        rep: &rep,
        out_dir: &out_dir,
        stage_solve: stages.solve,
        stage_output: stages.output,
    };
    let outcome = stepping::run(&ctx, &mut solver, &mut summary, &mut series);
    let outcome = collective(world, "time loop", outcome)?;

    // Summary.
    let phases = [
        ("mesh", t_mesh),
        ("partition", t_partition),
        ("setup", t_setup),
    ];
    let run = RunFigures {
        disc: &disc,
        solver: &solver,
        outcome: &outcome,
        quality: &quality,
        pc_setup: petsc::event_time("PCSetUp", stages.solve).unwrap_or(0.0),
        output_s: series.elapsed,
    };
    summarize(&mut summary, &run, &phases, world.size() as u32, args);
    summary.add_time("total", clock.total.elapsed().as_secs_f64());
    collective(world, "summary", write_summary(rank, &summary, &out_dir))?;
    if let Some(msg) = &outcome.failure {
        return Err(AppError::Run(msg.clone()));
    }
    print_result(&rep, &summary, &disc, clock.total, &out_dir);
    Ok(summary)
}

/// When the run started.
struct Clock {
    total: Instant,
}

/// Rank 0 takes the output directory for this run ([`RunDir::claim`]) and writes the summary
/// with `status = "running"`.
fn claim_output(out_dir: &Path, case_name: &str, case: &Case) -> Result<RunDir, AppError> {
    let dir = RunDir::claim(out_dir, case_name)?;
    let mut summary = Summary::new(case_name, case.title.as_deref().unwrap_or(case_name));
    summary.status = "running".into();
    let path = dir.summary_path();
    summary
        .write(&path)
        .map_err(|e| AppError::Run(format!("cannot write {}: {e}", path.display())))?;
    Ok(dir)
}

/// The `status` of a run that ended with `e`.
fn ended_status(e: &AppError) -> String {
    match e {
        AppError::Interrupted { .. } => "interrupted".into(),
        e => format!("failed: {e}"),
    }
}

/// The PETSc log stages of a run, named after its phases.
struct Stages {
    mesh: Stage,
    setup: Stage,
    solve: Stage,
    output: Stage,
}

impl Stages {
    fn register() -> Result<Stages, AppError> {
        Ok(Stages {
            mesh: Stage::register("Mesh")?,
            setup: Stage::register("Setup")?,
            solve: Stage::register("Solve")?,
            output: Stage::register("Output")?,
        })
    }
}

/// The case's name (its file stem) and the output directory (`--out`, else the case's).
fn output_names(case: &Case, args: &RunArgs) -> (String, PathBuf) {
    let case_name = case
        .source
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let out_dir = args.out.clone().unwrap_or_else(|| case.output.dir.clone());
    (case_name, out_dir)
}

/// What the summary of a run is made from.
struct RunFigures<'a> {
    disc: &'a Discretization<'a>,
    solver: &'a Solver<'a>,
    outcome: &'a Outcome,
    quality: &'a MeshQuality,
    /// Preconditioner set-up time inside the solves (s).
    pc_setup: f64,
    /// Wall time of the output (s).
    output_s: f64,
}

/// Fills `summary` at the end of a run: DOFs, quantities, mass balance, phase times, mesh and
/// solver.
fn summarize(
    summary: &mut Summary,
    run: &RunFigures,
    phases: &[(&str, f64)],
    ranks: u32,
    args: &RunArgs,
) {
    let (disc, outcome) = (run.disc, run.outcome);
    let dofs = &disc.dofs;
    let (mech_on, flow_on) = (dofs.fields.displacement, dofs.fields.pressure);
    let (nu, np) = dofs.field_counts();
    if mech_on {
        summary.dofs.insert("u".into(), nu as u64);
    }
    if flow_on {
        summary.dofs.insert("p".into(), np as u64);
    }
    if dofs.num_fracture_dofs() > 0 {
        summary
            .dofs
            .insert("pf".into(), dofs.num_fracture_dofs() as u64);
    }
    summary.ranks = ranks;
    if let Some((_, q)) = outcome.history.last() {
        summary.qoi = q.clone();
    }
    summary
        .qoi
        .insert("residual_norm".into(), outcome.final_residual);
    let nonlinear = run.solver.choice.nonlinear;
    outcome
        .mass_balance
        .record_into(&mut summary.qoi, mech_on, flow_on, nonlinear);
    summary.qoi_history = outcome
        .history
        .iter()
        .map(|(time, values)| ErrorRecord {
            time: *time,
            errors: values.clone(),
        })
        .collect();
    let s = run.solver.stats.borrow();
    for &(key, t) in phases {
        summary.add_time(key, t);
    }
    summary.add_time("assembly", s.jacobian_time + s.residual_time);
    summary.add_time("preconditioner_setup", run.pc_setup);
    let assembly = s.jacobian_time + s.residual_time;
    summary.add_time(
        "solve",
        (outcome.t_solve - assembly - run.pc_setup).max(0.0),
    );
    summary.add_time("output", run.output_s);
    summary.jacobian_assemblies = s.jacobian_assemblies as u64;
    summary.mesh = MeshInfo {
        cells: disc.geometry_mesh.num_cells() as u64,
        nodes: disc.geometry_mesh.num_nodes() as u64,
        min_angle_deg: run.quality.min_angle_deg,
        h_max: run.quality.max_edge,
    };
    summary.solver.converged_reasons = outcome.reasons.clone();
    let recipe = run.solver.choice.recipe;
    summary
        .solver
        .recipes
        .insert("default".into(), format!("{recipe} (built-in)"));
    if let Some(note) = crate::solver::sa::direct_note() {
        summary.solver.recipes.insert("fpsa".into(), note);
    }
    summary.solver.options_files = args.options_files.clone();
    summary.status = match &outcome.failure {
        Some(msg) => format!("failed: {msg}"),
        None => "ok".into(),
    };
}

/// Rank 0 writes `summary.json`.
fn write_summary(
    rank: usize,
    summary: &Summary,
    out_dir: &std::path::Path,
) -> Result<(), AppError> {
    if rank == 0 {
        summary.write(&out_dir.join("summary.json")).map_err(|e| {
            AppError::Run(format!(
                "cannot write {}: {e}",
                out_dir.join("summary.json").display()
            ))
        })?;
    }
    Ok(())
}

/// The run's closing lines on rank 0: sizes, iterations, wall time, errors, output directory.
fn print_result(
    rep: &Reporter,
    summary: &Summary,
    disc: &Discretization,
    t_total: Instant,
    out_dir: &std::path::Path,
) {
    let (mech_on, flow_on) = (disc.dofs.fields.displacement, disc.dofs.fields.pressure);
    let (nu, np) = disc.dofs.field_counts();
    let mut dof_text = format!("{nu} u");
    if flow_on {
        dof_text = if mech_on {
            format!("{nu} u + {np} p")
        } else {
            format!("{np} p")
        };
    }
    rep.say(&format!(
        "{}: {} cells, {dof_text} DOFs on {} rank(s); {} step(s), Newton {} Krylov {}; wall {:.3} s",
        summary.case,
        disc.mesh().num_cells(),
        summary.ranks,
        summary.steps,
        summary.newton_iterations,
        summary.krylov_iterations,
        t_total.elapsed().as_secs_f64()
    ));
    for (k, v) in &summary.errors {
        rep.say(&format!("  {k} = {v:.6e}"));
    }
    rep.say(&format!("  results in {}", out_dir.display()));
}
