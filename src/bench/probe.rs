//! What a bench point's stdout says about the solve (when the ladder passes `-log_view`,
//! `-mat_view ::ascii_info` and hypre's `..._pc_hypre_boomeramg_print_statistics`), the
//! STREAM-triad bandwidth of this machine, and the memory-bandwidth bound of a Krylov solve.

use std::collections::BTreeMap;
use std::hint::black_box;
use std::time::Instant;

/// PETSc `-log_view` events the bench reads (count and max time over ranks, summed over stages).
pub const EVENTS: [&str; 7] = [
    "MatMult",
    "PCSetUp",
    "PCApply",
    "KSPSolve",
    "FpJacobian",
    "FpPattern",
    "FpResidual",
];

/// How many bytes a kernel of [`KERNELS`] moves per flop PETSc logs for it, at the least.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Traffic {
    /// A sparse-matrix kernel (product, SOR sweep, triangular solve): two flops per stored
    /// non-zero read, the bytes per non-zero of the matrix format ([`Probe::matrix_bytes_per_flop`]).
    Matrix,
    /// A vector kernel: these bytes per flop (8 per double read or written).
    Vector(f64),
}

/// The PETSc events whose memory traffic [`Probe::kernel_traffic`] counts, from their logged
/// flops: the leaf kernels of a Krylov solve, none of which contains another logged event (so
/// that no flop is counted twice). Left out: events around other events (`MatResidual` is a
/// `MatMult` and a `VecAYPX`, `VecNormalize` a `VecNorm` and a `VecScale`, `KSPGMRESOrthog`,
/// `PCApply`, `KSPSolve`), set-up products (`MatPtAP`, `MatMatMult`), kernels that log no flops
/// (`VecCopy`, `VecSet`, the scatters) and whatever hypre does (it logs nothing to PETSc).
/// Vector bytes per flop: `VecMDot` and `VecMAXPY` read (and write) 8 B per element per vector
/// for 2 flops (the shared vector not counted), `VecNorm` 8 B for 2, `VecDot` 16 B for 2,
/// `VecAXPY`, `VecAYPX` and `VecWAXPY` 24 B for 2, `VecAXPBY` 24 B for 3, `VecAXPBYCZ` 32 B for
/// 5, `VecScale` 16 B for 1, `VecPointwiseMult` 24 B for 1.
pub const KERNELS: [(&str, Traffic); 22] = [
    ("MatMult", Traffic::Matrix),
    ("MatMultAdd", Traffic::Matrix),
    ("MatMultTranspose", Traffic::Matrix),
    ("MatMultTransposeAdd", Traffic::Matrix),
    ("MatSOR", Traffic::Matrix),
    ("MatSolve", Traffic::Matrix),
    ("MatSolveAdd", Traffic::Matrix),
    ("MatForwardSolve", Traffic::Matrix),
    ("MatBackwardSolve", Traffic::Matrix),
    ("VecMDot", Traffic::Vector(4.0)),
    ("VecMTDot", Traffic::Vector(4.0)),
    ("VecMAXPY", Traffic::Vector(4.0)),
    ("VecNorm", Traffic::Vector(4.0)),
    ("VecDot", Traffic::Vector(8.0)),
    ("VecTDot", Traffic::Vector(8.0)),
    ("VecAXPY", Traffic::Vector(12.0)),
    ("VecAYPX", Traffic::Vector(12.0)),
    ("VecWAXPY", Traffic::Vector(12.0)),
    ("VecAXPBY", Traffic::Vector(8.0)),
    ("VecAXPBYCZ", Traffic::Vector(6.4)),
    ("VecScale", Traffic::Vector(16.0)),
    ("VecPointwiseMult", Traffic::Vector(24.0)),
];

/// One kernel of [`KERNELS`] in `-log_view`, summed over the stages.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Kernel {
    pub calls: u64,
    /// Max time over ranks (s).
    pub seconds: f64,
    /// Flops summed over ranks (from the `Total Mflop/s` column: 10^6 x that x the max time).
    pub flops: f64,
}

