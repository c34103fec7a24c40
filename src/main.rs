//! `fracporo`: command-line entry point. Thin: parse, run, print the error, set the exit code.

use fracporo::app::{self, RunArgs};
use fracporo::petsc;
use mpi::traits::*;

const HELP: &str = "\
fracporo - coupled flow and poroelastic deformation in fractured rock (2D plane strain, PETSc)

USAGE:
    fracporo run CASE.toml [--out DIR] [--set KEY=VALUE ...] [PETSc options ...]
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
    -h, --help           This text.

PETSc options:
    Every other argument goes to PETSc unchanged, e.g. -ksp_monitor, -log_view, -snes_view,
    -options_file petsc-options/mechanics-direct.opts. Solver recipes live in petsc-options/*.opts
    (the first line of each says what it is for); the built-in default for mechanics is
    petsc-options/mechanics-amg.opts (CG + hypre BoomerAMG, block size 2, rigid-body near-null space).
    Options you give override the recipe's.

Case files: see docs/case-format.md. Exit codes: 0 success, 1 the run failed (solver, I/O),
2 bad input (case file, mesh, arguments). Under mpirun only rank 0 prints.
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
            run.out = Some(value(i)?.into());
            i += 2;
        } else if let Some(v) = a.strip_prefix("--out=") {
            run.out = Some(v.into());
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
            return Err(format!("unknown option `{a}` (fracporo options are --out and --set; PETSc options start with a single dash)"));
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
            eprintln!("error: {msg}");
            std::process::exit(2);
        }
    };
    let Some(universe) = mpi::initialize() else {
        eprintln!("error: MPI could not be initialized");
        std::process::exit(1);
    };
    let world = universe.world();
    let rank0 = world.rank() == 0;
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
        let result = app::run(&world, &run_args);
        let code = match &result {
            Ok(_) => 0,
            Err(e) => {
                if rank0 {
                    eprintln!("error: {e}");
                }
                e.exit_code()
            }
        };
        drop(result);
        drop(petsc);
        code
    };
    drop(universe);
    std::process::exit(code);
}
