//! The binary on the mechanics cases: manufactured-solution convergence, the patch test, 1 against 2
//! ranks, and the AMG iteration counts under refinement.

mod common;
use common::*;

const DIRECT: &[&str] = &["-options_file", "petsc-options/mechanics-direct.opts"];

#[test]
fn mms_converges_at_the_expected_rates() {
    let case = repo().join("cases/elastic-mms.toml");
    let mut rows = Vec::new();
    for (k, h) in ["0.1", "0.05", "0.025", "0.0125"].iter().enumerate() {
        let out = out_dir(&format!("mms_rate_{k}"));
        let set = format!("mesh.size={h}");
        let s = run_ok(1, &case, &out, &["--set", &set]);
        rows.push((
            num(&s, &["dofs", "u"]),
            num(&s, &["errors", "displacement_l2_rel"]),
            num(&s, &["errors", "displacement_energy_rel"]),
        ));
    }
    println!("dofs, L2 rel, energy rel");
    for r in &rows {
        println!("{:>8} {:.4e} {:.4e}", r.0, r.1, r.2);
    }
    for w in rows.windows(2) {
        let l2 = rate(w[0].0, w[0].1, w[1].0, w[1].1);
        let en = rate(w[0].0, w[0].2, w[1].0, w[1].2);
        println!("rates: L2 {l2:.3}, energy {en:.3}");
    }
    let (a, b) = (rows[0], rows[3]);
    let l2 = rate(a.0, a.1, b.0, b.1);
    let en = rate(a.0, a.2, b.0, b.2);
    assert!(l2 >= 1.9, "L2 order {l2:.3} < 1.9");
    assert!(en >= 0.9, "energy order {en:.3} < 0.9");
    // The last pair alone, too: no pre-asymptotic luck.
    let (c, d) = (rows[2], rows[3]);
    assert!(rate(c.0, c.1, d.0, d.1) >= 1.9);
    assert!(rate(c.0, c.2, d.0, d.2) >= 0.9);
}

#[test]
fn patch_test_reproduces_a_linear_field_on_1_and_2_ranks() {
    let case = repo().join("cases/elastic-patch.toml");
    for ranks in [1, 2] {
        let out = out_dir(&format!("patch_{ranks}"));
        let s = run_ok(ranks, &case, &out, DIRECT);
        let l2 = num(&s, &["errors", "displacement_l2_rel"]);
        let en = num(&s, &["errors", "displacement_energy_rel"]);
        println!("{ranks} rank(s): L2 {l2:.3e} energy {en:.3e}");
        assert!(
            l2 < 1e-12 && en < 1e-11,
            "patch test failed: L2 {l2:e}, energy {en:e}"
        );
        // A non-linear field is NOT reproduced: the MMS case has a clearly non-zero error.
    }
    let out = out_dir("patch_negative");
    let s = run_ok(
        1,
        &repo().join("cases/elastic-mms.toml"),
        &out,
        &["--set", "mesh.size=0.1"],
    );
    assert!(num(&s, &["errors", "displacement_l2_rel"]) > 1e-5);
}

#[test]
fn one_and_two_ranks_agree() {
    let case = repo().join("cases/elastic-mms.toml");
    let o1 = out_dir("ranks_1");
    let o2 = out_dir("ranks_2");
    let s1 = run_ok(1, &case, &o1, DIRECT);
    let s2 = run_ok(2, &case, &o2, DIRECT);
    assert_eq!(s1["dofs"], s2["dofs"]);
    // The summary names the options file the run read.
    for s in [&s1, &s2] {
        assert_eq!(
            s["solver"]["options_files"],
            serde_json::json!(["petsc-options/mechanics-direct.opts"])
        );
    }
    assert_eq!(num(&s2, &["ranks"]), 2.0);
    let u1 = vtu_array(&o1.join("elastic-mms_0000.vtu"), "displacement");
    let u2 = vtu_array(&output_file(&o2, "elastic-mms_0000"), "displacement");
    assert_eq!(u1.len(), u2.len());
    let diff = u1
        .iter()
        .zip(&u2)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        .sqrt();
    let norm = u1.iter().map(|a| a * a).sum::<f64>().sqrt();
    println!("direct: |u1 - u2| / |u1| = {:.3e}", diff / norm);
    assert!(
        diff / norm < 1e-8,
        "1 vs 2 ranks differ by {:e}",
        diff / norm
    );
    // The partition is real: rank 1 owns cells.
    let ranks = vtu_array(&output_file(&o2, "elastic-mms_0000"), "rank");
    assert!(ranks.contains(&1.0) && ranks.contains(&0.0));
    // Default AMG recipe on both.
    let a1 = run_ok(1, &case, &out_dir("ranks_amg_1"), &[]);
    let a2 = run_ok(2, &case, &out_dir("ranks_amg_2"), &[]);
    let (k1, k2) = (
        num(&a1, &["krylov_iterations"]),
        num(&a2, &["krylov_iterations"]),
    );
    println!("AMG Krylov iterations: 1 rank {k1}, 2 ranks {k2}");
    let e1 = num(&a1, &["errors", "displacement_l2_rel"]);
    let e2 = num(&a2, &["errors", "displacement_l2_rel"]);
    assert!(
        (e1 - e2).abs() <= 1e-6 * e1,
        "AMG errors differ: {e1} vs {e2}"
    );
}