/// Facts parsed from one run's stdout. Every field is `None` when the output did not have it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Probe {
    /// Event name -> (calls, seconds), summed over the `-log_view` stages.
    pub events: BTreeMap<String, (u64, f64)>,
    /// The events of [`KERNELS`] that `-log_view` printed, with their flops.
    pub kernels: BTreeMap<String, Kernel>,
    /// The largest matrix of `-mat_view ::ascii_info`: type, rows, block size, non-zeros.
    pub mat_type: Option<String>,
    pub mat_rows: Option<u64>,
    pub mat_bs: Option<u64>,
    pub mat_nonzeros: Option<u64>,
    /// hypre BoomerAMG complexities of the first hierarchy printed (`print_statistics`).
    pub amg_operator_complexity: Option<f64>,
    pub amg_cycle_complexity: Option<f64>,
}

fn after<'a>(line: &'a str, key: &str) -> Option<&'a str> {
    line.find(key).map(|i| &line[i + key.len()..])
}

fn leading_number<T: std::str::FromStr>(s: &str) -> Option<T> {
    let s = s.trim_start();
    let end = s
        .find(|c: char| !(c.is_ascii_digit() || ".eE+-".contains(c)))
        .unwrap_or(s.len());
    s[..end].parse().ok()
}

impl Probe {
    /// Parses PETSc/hypre text output (rank 0's stdout).
    pub fn parse(text: &str) -> Probe {
        let mut p = Probe::default();
        let mut in_log = false;
        let mut cur_type: Option<String> = None;
        let mut cur_rows: Option<u64> = None;
        let mut cur_bs: Option<u64> = None;
        let mut in_complexity = false;
        for line in text.lines() {
            let t = line.trim();
            if t.starts_with("Event                Count") {
                in_log = true;
            }
            if in_log {
                // Columns: name, count (max, ratio), time (max, ratio), flop (max, ratio),
                // messages, lengths, reductions, 5 global and 5 stage percentages, Mflop/s.
                let f: Vec<&str> = t.split_whitespace().collect();
                let counted = (f.len() > 4)
                    .then(|| (f[1].parse::<u64>(), f[3].parse::<f64>()))
                    .and_then(|(n, s)| Some((n.ok()?, s.ok()?)));
                if let Some((n, s)) = counted {
                    if EVENTS.contains(&f[0]) {
                        let e = p.events.entry(f[0].to_string()).or_insert((0, 0.0));
                        e.0 += n;
                        e.1 += s;
                    }
                    let kernel = KERNELS.iter().any(|(k, _)| *k == f[0]);
                    let mflops = f
                        .get(20)
                        .filter(|_| kernel)
                        .and_then(|v| v.parse::<f64>().ok());
                    if let Some(mflops) = mflops {
                        let e = p.kernels.entry(f[0].to_string()).or_default();
                        e.calls += n;
                        e.seconds += s;
                        e.flops += mflops * 1e6 * s;
                    }
                }
            }
            if let Some(v) = t.strip_prefix("type: ") {
                cur_type = Some(v.trim().to_string());
                cur_rows = None;
                cur_bs = None;
            }
            if t.starts_with("rows=") {
                cur_rows = after(t, "rows=").and_then(leading_number);
                cur_bs = after(t, "bs=").and_then(leading_number).or(Some(1));
            }
            if let Some(v) = after(t, "total: nonzeros=") {
                let nnz: Option<u64> = leading_number(v);
                if nnz > p.mat_nonzeros {
                    p.mat_nonzeros = nnz;
                    p.mat_type = cur_type.clone();
                    p.mat_rows = cur_rows;
                    p.mat_bs = cur_bs;
                }
            }
            if t.starts_with("Complexity:") {
                // hypre prints the set-up block (grid, operator, memory) and then the solver
                // block (grid, operator, cycle); the first hierarchy's values are kept.
                in_complexity = p.amg_cycle_complexity.is_none();
            }
            if in_complexity {
                if let Some(v) = after(t, "operator = ") {
                    if p.amg_operator_complexity.is_none() {
                        p.amg_operator_complexity = leading_number(v);
                    }
                }
                if let Some(v) = after(t, "cycle = ") {
                    p.amg_cycle_complexity = leading_number(v);
                    in_complexity = false;
                }
            }
        }
        p
    }

