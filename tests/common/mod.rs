//! Helpers for tests that run the `fracporo` binary in a child process (PETSc initializes once per
//! process), on 1 rank or under `mpirun -n 2`.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_fracporo")
}

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A fresh output directory under the target directory.
pub fn out_dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// `fracporo run ARGS... -skip_petscrc` on `ranks` ranks (under `mpirun` from 2 on) in the
/// repository, killed by `timeout` after `limit_s` seconds; asserts that it was not.
pub fn run_limited(ranks: usize, args: &[&str], limit_s: u32, without_env: &[&str]) -> Output {
    let mut cmd = Command::new("timeout");
    cmd.arg(limit_s.to_string());
    if ranks > 1 {
        cmd.args([
            "mpirun",
            "--allow-run-as-root",
            "--oversubscribe",
            "-n",
            &ranks.to_string(),
        ]);
    }
    cmd.arg(bin())
        .arg("run")
        .args(args)
        .arg("-skip_petscrc")
        .current_dir(repo())
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1");
    for v in without_env {
        cmd.env_remove(v);
    }
    let o = cmd.output().expect("spawn fracporo");
    assert_ne!(o.status.code(), Some(124), "fracporo timed out: {args:?}");
    o
}

/// `fracporo run CASE --out OUT ARGS... -skip_petscrc` on `ranks` ranks, not started.
pub fn command(ranks: usize, case: &Path, out: &Path, args: &[&str]) -> Command {
    let mut cmd = if ranks == 1 {
        Command::new(bin())
    } else {
        let mut c = Command::new("mpirun");
        c.args([
            "--allow-run-as-root",
            "--oversubscribe",
            "-n",
            &ranks.to_string(),
            bin(),
        ]);
        c
    };
    cmd.current_dir(repo())
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .arg("run")
        .arg(case)
        .arg("--out")
        .arg(out)
        .args(args)
        .arg("-skip_petscrc");
    cmd
}

/// Runs `fracporo run CASE --out OUT ARGS... -skip_petscrc` on `ranks` ranks.
pub fn run(ranks: usize, case: &Path, out: &Path, args: &[&str]) -> Output {
    command(ranks, case, out, args)
        .output()
        .expect("spawn fracporo")
}

