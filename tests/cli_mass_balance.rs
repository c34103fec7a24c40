//! Local mass conservation in every cell (matrix and fracture cells) and every step, flow-only and
//! coupled. For cell i with residual R_i (accumulation + fluxes - sources) and terms r_ik (storage
//! and Biot change apart, each flux, each source), `summary.json` reports the largest
//! `|R_i| / S_i` (`S_i = sum_k |r_ik|`, `mass_balance_max_rel`), the largest
//! `Q_i / S_i` (`Q_i = eps (|J| |x|)_i`, the change of R_i that rounding the pressures and
//! displacements to double precision alone causes: `mass_balance_floor_rel`) and the largest
//! `|R_i| / (1e-12 S_i + Q_i)` (`mass_balance_explained`): at most 1 when every cell balances to
//! 1e-12 relative or to the resolution of its unknowns, whichever is larger.
//!
//! The solves are converged to that level: MUMPS LU plus two Newton corrections (iterative
//! refinement with the true residual; `-snes_convergence_test skip -snes_max_it 3`). One LU solve
//! alone leaves the coupled rows above it (measured 34 on Terzaghi).

mod common;
use common::*;

const CONVERGED: &[&str] = CONVERGED_BALANCE;

fn check(label: &str, s: &serde_json::Value, assert_explained: bool) {
    if !assert_explained {
        let [rel, above, global] = [
            "mass_balance_max_rel",
            "mass_balance_cells_above_1e-12",
            "mass_balance_global_rel",
        ]
        .map(|k| num(s, &["qoi", k]));
        println!("{label}: max |R_i|/S_i {rel:.2e}, cell-steps above 1e-12: {above}, max|R|/max S {global:.2e}");
        return;
    }
    assert_balance_resolved(label, s);
}

#[test]
fn flow_cases_balance_in_every_cell_and_step() {
    for case in [
        "fracture-parallel-flow",
        "fracture-barrier-flow",
        "flemisch-regular-conductive",
        "flow-wells",
    ] {
        let path = repo().join(format!("cases/{case}.toml"));
        let s = run_ok(1, &path, &out_dir(&format!("mb_{case}")), CONVERGED);
        check(&format!("{case} (converged)"), &s, true);
        // The default recipe (AMG, rtol 1e-12) and the default measurement (no floor): reported;
        // the global figure as before.
        let s = run_ok(1, &path, &out_dir(&format!("mb_{case}_default")), &[]);
        check(&format!("{case} (default recipe)"), &s, false);
        assert!(num(&s, &["qoi", "mass_balance_global_rel"]) <= 1e-8);
    }
    let s = run_ok(
        2,
        &repo().join("cases/flow-wells.toml"),
        &out_dir("mb_flow-wells_2"),
        CONVERGED,
    );
    check("flow-wells, 2 ranks (converged)", &s, true);
}

/// Coupled scenes: the storage and the Biot volume change are separate terms (they cancel at the
/// undrained step), shortened runs of Terzaghi and Mandel.
#[test]
fn coupled_cases_balance_in_every_cell_and_step() {
    for (case, end) in [("terzaghi", "1.0"), ("mandel", "0.1")] {
        let path = repo().join(format!("cases/{case}.toml"));
        let mut args = vec![
            "--set".to_string(),
            format!("time.end={end}"),
            "--set".into(),
            "time.output_times=[]".into(),
        ];
        args.extend(CONVERGED.iter().map(|s| s.to_string()));
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let s = run_ok(1, &path, &out_dir(&format!("mb_{case}")), &args);
        assert!(num(&s, &["steps"]) > 10.0);
        check(&format!("{case} to t = {end} s (converged)"), &s, true);
    }
}