    /// (calls, seconds) of an event, if `-log_view` printed it.
    pub fn event(&self, name: &str) -> Option<(u64, f64)> {
        self.events.get(name).copied()
    }

    /// Bytes one pass over the matrix reads: AIJ 12 per non-zero (value + column index) plus the
    /// row pointers; BAIJ with block size b: 8 per non-zero plus 4 per block and the block-row
    /// pointers.
    pub fn matrix_bytes(&self) -> Option<f64> {
        let (nnz, rows) = (self.mat_nonzeros? as f64, self.mat_rows? as f64);
        let bs = self.baij_block_size().unwrap_or(1.0);
        Some(nnz * self.nonzero_bytes() + 4.0 * (rows / bs + 1.0))
    }

    /// The block size of the largest matrix when it is BAIJ (`None` for AIJ, or without
    /// `-mat_view`).
    fn baij_block_size(&self) -> Option<f64> {
        let blocked = self.mat_type.as_deref().is_some_and(|t| t.contains("baij"));
        blocked.then(|| self.mat_bs.unwrap_or(1).max(1) as f64)
    }

    /// Bytes per stored non-zero of the largest matrix's format: AIJ 12 (value and column index);
    /// BAIJ with block size b, 8 plus a 4-byte block index per b^2 non-zeros.
    fn nonzero_bytes(&self) -> f64 {
        match self.baij_block_size() {
            Some(b) => 8.0 + 4.0 / (b * b),
            None => 12.0,
        }
    }

    /// Bytes a sparse-matrix kernel reads per logged flop (two flops per non-zero): AIJ 6; BAIJ
    /// with block size b, (8 + 4 / b^2) / 2. The row pointers are left out. The format is that of
    /// the largest matrix (AIJ when `-mat_view` did not print one; the hierarchies PETSc builds,
    /// fpsa's levels and the split blocks, are AIJ).
    pub fn matrix_bytes_per_flop(&self) -> f64 {
        self.nonzero_bytes() / 2.0
    }

    /// The memory traffic of the kernels of [`KERNELS`] in the whole run, a lower bound from their
    /// logged flops ([`Traffic`]), and their time: (bytes summed over ranks, seconds summed over
    /// the kernels, each the max over ranks). Unlike [`Probe::iteration_bytes`] this needs no model
    /// of the preconditioner: it counts every product and sweep that was made, on every level of
    /// a PETSc multigrid (`fpsa`, `gamg`) and in every split, and leaves out what hypre does
    /// inside its own V-cycles. The few products of the preconditioner set-up (power iterations
    /// for the smoothing weights, eigenvalue estimates) are in it too. None without a kernel that
    /// logged flops.
    pub fn kernel_traffic(&self) -> Option<(f64, f64)> {
        let per_matrix_flop = self.matrix_bytes_per_flop();
        let mut bytes = 0.0;
        let mut seconds = 0.0;
        for (name, traffic) in KERNELS {
            if let Some(k) = self.kernels.get(name) {
                bytes += k.flops
                    * match traffic {
                        Traffic::Matrix => per_matrix_flop,
                        Traffic::Vector(b) => b,
                    };
                seconds += k.seconds;
            }
        }
        (bytes > 0.0).then_some((bytes, seconds))
    }

    /// Lower bound of the bytes moved by one MatMult: the matrix, x read, y written.
    pub fn matmult_bytes(&self) -> Option<f64> {
        Some(self.matrix_bytes()? + 16.0 * self.mat_rows? as f64)
    }