/// Runs and asserts success, returning the parsed summary.
pub fn run_ok(ranks: usize, case: &Path, out: &Path, args: &[&str]) -> serde_json::Value {
    let o = run(ranks, case, out, args);
    assert!(
        o.status.success(),
        "fracporo failed on {ranks} rank(s): {}\nstdout:\n{}\nstderr:\n{}",
        case.display(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    summary(out)
}

pub fn summary(out: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(out.join("summary.json")).expect("summary.json written");
    serde_json::from_str(&text).expect("summary.json is JSON")
}

pub fn num(v: &serde_json::Value, path: &[&str]) -> f64 {
    let mut x = v;
    for p in path {
        x = &x[*p];
    }
    x.as_f64()
        .unwrap_or_else(|| panic!("summary has no number at {path:?}: {v}"))
}

/// The DataArray `name` of a VTU file.
fn vtu_named(path: &Path, name: &str) -> fracporo::output::VtuArray {
    fracporo::output::read_vtu_arrays(path)
        .unwrap_or_else(|e| panic!("read {}: {e}", path.display()))
        .into_iter()
        .find(|a| a.name == name)
        .unwrap_or_else(|| panic!("no array {name} in {}", path.display()))
}

/// The `Source` files of a .pvtu, as paths.
pub fn pvtu_pieces(path: &Path) -> Vec<PathBuf> {
    let text = std::fs::read_to_string(path).expect("read pvtu");
    let dir = path.parent().unwrap();
    text.split("<Piece Source=\"")
        .skip(1)
        .map(|s| dir.join(&s[..s.find('"').unwrap()]))
        .collect()
}

/// The bytes of array `name` in mesh order: from a .vtu directly; from a .pvtu by putting the
/// values of every piece at the mesh numbers of its points (`node_id`) or cells (`cell_id`).
fn output_bytes(path: &Path, name: &str) -> Vec<u8> {
    if !path.extension().is_some_and(|e| e == "pvtu") {
        return vtu_named(path, name).bytes;
    }
    let mut out: Vec<u8> = Vec::new();
    let pieces = pvtu_pieces(path);
    assert!(!pieces.is_empty(), "{}: no pieces", path.display());
    for piece in pieces {
        let a = vtu_named(&piece, name);
        let ids = match a.section.as_str() {
            "PointData" | "Points" => "node_id",
            "CellData" => "cell_id",
            s => panic!(
                "{name} of {}: no mesh numbers for section {s}",
                piece.display()
            ),
        };
        let ids = vtu_named(&piece, ids).i64s();
        let width = a.bytes.len() / ids.len();
        for (k, &id) in ids.iter().enumerate() {
            let at = id as usize * width;
            if out.len() < at + width {
                out.resize(at + width, 0);
            }
            out[at..at + width].copy_from_slice(&a.bytes[k * width..(k + 1) * width]);
        }
    }
    out
}

/// The output file of `stem` in `dir`: `stem.vtu` (one rank) or `stem.pvtu` (several).
pub fn output_file(dir: &Path, stem: &str) -> PathBuf {
    let vtu = dir.join(format!("{stem}.vtu"));
    if vtu.exists() {
        vtu
    } else {
        dir.join(format!("{stem}.pvtu"))
    }
}

/// Reads a Float64 DataArray named `name` from a VTU file (or, in mesh order, from the pieces of a
/// PVTU file).
pub fn vtu_array(path: &Path, name: &str) -> Vec<f64> {
    output_bytes(path, name)
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

/// Reads an Int64 DataArray (e.g. "connectivity").
pub fn vtu_array_i64(path: &Path, name: &str) -> Vec<i64> {
    vtu_named(path, name).i64s()
}

/// Observed order of `err` against DOF count in 2D: err ~ N^(-rate/2), i.e. h^rate.
pub fn rate(n0: f64, e0: f64, n1: f64, e1: f64) -> f64 {
    -2.0 * (e1 / e0).ln() / (n1 / n0).ln()
}

/// A case file written next to the test outputs, from an existing case with its `[time]` (and
/// everything after it) replaced by `tail`.
pub fn case_with_tail(base: &str, name: &str, tail: &str) -> PathBuf {
    let text = std::fs::read_to_string(repo().join(base)).unwrap();
    let head = &text[..text.find("[time]").expect("case has [time]")];
    let dir = out_dir(&format!("case_{name}"));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, format!("{head}{tail}")).unwrap();
    p
}

/// Runs `case` (a path below the repository) into `out` with `sets` (`key=value` overrides), PETSc
/// `options` and `-log_view`; asserts success and returns the summary and the call counts of
/// `events` ([`log_view_counts`]).
pub fn run_with_events(
    ranks: usize,
    case: &str,
    out: &Path,
    sets: &[&str],
    options: &[&str],
    events: &[&str],
) -> (serde_json::Value, Vec<usize>) {
    let mut args = Vec::new();
    for s in sets {
        args.push("--set");
        args.push(*s);
    }
    args.extend_from_slice(options);
    args.push("-log_view");
    let o = run(ranks, &repo().join(case), out, &args);
    assert!(
        o.status.success(),
        "{case} {options:?} on {ranks} rank(s): {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let counts = log_view_counts(&String::from_utf8_lossy(&o.stdout), events);
    (summary(out), counts)
}

/// Sums the call counts of each named event over all stages of a `-log_view` report.
pub fn log_view_counts(stdout: &str, events: &[&str]) -> Vec<usize> {
    events
        .iter()
        .map(|e| {
            stdout
                .lines()
                .filter(|l| l.split_whitespace().next() == Some(*e))
                .filter_map(|l| l.split_whitespace().nth(1)?.parse::<usize>().ok())
                .sum()
        })
        .collect()
}

/// Options that converge a step to the resolution of its unknowns, for the mass-balance tests:
/// MUMPS LU plus two Newton corrections with the true residual, and the round-off floor of the
/// balance (`-fp_mass_balance`). One LU solve alone leaves the coupled rows above it.
pub const CONVERGED_BALANCE: &[&str] = &[
    "-fp_mass_balance",
    "-options_file",
    "petsc-options/poro-direct.opts",
    "-snes_type",
    "newtonls",
    "-snes_linesearch_type",
    "basic",
    "-snes_convergence_test",
    "skip",
    "-snes_max_it",
    "3",
];

/// `krylov_per_step` of a summary.json.
pub fn krylov_per_step(s: &serde_json::Value) -> Vec<f64> {
    numbers(s, "krylov_per_step")
}

/// A list of numbers of a summary.json (`key`, e.g. `dt_history`).
pub fn numbers(s: &serde_json::Value, key: &str) -> Vec<f64> {
    s[key]
        .as_array()
        .expect(key)
        .iter()
        .map(|v| v.as_f64().expect("a number"))
        .collect()
}

/// Asserts a failed run with exit code `code` whose stderr is one non-empty line, no panic, that
/// contains every one of `needles`.
pub fn assert_one_line_error(o: &Output, code: i32, needles: &[&str]) {
    let stderr = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(code), "stderr: {stderr}");
    assert!(!stderr.contains("panicked"), "panic: {stderr}");
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "one line: {stderr}");
    for n in needles {
        assert!(stderr.contains(n), "`{n}` missing: {stderr}");
    }
}

/// The local mass-balance figures of a run with `-fp_mass_balance`: largest |R_i|/S_i, floor
/// Q_i/S_i, |R_i|/(1e-12 S_i + Q_i), cell-steps above 1e-12, max|R|/max S. Printed with `label`,
/// and asserted: every cell balances to 1e-12 of its terms or to the resolution of its unknowns
/// (`explained <= 1`), and to 1e-12 strictly where the unknowns resolve it everywhere.
pub fn assert_balance_resolved(label: &str, s: &serde_json::Value) -> [f64; 5] {
    let b = [
        "mass_balance_max_rel",
        "mass_balance_floor_rel",
        "mass_balance_explained",
        "mass_balance_cells_above_1e-12",
        "mass_balance_global_rel",
    ]
    .map(|k| num(s, &["qoi", k]));
    let [rel, floor, explained, above, global] = b;
    println!(
        "{label}: max |R_i|/S_i {rel:.2e}, floor max Q_i/S_i {floor:.2e}, max |R_i|/(1e-12 S_i + Q_i) {explained:.2}, cell-steps above 1e-12: {above}, max|R|/max S {global:.2e}"
    );
    assert!(explained <= 1.0, "{label}: {explained}");
    if floor <= 1e-13 {
        assert!(rel <= 1e-12, "{label}: {rel:e}");
    }
    b
}

/// The coupled four-fractures scene shortened for tests: h = 0.3 (6.6k triangles), steps to
/// t = 250 s (t = 0, 100 s, 250 s).
pub const FOUR_FRACTURES_SHORT: [&str; 6] = [
    "--set",
    "mesh.size=0.3",
    "--set",
    "time.end=250",
    "--set",
    "time.output_times=[250.0]",
];

/// The coupled four-fractures scene at its smallest for option and error tests: h = 0.6, steps to
/// t = 100 s (t = 0 and 100 s).
pub const FOUR_FRACTURES_TINY: [&str; 6] = [
    "--set",
    "mesh.size=0.6",
    "--set",
    "time.end=100",
    "--set",
    "time.output_times=[100.0]",
];
