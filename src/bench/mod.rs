//! `fracporo bench LADDER.toml [--out DIR] [--ranks N] [--quick]`: runs a ladder of cases (each
//! point a child `fracporo run` process, under `mpirun` when it asks for more than one rank),
//! collects the summaries and writes `work_precision.csv`, `work_precision.png`,
//! `error_vs_dofs.png` and `report.md`. The ladder format is documented in `benches/README.md`.
//!
//! A point that fails (non-zero exit, no summary) is recorded with its status and the ladder goes
//! on. Exit codes: 0 every point ran, 1 some point failed (or an output could not be written),
//! 2 bad input (arguments, ladder file, missing case or recipe file).
//!
//! Modules: [`runner`] (shared with `fracporo validate`) is a point, its command line and its
//! child process; `args` the command line, `ladder` the ladder file, `run` running a ladder,
//! `csv`, `plot` and `report` its outputs, `performance` the report of several ladders
//! (`--all`), `probe` what a point's stdout says and the bandwidth figures.

mod args;
mod csv;
mod ladder;
mod performance;
mod plot;
mod probe;
mod report;
mod run;
pub(crate) mod runner;

pub use args::{parse_args, BenchArgs};
pub use ladder::Ladder;
pub use probe::{measure_bandwidth, triad_gbs, Bandwidth, Metrics, Probe};
pub use run::{run, run_ladder, LadderRun};
pub use runner::{command_line, Point, PointResult, Run};

use args::HELP;
use std::path::Path;

/// Entry point for `fracporo bench ARGS...`; returns the exit code.
pub fn main(args: &[String]) -> i32 {
    if args.iter().any(|a| a == "-h" || a == "--help") {
        print!("{HELP}");
        return 0;
    }
    if args.iter().any(|a| a == "--triad") {
        if args.len() > 1 {
            eprintln!("error: `--triad` takes no other argument");
            return 2;
        }
        return performance::print_triad();
    }
    // --all, --report or --benches: every ladder into one markdown report.
    let multi = args
        .iter()
        .any(|a| a == "--all" || a.starts_with("--report") || a.starts_with("--benches"));
    if multi {
        return match performance::parse_all(args) {
            Ok(a) => performance::run_all(&a),
            Err(e) => {
                eprintln!("error: {e}");
                2
            }
        };
    }
    // Several ladder files run one after the other (each into its own directory); the worst exit
    // code wins. Options apply to all of them.
    let ladders: Vec<usize> = (0..args.len())
        .filter(|&i| {
            !args[i].starts_with('-')
                && (i == 0 || !matches!(args[i - 1].as_str(), "--out" | "--ranks"))
        })
        .collect();
    if ladders.len() > 1 {
        let options: Vec<String> = (0..args.len())
            .filter(|i| !ladders.contains(i))
            .map(|i| args[i].clone())
            .collect();
        let out_pos = options.iter().position(|a| a == "--out");
        let mut worst = 0;
        for &l in &ladders {
            let mut one = options.clone();
            if let Some(k) = out_pos {
                let stem = Path::new(&args[l])
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default();
                one[k + 1] = Path::new(&options[k + 1]).join(stem).display().to_string();
            }
            one.push(args[l].clone());
            worst = worst.max(main(&one));
        }
        return worst;
    }
    match parse_args(args) {
        Ok(Some(b)) => run(&b),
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