    /// Lower bound of the bytes moved by one preconditioned Krylov iteration: one MatMult; the
    /// hypre hierarchy's V-cycle smoother sweeps (cycle complexity) and one residual per level
    /// (operator complexity) over matrices of the same bytes per non-zero as the fine AIJ matrix;
    /// and 10 vectors of the fine size (the Krylov method's dots and updates). None without hypre's
    /// complexities (another PC, e.g. `fpsa`, or no `print_statistics`): one MatMult alone would
    /// understate a multilevel iteration several times over.
    pub fn iteration_bytes(&self) -> Option<f64> {
        let passes = 1.0 + self.amg_cycle_complexity? + self.amg_operator_complexity?;
        let aij = 12.0 * self.mat_nonzeros? as f64 + 4.0 * self.mat_rows? as f64;
        Some(self.matrix_bytes()? + (passes - 1.0) * aij + 80.0 * self.mat_rows? as f64)
    }
}

/// STREAM triad `a[i] = b[i] + s c[i]` on `threads` threads, each on its own arrays of `n`
/// doubles; best of `reps` repetitions. Returns GB/s (10^9 bytes, 24 bytes per element and
/// thread: two reads and one write, write-allocate not counted, as STREAM does).
pub fn triad_gbs(n: usize, threads: usize, reps: usize) -> f64 {
    let threads = threads.max(1);
    let mut best = f64::INFINITY;
    let mut arrays: Vec<(Vec<f64>, Vec<f64>, Vec<f64>)> = (0..threads)
        .map(|_| (vec![0.0; n], vec![1.0; n], vec![2.0; n]))
        .collect();
    for rep in 0..reps.max(1) {
        let s = 3.0 + rep as f64 * 1e-3;
        let barrier = std::sync::Barrier::new(threads);
        let times: Vec<f64> = std::thread::scope(|scope| {
            let handles: Vec<_> = arrays
                .iter_mut()
                .map(|(a, b, c)| {
                    let barrier = &barrier;
                    scope.spawn(move || {
                        barrier.wait();
                        let t0 = Instant::now();
                        for ((ai, bi), ci) in a.iter_mut().zip(b.iter()).zip(c.iter()) {
                            *ai = bi + s * ci;
                        }
                        black_box(&a[..]);
                        t0.elapsed().as_secs_f64()
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().expect("triad thread"))
                .collect()
        });
        let slowest = times.iter().cloned().fold(0.0, f64::max);
        best = best.min(slowest);
    }
    let check: f64 = arrays.iter().map(|(a, _, _)| a[n / 2]).sum();
    black_box(check);
    24.0 * n as f64 * threads as f64 / best / 1e9
}

/// The machine's streaming bandwidth, measured now.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bandwidth {
    /// GB/s of one thread and of two threads together.
    pub one: f64,
    pub two: f64,
    /// 1-minute load average when measured (`/proc/loadavg`), if readable.
    pub load: Option<f64>,
}

/// Elements per array of the measurement: 3 arrays of 4 Mi doubles (96 MiB per thread), far
/// beyond the caches.
pub const TRIAD_N: usize = 4 << 20;

/// Measures [`Bandwidth`] (about a second).
pub fn measure_bandwidth() -> Bandwidth {
    let load = std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|v| v.parse().ok()));
    Bandwidth {
        one: triad_gbs(TRIAD_N, 1, 10),
        two: triad_gbs(TRIAD_N, 2, 10),
        load,
    }
}

