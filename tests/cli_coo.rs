//! Jacobian assembly through PETSc's COO interface (`solver::coo`, issue 6) against the
//! `MatSetValues` path (`-fp_assembly_setvalues`): same iterations and results, on 1 and 2 ranks;
//! the pattern is recorded once per run unless it changes (forced here by
//! `-fp_assembly_coo_rebuild`, the fallback path); matrix types without native COO assembly
//! (`-mat_type baij`) take the `MatSetValues` path. (The default is direct assembly:
//! tests/cli_direct.rs.)

mod common;
use common::*;

/// Runs `case` with `sets` (`key=value` overrides) and PETSc `options`, with `-log_view`;
/// returns the summary and the counts of `FpJacobian` and `MatSetPreallCOO`.
fn run_case(
    ranks: usize,
    case: &str,
    name: &str,
    sets: &[&str],
    options: &[&str],
) -> (serde_json::Value, [usize; 2]) {
    let events = ["FpJacobian", "MatSetPreallCOO"];
    let (s, c) = run_with_events(ranks, case, &out_dir(name), sets, options, &events);
    (s, [c[0], c[1]])
}

fn per_step(s: &serde_json::Value, key: &str) -> Vec<f64> {
    s[key]
        .as_array()
        .unwrap_or_else(|| panic!("summary has no {key}"))
        .iter()
        .map(|v| v.as_f64().expect("a number"))
        .collect()
}

/// Same Newton iterations per step, Krylov iterations per step within `krylov` of each other, and
/// every error and quantity of interest (except the round-off quantities: final residual norm, mass
/// balance) within `rel` of each other.
fn assert_same_run(
    a: &serde_json::Value,
    b: &serde_json::Value,
    rel: f64,
    krylov: f64,
    what: &str,
) {
    let key = "newton_per_step";
    assert_eq!(per_step(a, key), per_step(b, key), "{what}: {key}");
    let (ka, kb) = (
        per_step(a, "krylov_per_step"),
        per_step(b, "krylov_per_step"),
    );
    assert_eq!(ka.len(), kb.len(), "{what}: steps");
    assert!(
        ka.iter().zip(&kb).all(|(x, y)| (x - y).abs() <= krylov),
        "{what}: Krylov per step {ka:?} against {kb:?}"
    );
    let mut compared = 0;
    for group in ["errors", "qoi"] {
        let Some(m) = a[group].as_object() else {
            continue;
        };
        for (k, va) in m {
            // Round-off quantities: the final residual norm and the mass balance (at the
            // resolution of the unknowns, see tests/cli_mass_balance.rs).
            if k == "residual_norm" || k.starts_with("mass_balance_") {
                continue;
            }
            let (Some(x), Some(y)) = (va.as_f64(), b[group][k].as_f64()) else {
                continue;
            };
            let d = (x - y).abs();
            assert!(
                d <= rel * x.abs().max(y.abs()) || d == 0.0,
                "{what}: {group}.{k} {x} against {y}"
            );
            compared += 1;
        }
    }
    assert!(compared > 0, "{what}: nothing compared");
}

