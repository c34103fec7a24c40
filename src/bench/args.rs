//! The command line of `fracporo bench LADDER.toml`: its help text and [`BenchArgs`].

use super::runner::Args;
use std::path::PathBuf;

pub(super) const HELP: &str = "\
fracporo bench - run a ladder of cases and write a work-precision report

USAGE:
    fracporo bench LADDER.toml [--out DIR] [--ranks N] [--repeat N] [--quick]
    fracporo bench --all [--benches DIR] [--report FILE] [--out DIR] [--ranks N] [--repeat N]
                   [--quick]
    fracporo bench LADDER.toml LADDER.toml ... --report FILE
    fracporo bench --triad

OPTIONS:
    --out DIR      Output directory (default out/bench/<ladder name>); point k runs in DIR/point_k.
                   With several ladders: ladder x.toml runs in DIR/x (default out/bench).
    --ranks N      Run every point on N MPI ranks (overrides the ladder's `ranks`).
    --repeat N     Run every point N times, in rounds of the whole ladder; a point's figures
                   are those of its fastest run, every run's time is in the CSV (overrides the
                   ladder's `repeat`; run r of point k in DIR/point_k_runr).
    --quick        Only the first 2 points of each series.
    --all          Every *.toml ladder of the --benches directory (default benches), sorted.
    --report FILE  One markdown report of all the ladders run (default DIR/performance.md), with
                   each work-precision plot copied to FILE's directory/<FILE stem>/<ladder>.png,
                   wall time per phase, peak memory, solver figures and 2-rank speed-ups, e.g.
                   `fracporo bench --all --report docs/performance.md`.
    --reuse        Run nothing: rebuild the CSV, plots and reports from the point directories
                   (and DIR/bandwidth.txt) an earlier run with the same ladder and --out left.
    --triad        Print the STREAM-triad bandwidth (1 and 2 threads) and exit.
    -h, --help     This text.

Writes DIR/work_precision.csv (one row per point), DIR/work_precision.png (log-log error against
wall time), DIR/error_vs_dofs.png and DIR/report.md. Ladder format: benches/README.md.
Exit codes: 0 every point ran, 1 some point failed, 2 bad input.
";

/// Command-line arguments of `fracporo bench`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BenchArgs {
    pub ladder: PathBuf,
    pub out: Option<PathBuf>,
    pub ranks: Option<u32>,
    pub quick: bool,
    /// Rebuild the outputs from the point directories of an earlier run instead of running.
    pub reuse: bool,
    /// Runs of every point (overrides the ladder's `repeat`).
    pub repeat: Option<u32>,
}

/// Parses the arguments after `bench`. `Ok(None)` means help was asked for.
pub fn parse_args(args: &[String]) -> Result<Option<BenchArgs>, String> {
    let mut b = BenchArgs::default();
    let mut ladder = None;
    let mut it = Args::new(args);
    while let Some(a) = it.next() {
        match a.key {
            "-h" | "--help" => return Ok(None),
            "--quick" => b.quick = true,
            "--reuse" => b.reuse = true,
            "--out" => b.out = Some(it.value(&a)?.into()),
            "--ranks" => b.ranks = Some(it.count(&a)?),
            "--repeat" => b.repeat = Some(it.count(&a)?),
            key if key.starts_with('-') => {
                return Err(format!(
                    "unknown option `{}` for bench (options are --out, --ranks, --repeat, \
                     --quick, --reuse, --all, --report, --benches, --triad)",
                    a.arg
                ))
            }
            _ if ladder.is_none() => ladder = Some(PathBuf::from(a.arg)),
            _ => {
                return Err(format!(
                    "unexpected argument `{}`: give one ladder file",
                    a.arg
                ))
            }
        }
    }
    b.ladder = ladder.ok_or("missing ladder file: fracporo bench LADDER.toml")?;
    Ok(Some(b))
}
