//! Jacobian assembly through PETSc's COO interface (`solver::coo`, issue 6) against the
//! `MatSetValues` path (`-fp_assembly_setvalues`): same iterations and results, on 1 and 2 ranks;
//! the pattern is recorded once per run unless it changes (forced here by
//! `-fp_assembly_coo_rebuild`, the fallback path); matrix types without native COO assembly
//! (`-mat_type baij`) take the `MatSetValues` path.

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
    let mut args = Vec::new();
    for s in sets {
        args.push("--set");
        args.push(*s);
    }
    args.extend_from_slice(options);
    args.push("-log_view");
    let out = out_dir(name);
    let o = run(ranks, &repo().join(case), &out, &args);
    assert!(
        o.status.success(),
        "{case} {options:?} on {ranks} rank(s): {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let c = log_view_counts(
        &String::from_utf8_lossy(&o.stdout),
        &["FpJacobian", "MatSetPreallCOO"],
    );
    (summary(&out), [c[0], c[1]])
}

fn per_step(s: &serde_json::Value, key: &str) -> Vec<f64> {
    s[key]
        .as_array()
        .unwrap_or_else(|| panic!("summary has no {key}"))
        .iter()
        .map(|v| v.as_f64().expect("a number"))
        .collect()
}

/// Same Newton and Krylov iterations per step, and every error and quantity of interest (except
/// the final residual norm, a round-off quantity) within `rel` of each other.
fn assert_same_run(a: &serde_json::Value, b: &serde_json::Value, rel: f64, what: &str) {
    for key in ["newton_per_step", "krylov_per_step"] {
        assert_eq!(per_step(a, key), per_step(b, key), "{what}: {key}");
    }
    let mut compared = 0;
    for group in ["errors", "qoi"] {
        let Some(m) = a[group].as_object() else {
            continue;
        };
        for (k, va) in m {
            if k == "residual_norm" {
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

const FOUR_FRACTURES: [&str; 3] = ["mesh.size=0.3", "time.end=250", "time.output_times=[250.0]"];

/// The coupled scene with split-node fractures and the fixed-stress matrix, a nonlinear one
/// (cubic law: a Jacobian per Newton iteration) and a mechanics-only one (block size 2), on 1 and
/// 2 ranks: COO assembly reproduces the `MatSetValues` runs, recording its pattern once (two
/// preallocations with the fixed-stress matrix, one without).
#[test]
fn coo_assembly_reproduces_the_set_values_runs() {
    let cases: [(&str, &str, &[&str], usize); 3] = [
        (
            "cases/four-fractures-conductive.toml",
            "ff",
            &FOUR_FRACTURES,
            2,
        ),
        ("cases/cubic-law-injection.toml", "cubic", &[], 2),
        ("cases/elastic-mms.toml", "emms", &["mesh.size=0.05"], 1),
    ];
    for ranks in [1, 2] {
        for (case, tag, sets, preallocs) in cases {
            let (sv, csv) = run_case(
                ranks,
                case,
                &format!("coo_{tag}_{ranks}_sv"),
                sets,
                &["-fp_assembly_setvalues"],
            );
            let (coo, ccoo) = run_case(ranks, case, &format!("coo_{tag}_{ranks}"), sets, &[]);
            println!("{case} on {ranks} rank(s): FpJacobian, MatSetPreallCOO = {csv:?} (MatSetValues), {ccoo:?} (COO)");
            assert_eq!(csv[1], 0, "{case}: no COO with -fp_assembly_setvalues");
            assert_eq!(ccoo[0], csv[0], "{case}: same number of assemblies");
            assert_eq!(ccoo[1], preallocs, "{case}: pattern recorded once");
            let rel = if ranks == 1 { 0.0 } else { 1e-9 };
            assert_same_run(&sv, &coo, rel, &format!("{case} on {ranks} rank(s)"));
        }
    }
}

/// The fallback that records the pattern anew (forced at every assembly) gives the same run.
#[test]
fn re_recorded_patterns_give_the_same_run() {
    for ranks in [1, 2] {
        let (once, c1) = run_case(
            ranks,
            "cases/cubic-law-injection.toml",
            &format!("coo_once_{ranks}"),
            &[],
            &[],
        );
        let (every, c2) = run_case(
            ranks,
            "cases/cubic-law-injection.toml",
            &format!("coo_every_{ranks}"),
            &[],
            &["-fp_assembly_coo_rebuild"],
        );
        println!("{ranks} rank(s): FpJacobian, MatSetPreallCOO = {c1:?} once, {c2:?} every time");
        assert!(c1[0] > 2, "a Newton solve with several Jacobians: {c1:?}");
        assert_eq!(c2[0], c1[0]);
        assert_eq!(
            c2[1],
            2 * c2[0],
            "both matrices preallocated at every assembly"
        );
        assert_same_run(&once, &every, 0.0, &format!("rebuild on {ranks} rank(s)"));
    }
}

/// `-mat_type baij` (no native COO assembly in PETSc 3.18) takes the `MatSetValues` path.
#[test]
fn baij_matrices_take_the_set_values_path() {
    let sets = ["mesh.size=0.05"];
    let (baij, c) = run_case(
        1,
        "cases/elastic-mms.toml",
        "coo_baij",
        &sets,
        &["-mat_type", "baij"],
    );
    let (aij, _) = run_case(1, "cases/elastic-mms.toml", "coo_aij", &sets, &[]);
    assert_eq!(c, [1, 0], "one assembly, no COO preallocation");
    assert_same_run(&aij, &baij, 1e-9, "baij against aij");
}