/// A case file, a tag for its output directories, `--set` overrides, the options that select COO
/// assembly and the expected number of COO preallocations.
type Case<'a> = (&'a str, &'a str, &'a [&'a str], &'a [&'a str], usize);

const FOUR_FRACTURES: [&str; 3] = ["mesh.size=0.3", "time.end=250", "time.output_times=[250.0]"];

/// The coupled scene with split-node fractures and the fixed-stress matrix on 1 and 2 ranks, a
/// nonlinear one (cubic law: a Jacobian per Newton iteration) and a mechanics-only one (block
/// size 2) on 1 rank: COO assembly (`-fp_assembly_coo`) reproduces the `MatSetValues` runs,
/// recording its pattern once (two preallocations with the fixed-stress matrix, one without).
#[test]
fn coo_assembly_reproduces_the_set_values_runs() {
    let force: &[&str] = &["-fp_assembly_coo"];
    let cases: [Case; 3] = [
        (
            "cases/four-fractures-conductive.toml",
            "ff",
            &FOUR_FRACTURES,
            force,
            2,
        ),
        ("cases/cubic-law-injection.toml", "cubic", &[], force, 2),
        (
            "cases/elastic-mms.toml",
            "emms",
            &["mesh.size=0.05"],
            force,
            1,
        ),
    ];
    for ranks in [1, 2] {
        for (case, tag, sets, coo_options, preallocs) in cases {
            if ranks == 2 && tag != "ff" {
                continue; // the 2-rank paths (remote entries, fixed-stress matrix) are in "ff"
            }
            let (sv, csv) = run_case(
                ranks,
                case,
                &format!("coo_{tag}_{ranks}_sv"),
                sets,
                &["-fp_assembly_setvalues"],
            );
            let name = format!("coo_{tag}_{ranks}");
            let (coo, ccoo) = run_case(ranks, case, &name, sets, coo_options);
            println!(
                "{case} on {ranks} rank(s): FpJacobian, MatSetPreallCOO = {csv:?} (MatSetValues), \
                 {ccoo:?} (COO)"
            );
            assert_eq!(csv[1], 0, "{case}: no COO with -fp_assembly_setvalues");
            assert_eq!(ccoo[0], csv[0], "{case}: same number of assemblies");
            assert_eq!(ccoo[1], preallocs, "{case}: pattern recorded once");
            // 1 rank: the same sums in the same order, bitwise the same run. 2 ranks: the
            // contributions to rows of the other rank are summed before they are sent (one
            // message per entry with MatSetValues), a round-off difference that can move a
            // Krylov count by one.
            let (rel, krylov) = if ranks == 1 { (0.0, 0.0) } else { (1e-9, 1.0) };
            assert_same_run(
                &sv,
                &coo,
                rel,
                krylov,
                &format!("{case} on {ranks} rank(s)"),
            );
        }
    }
}

/// The fallback that records the pattern anew (forced at every assembly) gives the same run.
#[test]
fn re_recorded_patterns_give_the_same_run() {
    for ranks in [1, 2] {
        let case = "cases/four-fractures-conductive.toml";
        let (once, c1) = run_case(
            ranks,
            case,
            &format!("coo_once_{ranks}"),
            &FOUR_FRACTURES,
            &["-fp_assembly_coo"],
        );
        let (every, c2) = run_case(
            ranks,
            case,
            &format!("coo_every_{ranks}"),
            &FOUR_FRACTURES,
            &["-fp_assembly_coo", "-fp_assembly_coo_rebuild"],
        );
        println!("{ranks} rank(s): FpJacobian, MatSetPreallCOO = {c1:?} once, {c2:?} every time");
        assert!(c1[0] >= 3, "t = 0 and two step lengths: {c1:?}");
        assert_eq!(c1[1], 2, "recorded once");
        assert_eq!(c2[0], c1[0]);
        assert_eq!(
            c2[1],
            2 * c2[0],
            "both matrices preallocated at every assembly"
        );
        assert_same_run(
            &once,
            &every,
            0.0,
            0.0,
            &format!("rebuild on {ranks} rank(s)"),
        );
    }
}

/// `-mat_type baij` (no native COO assembly in PETSc 3.18) takes the `MatSetValues` path, even
/// when COO is asked for.
#[test]
fn baij_matrices_take_the_set_values_path() {
    let sets = ["mesh.size=0.05"];
    let case = "cases/elastic-mms.toml";
    let baij_options = ["-mat_type", "baij", "-fp_assembly_coo"];
    let (baij, c) = run_case(1, case, "coo_baij", &sets, &baij_options);
    let (aij, _) = run_case(1, case, "coo_aij", &sets, &[]);
    assert_eq!(c, [1, 0], "one assembly, no COO preallocation");
    assert_same_run(&aij, &baij, 1e-9, 0.0, "baij against aij");
}