#[test]
fn amg_iterations_grow_at_most_30_percent_over_four_meshes() {
    let case = repo().join("cases/elastic-mms.toml");
    let mut its = Vec::new();
    for (k, h) in ["0.05", "0.025", "0.0125", "0.00625"].iter().enumerate() {
        let out = out_dir(&format!("amg_growth_{k}"));
        let set = format!("mesh.size={h}");
        let s = run_ok(1, &case, &out, &["--set", &set]);
        its.push((num(&s, &["dofs", "u"]), num(&s, &["krylov_iterations"])));
    }
    println!("dofs, Krylov iterations: {its:?}");
    let growth = its[3].1 / its[0].1;
    assert!(
        growth <= 1.3,
        "iterations grew by {:.0}%",
        100.0 * (growth - 1.0)
    );
}

#[test]
fn gmsh_mesh_file_case_runs_on_1_and_2_ranks() {
    let case = repo().join("cases/gmsh-square.toml");
    let s1 = run_ok(1, &case, &out_dir("gmsh_1"), DIRECT);
    let s2 = run_ok(2, &case, &out_dir("gmsh_2"), DIRECT);
    assert_eq!(s1["dofs"], s2["dofs"]);
    assert_eq!(num(&s1, &["mesh", "cells"]), 4.0);
    let (e1, e2) = (
        num(&s1, &["qoi", "strain_energy"]),
        num(&s2, &["qoi", "strain_energy"]),
    );
    assert!(e1 > 0.0 && (e1 - e2).abs() <= 1e-10 * e1);
}

#[test]
fn only_rank_0_prints() {
    let case = repo().join("cases/elastic-patch.toml");
    let o = run(2, &case, &out_dir("print_2"), &[]);
    assert!(o.status.success());
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        stdout.matches("elastic-patch:").count(),
        1,
        "stdout:\n{stdout}"
    );
}

/// Every case in cases/ runs on 1 and 2 ranks (direct solver) with the same DOF counts and the same
/// strain energy (or, without mechanics, the same maximum pressure).
#[test]
fn every_case_runs_on_1_and_2_ranks() {
    let mut cases: Vec<_> = std::fs::read_dir(repo().join("cases"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    cases.sort();
    assert!(cases.len() >= 4);
    for case in cases {
        let name = case.file_stem().unwrap().to_string_lossy().into_owned();
        let s1 = run_ok(1, &case, &out_dir(&format!("all_{name}_1")), DIRECT);
        let s2 = run_ok(2, &case, &out_dir(&format!("all_{name}_2")), DIRECT);
        assert_eq!(s1["dofs"], s2["dofs"], "{name}");
        let key = if s1["qoi"]["strain_energy"].is_number() {
            "strain_energy"
        } else {
            "pressure_max"
        };
        let (e1, e2) = (num(&s1, &["qoi", key]), num(&s2, &["qoi", key]));
        println!("{name}: dofs {} {key} {e1:.9e} / {e2:.9e}", s1["dofs"]);
        // 1e-8, the 1-vs-2-rank criterion of the issues: the blocking network (k_f/k_m = 1e-4, stiff
        // and weak connections side by side) differs by 2e-9 between the MUMPS orderings on 1 and 2
        // ranks; every other case agrees to 1e-10 or better.
        assert!(
            e1 > 0.0 && (e1 - e2).abs() <= 1e-8 * e1,
            "{name}: {e1} vs {e2}"
        );
    }
}
