//! `fracporo validate [ROWS.toml] [--out FILE] [--work DIR] [--ranks N] [--quick]`: runs every
//! validation case named by a row file (default `docs/validation-cases.toml`), each distinct run
//! once as a child `fracporo run` process (through the bench [`runner`](crate::bench::runner)),
//! reads the quantities the rows name from each run's summary (or line CSV), compares them with
//! their references and writes one markdown table (default `docs/validation.md`).
//!
//! The rows are data: the row format is documented in `docs/case-format.md` ("Validation rows")
//! and at the top of `docs/validation-cases.toml`.
//!
//! Exit codes: 0 every row was measured and met its target; 1 a run failed, a row's quantity could
//! not be read, a target was missed or the table could not be written (the table is still written
//! when it can be); 2 bad input (arguments, row file, a case or recipe file that does not exist),
//! checked before anything runs.
//!
//! Modules: `rows` the row file, `quantity` what a row reads and how its error is computed,
//! `evaluate` the runs and each row's verdict, `table` the markdown table.

mod evaluate;
mod quantity;
mod rows;
mod table;

pub use crate::bench::runner::civil_from_days;
pub use evaluate::Verdict;
pub use quantity::{error_of, measure, ErrorKind, Key, Measured, Reduce, Select};
pub use rows::{spec, Reference, Row, RowFile, RunSpec};
pub use table::{fmt_err, fmt_num};

use crate::bench::runner::{current_exe, Args};
use evaluate::{evaluate, execute, RowOut, RunOutcome};
use std::path::PathBuf;
use table::write_markdown;

const HELP: &str = "\
fracporo validate - run every validation case and write the validation table

USAGE:
    fracporo validate [ROWS.toml] [--out FILE] [--work DIR] [--ranks N] [--quick]

ARGUMENTS:
    ROWS.toml     The row list (default docs/validation-cases.toml; format in docs/case-format.md,
                  section \"Validation rows\").

OPTIONS:
    --out FILE    The markdown table to write (default docs/validation.md).
    --work DIR    Where the runs go (default out/validation); run k runs in DIR/run_k.
    --ranks N     Run every case on N MPI ranks (overrides the rows' `ranks`).
    --quick       Skip the rows marked `slow = true` (they are listed as skipped).
    -h, --help    This text.

Each distinct run (case, --set overrides, recipe, ranks) runs once, however many rows read it.
Run from the repository root: case and recipe paths are relative to the current directory.
Exit codes: 0 every row measured and within its target, 1 a run or row failed or a target was
missed (the table is still written), 2 bad input.
";

/// Default row list.
pub const DEFAULT_ROWS: &str = "docs/validation-cases.toml";
/// Default output file.
pub const DEFAULT_OUT: &str = "docs/validation.md";
/// Default directory of the runs.
pub const DEFAULT_WORK: &str = "out/validation";

/// Command-line arguments of `fracporo validate`.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidateArgs {
    pub rows: PathBuf,
    pub out: PathBuf,
    pub work: PathBuf,
    pub ranks: Option<u32>,
    pub quick: bool,
}

/// Parses the arguments after `validate`. `Ok(None)` means help was asked for.
pub fn parse_args(args: &[String]) -> Result<Option<ValidateArgs>, String> {
    let mut v = ValidateArgs {
        rows: DEFAULT_ROWS.into(),
        out: DEFAULT_OUT.into(),
        work: DEFAULT_WORK.into(),
        ranks: None,
        quick: false,
    };
    let mut rows = None;
    let mut it = Args::new(args);
    while let Some(a) = it.next() {
        match a.key {
            "-h" | "--help" => return Ok(None),
            "--quick" => v.quick = true,
            "--out" => v.out = it.value(&a)?.into(),
            "--work" => v.work = it.value(&a)?.into(),
            "--ranks" => v.ranks = Some(it.count(&a)?),
            key if key.starts_with('-') => {
                return Err(format!(
                    "unknown option `{}` for validate (options are --out, --work, --ranks, \
                     --quick)",
                    a.arg
                ))
            }
            _ if rows.is_none() => rows = Some(PathBuf::from(a.arg)),
            _ => {
                return Err(format!(
                    "unexpected argument `{}`: give one row file",
                    a.arg
                ))
            }
        }
    }
    if let Some(r) = rows {
        v.rows = r;
    }
    Ok(Some(v))
}

/// Runs the rows; returns the exit code.
pub fn run(args: &ValidateArgs) -> i32 {
    let mut file = match RowFile::read(&args.rows) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("error: {e}");
            return 2;
        }
    };
    if let Err(e) = file.check_files() {
        eprintln!("error: {e}");
        return 2;
    }
    if let Some(n) = args.ranks {
        for row in &mut file.rows {
            row.run.ranks = n;
            if let Reference::Run(s) = &mut row.reference {
                s.ranks = n;
            }
        }
    }
    let active = |row: &Row| !(args.quick && row.slow);
    let mut plan: Vec<RunSpec> = Vec::new();
    for row in file.rows.iter().filter(|r| active(r)) {
        let mut specs = vec![&row.run];
        if let Reference::Run(s) = &row.reference {
            specs.push(s);
        }
        for s in specs {
            if !plan.contains(s) {
                plan.push(s.clone());
            }
        }
    }
    if let Err(e) = std::fs::create_dir_all(&args.work) {
        eprintln!(
            "error: cannot create the run directory `{}`: {e}",
            args.work.display()
        );
        return 1;
    }
    let exe = match current_exe() {
        Ok(exe) => exe,
        Err(e) => {
            eprintln!("error: {e}");
            return 1;
        }
    };
    let runs: Vec<RunOutcome> = plan
        .iter()
        .enumerate()
        .map(|(k, s)| execute(&exe, s, k, plan.len(), &args.work))
        .collect();
    let outs: Vec<RowOut> = file
        .rows
        .iter()
        .map(|row| {
            if active(row) {
                evaluate(row, &runs)
            } else {
                RowOut {
                    value: String::new(),
                    reference: String::new(),
                    error: None,
                    verdict: Verdict::Skipped,
                    run: None,
                }
            }
        })
        .collect();
    let mut code = 0;
    for (i, (row, o)) in file.rows.iter().zip(&outs).enumerate() {
        let what = format!(
            "{}: `row.{i}.value = \"{}\"` ({})",
            file.at(&format!("row.{i}.value")),
            row.value.text(),
            row.label
        );
        match &o.verdict {
            Verdict::Failed(e) => {
                eprintln!("error: {what}: {e}");
                code = 1;
            }
            Verdict::Miss => {
                eprintln!(
                    "warning: {what}: error {} above its target {}",
                    o.error.map_or(String::new(), fmt_err),
                    row.target.map_or(String::new(), |t| format!("{t:e}"))
                );
                code = 1;
            }
            _ => {}
        }
    }
    if let Err(e) = write_markdown(args, &file, &outs, &runs) {
        eprintln!("error: cannot write `{}`: {e}", args.out.display());
        return 1;
    }
    eprintln!(
        "validate: {} row(s), {} run(s); table in {}",
        outs.len(),
        runs.len(),
        args.out.display()
    );
    code
}

/// Entry point for `fracporo validate ARGS...`; returns the exit code.
pub fn main(args: &[String]) -> i32 {
    match parse_args(args) {
        Ok(Some(a)) => run(&a),
        Ok(None) => {
            print!("{HELP}");
            0
        }
        Err(e) => {
            eprintln!("error: {e}");
            2
        }
    }
}
