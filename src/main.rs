//! `fracporo`: command-line entry point. Thin: parse, run, print the error, set the exit code.

use fracporo::app::{self, RunArgs};
use fracporo::petsc;
use mpi::traits::*;

const HELP: &str = "\
fracporo - coupled flow and poroelastic deformation in fractured rock (2D plane strain, PETSc)

USAGE:
    fracporo run CASE.toml [--out DIR] [--set KEY=VALUE ...] [--force] [PETSc options ...]
    mpirun -n N fracporo run CASE.toml ...
    fracporo bench LADDER.toml [--out DIR] [--ranks N] [--quick]
    fracporo bench --all [--report docs/performance.md] [--quick]
    fracporo validate [ROWS.toml] [--out FILE] [--work DIR] [--ranks N] [--quick]
    fracporo --help | --version

COMMANDS:
    run       Mesh, partition, assemble and solve the case; write VTU/PVD files for ParaView and
              DIR/summary.json (DOFs, iterations, per-phase wall times, quantities of interest,
              errors against the exact solution when the case has one).
    bench     Run a ladder of points (benches/*.toml; format in benches/README.md), each as a
              child `fracporo run`; write DIR/work_precision.csv, .png and DIR/report.md.
              `--all` runs every benches/*.toml into one report (docs/performance.md).
              See `fracporo bench --help`.
    validate  Run every validation case of a row list (default docs/validation-cases.toml), each
              as a child `fracporo run`, and write the table of quantity, reference, our value,
              error, mesh size, DOFs and run time (default docs/validation.md).
              See `fracporo validate --help`.

OPTIONS (after the case file, in any order):
    --out DIR            Output directory (default: the case's output.dir, else out/<case name>).
    --set KEY=VALUE      Override any case key, e.g. --set mesh.size=0.01, --set boundary.0.uy=-1e-3,
                         --set material.young_modulus=2e9. Repeatable. VALUE is a TOML value.
    --force              Run even when the estimated peak memory exceeds the available memory.
    -h, --help           This text.

PETSc options:
    Every other argument goes to PETSc unchanged, e.g. -ksp_monitor, -log_view, -snes_view,
    -options_file petsc-options/mechanics-direct.opts. Solver recipes live in petsc-options/*.opts
    (the first line of each says what it is for); the built-in default for mechanics is
    petsc-options/mechanics-amg.opts (CG + hypre BoomerAMG, block size 2, rigid-body near-null space).
    Options you give override the recipe's. At the end of a run, every option you gave that
    nothing used is named on stderr (warning: ...), with the closest known option name.

Case files: see docs/case-format.md. Exit codes: 0 success, 1 the run failed (solver, I/O),
2 bad input (case file, mesh, arguments, PETSc types, options files, a mesh too large for
the memory). Under mpirun only rank 0 prints.
";

fn parse_run(args: &[String]) -> Result<(RunArgs, Vec<String>), String> {
    let mut run = RunArgs::default();
    let mut petsc_args = Vec::new();
    let mut case = None;
    let mut i = 0;
    while i < args.len() {
        let a = &args[i];
        let value = |i: usize| -> Result<String, String> {
            args.get(i + 1)
                .cloned()
                .ok_or_else(|| format!("`{a}` needs a value"))
        };
        if a == "--out" {
            run.out = Some(out_dir(&value(i)?)?);
            i += 2;
        } else if let Some(v) = a.strip_prefix("--out=") {
            run.out = Some(out_dir(v)?);
            i += 1;
        } else if a == "--force" {
            run.force = true;
            i += 1;
        } else if a == "--set" {
            run.sets.push(value(i)?);
            i += 2;
        } else if let Some(v) = a.strip_prefix("--set=") {
            run.sets.push(v.to_string());
            i += 1;
        } else if a == "-h" || a == "--help" {
            return Err(String::new());
        } else if a.starts_with("--") {
            return Err(format!("unknown option `{a}` (fracporo options are --out, --set and --force; PETSc options start with a single dash)"));
        } else if a.starts_with('-') {
            if a == "-options_file" {
                run.options_files.push(value(i)?);
            }
            petsc_args.push(a.clone());
            i += 1;
            // A following argument that does not start with '-' is this option's value.
            if let Some(v) = args.get(i) {
                if !v.starts_with('-') || v.parse::<f64>().is_ok() {
                    petsc_args.push(v.clone());
                    i += 1;
                }
            }
        } else if case.is_none() {
            case = Some(a.clone());
            i += 1;
        } else {
            return Err(format!("unexpected argument `{a}`: give one case file"));
        }
    }
    run.case = case
        .ok_or("missing case file: fracporo run CASE.toml")?
        .into();
    Ok((run, petsc_args))
}

/// The `--out` directory; an empty name is refused (it would write into the current directory).
fn out_dir(v: &str) -> Result<std::path::PathBuf, String> {
    if v.trim().is_empty() {
        return Err("`--out` needs a directory name, got an empty one: pass --out DIR, or leave --out out to use the case's output.dir".into());
    }
    Ok(v.into())
}

/// This process's rank as the MPI launcher announces it (Open MPI, MPICH/PMI, PMIx), before MPI is
/// initialized; 0 without a launcher.
fn launcher_rank() -> u32 {
    ["OMPI_COMM_WORLD_RANK", "PMI_RANK", "PMIX_RANK"]
        .iter()
        .find_map(|k| std::env::var(k).ok()?.parse().ok())
        .unwrap_or(0)
}

/// The first `-options_file` of the command line or of `PETSC_OPTIONS` that cannot be read, as a
/// one-line message (PETSc's own report is a trace and exit code 1).
fn unreadable_options_file(files: &[String]) -> Option<String> {
    let env = std::env::var("PETSC_OPTIONS").unwrap_or_default();
    let words: Vec<&str> = env.split_whitespace().collect();
    let from_env = words
        .windows(2)
        .filter(|w| w[0] == "-options_file")
        .map(|w| (w[1].to_string(), "PETSC_OPTIONS"));
    let from_args = files.iter().map(|f| (f.clone(), "the command line"));
    for (file, origin) in from_args.chain(from_env) {
        if let Err(e) = std::fs::File::open(&file) {
            return Some(format!(
                "-options_file `{file}` (from {origin}) cannot be read: {e}; give the path of an existing options file (recipes are in petsc-options/)"
            ));
        }
    }
    None
}

/// Every option name fracporo knows besides the database's own: PETSc's options as listed by
/// `-help` in runs of the shipped cases, and the options of the embedded recipes.
fn known_option_names() -> Vec<String> {
    let recipes = fracporo::solver::RECIPES.iter().flat_map(|(_, text)| {
        text.lines()
            .filter_map(|l| l.split('#').next()?.split_whitespace().next())
            .filter(|w| w.starts_with('-'))
    });
    petsc::known_option_names()
        .chain(recipes)
        .map(str::to_string)
        .collect()
}

fn main() {
    let argv: Vec<String> = std::env::args().collect();
    let prog = argv.first().cloned().unwrap_or_else(|| "fracporo".into());
    let rest = &argv[1.min(argv.len())..];
    match rest.first().map(String::as_str) {
        None | Some("-h") | Some("--help") | Some("help") => {
            print!("{HELP}");
            return;
        }
        Some("-V") | Some("--version") => {
            println!("fracporo {}", env!("CARGO_PKG_VERSION"));
            return;
        }
        Some("run") => {}
        Some("bench") => std::process::exit(fracporo::bench::main(&rest[1..])),
        Some("validate") => std::process::exit(fracporo::validation::main(&rest[1..])),
        Some(other) => {
            eprintln!("error: unknown command `{other}`; see `fracporo --help`");
            std::process::exit(2);
        }
    }
    let (run_args, petsc_args) = match parse_run(&rest[1..]) {
        Ok(x) => x,
        Err(msg) if msg.is_empty() => {
            print!("{HELP}");
            return;
        }
        Err(msg) => {
            if launcher_rank() == 0 {
                eprintln!("error: {msg}");
            }
            std::process::exit(2);
        }
    };
    if let Some(msg) = unreadable_options_file(&run_args.options_files) {
        if launcher_rank() == 0 {
            eprintln!("error: {msg}");
        }
        std::process::exit(2);
    }
    let Some(universe) = mpi::initialize() else {
        eprintln!("error: MPI could not be initialized");
        std::process::exit(1);
    };
    let world = universe.world();
    let mut pargs = vec![prog];
    pargs.extend(petsc_args);
    let code = {
        let petsc = match petsc::Petsc::init(&world, &pargs, "fracporo: see fracporo --help") {
            Ok(p) => p,
            Err(e) => {
                eprintln!("error: {e}");
                std::process::exit(1);
            }
        };
        let _ = petsc::start_default_logging();
        let code = run_checked(&world, &run_args);
        drop(petsc);
        code
    };
    drop(universe);
    std::process::exit(code);
}

/// Checks the user's PETSc options, runs the case and returns the exit code; arranges the report of
/// unused options at PETSc's finalization when the run got past its input.
fn run_checked(world: &mpi::topology::SimpleCommunicator, run_args: &RunArgs) -> i32 {
    let rank0 = world.rank() == 0;
    let checked = petsc::Options::record_user_options()
        .map_err(|e| app::AppError::Run(e.to_string()))
        .and_then(|()| petsc::Options::check_user_types().map_err(app::AppError::Input));
    let result = checked.and_then(|()| app::run(world, run_args).map(|_| ()));
    if !matches!(result, Err(app::AppError::Input(_))) {
        if let Err(e) = petsc::Options::report_unused_at_finalize(known_option_names(), rank0) {
            if rank0 {
                eprintln!("warning: the unused options cannot be listed: {e}");
            }
        }
    }
    match &result {
        Ok(()) => 0,
        Err(e) => {
            if rank0 {
                eprintln!("error: {e}");
            }
            e.exit_code()
        }
    }
}