/// Figures of one successful point, derived from its summary, its [`Probe`], its peak memory and
/// the bandwidth measured in the same bench run. `None` where an input is missing.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Metrics {
    /// Largest Krylov iterations per Newton iteration of any step.
    pub krylov_per_newton_max: Option<f64>,
    /// Triangles per second per core of one Jacobian assembly (`FpJacobian`, max over ranks).
    pub assembly_cells_per_s_per_core: Option<f64>,
    /// The same without the first assembly's pattern (`FpJacobian` less `FpPattern`, per
    /// assembly): the rate of assembling values into a known pattern. `None` without `FpPattern`.
    pub values_cells_per_s_per_core: Option<f64>,
    /// Peak resident set of the largest process per million DOFs (MB).
    pub rss_mb_per_mdof: Option<f64>,
    /// Bytes of one Krylov iteration ([`Probe::iteration_bytes`]).
    pub iteration_bytes: Option<f64>,
    /// Bandwidth bound of the solve: iteration bytes x Krylov iterations / bandwidth (s).
    pub bound_s: Option<f64>,
    /// `KSPSolve` time (s) and its ratio to the bound.
    pub ksp_solve_s: Option<f64>,
    pub solve_over_bound: Option<f64>,
    /// Time of one MatMult over its own bandwidth bound.
    pub matmult_over_bound: Option<f64>,
    /// The kernels' traffic ([`Probe::kernel_traffic`], bytes), their time (s), that traffic over
    /// the bandwidth (s), the time over that bound, and the kernels' time over `KSPSolve`'s.
    pub kernel_bytes: Option<f64>,
    pub kernel_s: Option<f64>,
    pub kernel_bound_s: Option<f64>,
    pub kernel_over_bound: Option<f64>,
    pub kernel_share: Option<f64>,
}

/// The bandwidth that applies to a run on `ranks` processes (GB/s): one thread's, or two threads'
/// together for two or more ranks (this machine has two cores).
pub fn bandwidth_for(bw: &Bandwidth, ranks: u32) -> f64 {
    if ranks >= 2 {
        bw.two
    } else {
        bw.one
    }
}

impl Metrics {
    pub fn of(
        s: &crate::output::summary::Summary,
        probe: &Probe,
        peak_rss_kb: Option<u64>,
        bw: Option<&Bandwidth>,
    ) -> Metrics {
        let mut m = Metrics {
            krylov_per_newton_max: s
                .krylov_per_step
                .iter()
                .zip(&s.newton_per_step)
                .filter(|(_, n)| **n > 0)
                .map(|(k, n)| *k as f64 / *n as f64)
                .reduce(f64::max),
            ..Default::default()
        };
        let ranks = s.ranks.max(1);
        if let Some((n, t)) = probe
            .event("FpJacobian")
            .filter(|(n, t)| *n > 0 && *t > 0.0)
        {
            let per_assembly = t / n as f64;
            m.assembly_cells_per_s_per_core =
                Some(s.mesh.cells as f64 / ranks as f64 / per_assembly);
            if let Some((_, tp)) = probe
                .event("FpPattern")
                .filter(|(np, tp)| *np > 0 && t > *tp)
            {
                let per_values = (t - tp) / n as f64;
                m.values_cells_per_s_per_core =
                    Some(s.mesh.cells as f64 / ranks as f64 / per_values);
            }
        }
        let dofs: u64 = s.dofs.values().sum();
        if let Some(kb) = peak_rss_kb.filter(|_| dofs > 0) {
            m.rss_mb_per_mdof = Some(kb as f64 / 1024.0 / (dofs as f64 / 1e6));
        }
        m.iteration_bytes = probe.iteration_bytes();
        m.ksp_solve_s = probe.event("KSPSolve").map(|e| e.1);
        if let Some((bytes, t)) = probe.kernel_traffic() {
            m.kernel_bytes = Some(bytes);
            m.kernel_s = Some(t);
            m.kernel_share = m.ksp_solve_s.filter(|&k| k > 0.0).map(|k| t / k);
        }
        if let Some(bw) = bw {
            let gbs = bandwidth_for(bw, ranks) * 1e9;
            m.bound_s = m
                .iteration_bytes
                .map(|b| b * s.krylov_iterations as f64 / gbs);
            m.solve_over_bound = match (m.ksp_solve_s, m.bound_s) {
                (Some(t), Some(b)) if b > 0.0 => Some(t / b),
                _ => None,
            };
            if let (Some(b), Some(t)) = (m.kernel_bytes, m.kernel_s) {
                let bound = b / gbs;
                m.kernel_bound_s = Some(bound);
                m.kernel_over_bound = Some(t / bound);
            }
            if let (Some((n, t)), Some(b)) = (probe.event("MatMult"), probe.matmult_bytes()) {
                if n > 0 && b > 0.0 {
                    m.matmult_over_bound = Some(t / n as f64 / (b / gbs));
                }
            }
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LOG: &str = "\
Mat Object: 1 MPI process
  type: seqaij
  rows=9322, cols=9322, bs=2
  total: nonzeros=121820, allocated nonzeros=128316
Mat Object: 1 MPI process
  type: hypre
  rows=9322, cols=9322
     Complexity:    grid = 1.455911
                operator = 2.519946
                memory = 2.861863
     Complexity:    grid = 1.455911
                operator = 2.519946
                   cycle = 5.039760
Event                Count      Time (sec)     Flop
--- Event Stage 0: Main Stage
--- Event Stage 3: Solve
MatMult               10 1.0 1.2897e-01 1.0 3.83e+07 1.0 0.0e+00 0.0e+00 0.0e+00  3 62
FpJacobian             1 1.0 3.1189e-01 1.0 3.13e+06 1.0 0.0e+00 0.0e+00 0.0e+00  6  5
--- Event Stage 4: Output
MatMult                2 1.0 1.0e-02 1.0 3.83e+07 1.0 0.0e+00 0.0e+00 0.0e+00  3 62
";

    #[test]
    fn parses_log_view_mat_info_and_hypre_statistics() {
        let p = Probe::parse(LOG);
        assert_eq!(p.mat_type.as_deref(), Some("seqaij"));
        assert_eq!(
            (p.mat_rows, p.mat_bs, p.mat_nonzeros),
            (Some(9322), Some(2), Some(121820))
        );
        assert_eq!(p.amg_operator_complexity, Some(2.519946));
        assert_eq!(p.amg_cycle_complexity, Some(5.03976));
        let (n, t) = p.event("MatMult").unwrap();
        assert_eq!(n, 12);
        assert!((t - 0.13897).abs() < 1e-12);
        assert_eq!(p.event("FpJacobian"), Some((1, 0.31189)));
        assert_eq!(p.event("PCApply"), None);
        let aij = 12.0 * 121820.0 + 4.0 * 9323.0;
        assert_eq!(p.matrix_bytes(), Some(aij));
        let it = p.iteration_bytes().unwrap();
        let expect = aij + (5.03976 + 2.519946) * (12.0 * 121820.0 + 4.0 * 9322.0) + 80.0 * 9322.0;
        assert!((it - expect).abs() < 1e-6 * expect, "{it} {expect}");
    }

    /// The assembly rate per `FpJacobian` call, and without the first call's `FpPattern`.
    #[test]
    fn assembly_rates_with_and_without_the_pattern() {
        let log = "Event                Count      Time (sec)\n\
                   FpJacobian             3 1.0 4.0000e+00 1.0 0.0e+00 0.0 0.0e+00 0.0e+00 0.0e+00  5  0\n\
                   FpPattern              1 1.0 2.5000e+00 1.0 0.0e+00 0.0 0.0e+00 0.0e+00 0.0e+00  3  0\n";
        let mut s = crate::output::summary::Summary {
            ranks: 2,
            ..Default::default()
        };
        s.mesh.cells = 1_000_000;
        let m = Metrics::of(&s, &Probe::parse(log), None, None);
        let close = |a: Option<f64>, b: f64| (a.unwrap() - b).abs() < 1e-9 * b;
        assert!(close(
            m.assembly_cells_per_s_per_core,
            1e6 / 2.0 / (4.0 / 3.0)
        ));
        assert!(close(
            m.values_cells_per_s_per_core,
            1e6 / 2.0 / (1.5 / 3.0)
        ));
        let without = Probe::parse(&log.replace("FpPattern", "FpOther"));
        let m = Metrics::of(&s, &without, None, None);
        assert!(m.assembly_cells_per_s_per_core.is_some());
        assert_eq!(m.values_cells_per_s_per_core, None);
    }

    #[test]
    fn baij_counts_one_index_per_block() {
        let p = Probe {
            mat_type: Some("seqbaij".into()),
            mat_rows: Some(100),
            mat_bs: Some(2),
            mat_nonzeros: Some(1000),
            ..Default::default()
        };
        assert_eq!(p.matrix_bytes(), Some(8000.0 + 1000.0 + 4.0 * 51.0));
        assert!(Probe::parse("nothing here").matrix_bytes().is_none());
        // No hypre complexities (fpsa, or no print_statistics): no iteration bound.
        assert!(p.iteration_bytes().is_none());
    }

    /// The kernels' traffic from their logged flops (the `Total Mflop/s` column times the max
    /// time, summed over stages), AIJ and BAIJ; events around other events are not counted.
    #[test]
    fn kernel_traffic_from_logged_flops() {
        let line = |name: &str, calls: u32, secs: f64, mflops: u32| {
            format!(
                "{name:<22}{calls:>3} 1.0 {secs:.4e} 1.0 1.00e+09 1.0 0.0e+00 0.0e+00 0.0e+00  \
                 3  4  0  0  0   3  4  0  0  0 {mflops:>5}\n"
            )
        };
        let mut log = String::from("Event                Count      Time (sec)     Flop\n");
        log += "--- Event Stage 3: Solve\n";
        log += &line("MatMult", 10, 2.0, 1000); // 2e9 flops
        log += &line("MatSOR", 20, 4.0, 500); // 2e9 flops
        log += &line("MatResidual", 10, 3.0, 1000); // around MatMult: not counted
        log += &line("VecMDot", 5, 0.5, 2000); // 1e9 flops
        log += &line("VecScale", 5, 0.1, 1000); // 1e8 flops
        log += "--- Event Stage 4: Output\n";
        log += &line("MatMult", 2, 1.0, 1000); // 1e9 flops
        log += &line("KSPSolve", 1, 20.0, 700);
        let p = Probe::parse(&log);
        assert_eq!(
            p.kernels.get("MatMult"),
            Some(&Kernel {
                calls: 12,
                seconds: 3.0,
                flops: 3e9
            })
        );
        assert!(!p.kernels.contains_key("MatResidual"));
        let (bytes, secs) = p.kernel_traffic().unwrap();
        let expect = 6.0 * (3e9 + 2e9) + 4.0 * 1e9 + 16.0 * 1e8;
        assert!((bytes - expect).abs() < 1e-9 * expect, "{bytes} {expect}");
        assert!((secs - 7.6).abs() < 1e-12, "{secs}");
        // BAIJ with block size 2: 9 B per non-zero, 4.5 per flop.
        let baij = Probe {
            mat_type: Some("mpibaij".into()),
            mat_bs: Some(2),
            ..p.clone()
        };
        let expect = 4.5 * 5e9 + 4.0 * 1e9 + 16.0 * 1e8;
        let (bytes, _) = baij.kernel_traffic().unwrap();
        assert!((bytes - expect).abs() < 1e-9 * expect, "{bytes} {expect}");
        // The metrics: over 10 GB/s; the share of KSPSolve (20 s; not a kernel).
        let s = crate::output::summary::Summary::default();
        let bw = Bandwidth {
            one: 10.0,
            two: 20.0,
            load: None,
        };
        let m = Metrics::of(&s, &Probe::parse(&log), None, Some(&bw));
        let bytes = 6.0 * 5e9 + 4.0 * 1e9 + 16.0 * 1e8;
        let close = |a: Option<f64>, b: f64| (a.unwrap() - b).abs() < 1e-9 * b.abs();
        assert!(close(m.kernel_bytes, bytes));
        assert!(close(m.kernel_s, 7.6));
        assert!(close(m.kernel_bound_s, bytes / 10e9));
        assert!(close(m.kernel_over_bound, 7.6 / (bytes / 10e9)));
        assert!(close(m.kernel_share, 7.6 / 20.0));
        // No kernel with flops: nothing.
        let none = Probe::parse(&line("FpJacobian", 1, 1.0, 0));
        assert_eq!(none.kernel_traffic(), None);
    }

    #[test]
    fn triad_gives_a_positive_finite_bandwidth() {
        let g = triad_gbs(1 << 16, 2, 2);
        assert!(g.is_finite() && g > 0.0, "{g}");
    }
}
