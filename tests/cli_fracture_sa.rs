//! Fracture-aware smoothed aggregation on the displacements (PC type `fpsa`, `src/solver/sa.rs`,
//! `src/petsc/c/sa_pc.c`), the default for scenes with split-node fractures and mechanics (issue 6):
//! iteration counts low and flat under refinement, the same solution as BoomerAMG, set up once in a
//! linear scene, on 1 and 2 ranks, and its input errors.

mod common;
use common::*;

/// The coupled four-fractures scene, three steps (t = 0, 100 s, 250 s) at mesh size `h`. One
/// linear solve per step: this scene's balance sits at its round-off level (5.6e-5), above the
/// refinement's 1e-8, which would add a correction solve to a step.
fn coupled(ranks: usize, name: &str, h: f64, extra: &[&str]) -> serde_json::Value {
    let case = repo().join("cases/four-fractures-conductive.toml");
    let size = format!("mesh.size={h}");
    let mut args = FOUR_FRACTURES_SHORT.to_vec();
    args[1] = &size;
    args.extend(["-fp_mass_balance_tol", "0"]);
    args.extend_from_slice(extra);
    run_ok(ranks, &case, &out_dir(name), &args)
}

fn max(v: &[f64]) -> f64 {
    v.iter().copied().fold(0.0, f64::max)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Measured (FGMRES iterations per step): 25, 16, 22 (h = 0.3, 6.6k triangles) and 25, 15, 21
/// (h = 0.15, 26k), against BoomerAMG on "u" (`-fp_fracture_sa 0`) 47, 39, 46 and 51, 38, 50. The
/// top displacement against MUMPS LU at h = 0.15: 7.1e-8 (fpsa) and 5.1e-8 (BoomerAMG) relative,
/// the accuracy of rtol 1e-10; with rtol 1e-13 fpsa gives 1.8e-11, so it converges to the same
/// solution.
#[test]
fn fracture_sa_is_the_default_with_few_iterations_that_do_not_grow() {
    let coarse = coupled(1, "sa_ff_030", 0.3, &[]);
    let fine = coupled(1, "sa_ff_015", 0.15, &[]);
    let amg = coupled(1, "sa_ff_015_amg", 0.15, &["-fp_fracture_sa", "0"]);
    assert_eq!(
        coarse["solver"]["recipes"]["default"].as_str(),
        Some("poro-fieldsplit-sa (built-in)")
    );
    assert_eq!(
        amg["solver"]["recipes"]["default"].as_str(),
        Some("poro-fieldsplit (built-in)")
    );
    let (kc, kf, ka) = (
        krylov_per_step(&coarse),
        krylov_per_step(&fine),
        krylov_per_step(&amg),
    );
    println!("Krylov per step: fpsa h=0.3 {kc:?}, h=0.15 {kf:?}; BoomerAMG h=0.15 {ka:?}");
    assert_eq!(kc.len(), 3, "t = 0 and two steps: {kc:?}");
    assert_eq!(kf.len(), 3, "t = 0 and two steps: {kf:?}");
    assert!(max(&kc) <= 25.0 && max(&kf) <= 25.0, "{kc:?} {kf:?}");
    assert!(max(&kf) <= max(&kc) + 2.0, "grows: {kc:?} -> {kf:?}");
    assert!(2.0 * max(&kf) < max(&ka), "{kf:?} against BoomerAMG {ka:?}");
    let lu = coupled(
        1,
        "sa_ff_015_lu",
        0.15,
        &["-options_file", "petsc-options/poro-direct.opts"],
    );
    let tight = coupled(1, "sa_ff_015_tight", 0.15, &["-ksp_rtol", "1e-13"]);
    let top = |s: &serde_json::Value| num(s, &["qoi", "top_uy"]);
    let (e_sa, e_amg, e_tight) = (
        rel(top(&fine), top(&lu)),
        rel(top(&amg), top(&lu)),
        rel(top(&tight), top(&lu)),
    );
    println!(
        "top_uy against LU: fpsa {e_sa:.2e}, BoomerAMG {e_amg:.2e}, fpsa rtol 1e-13 {e_tight:.2e}"
    );
    assert!(e_sa < 2e-7 && e_amg < 2e-7, "{e_sa:e} {e_amg:e}");
    assert!(e_tight < 1e-10, "{e_tight:e}");
}

/// On 2 ranks (aggregates stay on their rank): as few iterations, the same solution.
#[test]
fn fracture_sa_on_2_ranks_agrees_with_1_rank() {
    let one = coupled(1, "sa_ff_r1", 0.3, &[]);
    let two = coupled(2, "sa_ff_r2", 0.3, &[]);
    let (k1, k2) = (krylov_per_step(&one), krylov_per_step(&two));
    println!("Krylov per step: 1 rank {k1:?}, 2 ranks {k2:?}");
    assert!(max(&k2) <= 25.0, "{k2:?}");
    let (u1, u2) = (num(&one, &["qoi", "top_uy"]), num(&two, &["qoi", "top_uy"]));
    println!("top_uy: 2 ranks against 1: {:.2e}", rel(u2, u1));
    assert!(rel(u2, u1) < 1e-7, "top_uy {u2} against {u1}");
}

/// Mechanics only, the hard part alone (stiff normal springs, free sliding, inclined fractures):
/// CG needs 16 / 17 iterations with fpsa at h = 0.3 / 0.15 and 43 with BoomerAMG; same answer.
#[test]
fn fracture_sa_on_the_mechanics_alone() {
    let case = repo().join("benches/cases/four-fractures-mechanics.toml");
    let mut its = Vec::new();
    let mut fine = serde_json::Value::Null;
    for (h, name) in [(0.3, "sa_mech_030"), (0.15, "sa_mech_015")] {
        let size = format!("mesh.size={h}");
        let s = run_ok(1, &case, &out_dir(name), &["--set", &size]);
        assert_eq!(
            s["solver"]["recipes"]["default"].as_str(),
            Some("mechanics-sa (built-in)")
        );
        its.push(krylov_per_step(&s)[0]);
        fine = s;
    }
    let amg = run_ok(
        1,
        &case,
        &out_dir("sa_mech_015_amg"),
        &["--set", "mesh.size=0.15", "-fp_fracture_sa", "0"],
    );
    let ka = krylov_per_step(&amg)[0];
    println!("CG iterations: fpsa {its:?}, BoomerAMG {ka}");
    assert!(its.iter().all(|&k| k <= 18.0), "{its:?}");
    assert!(its[1] <= its[0] + 1.0, "grows: {its:?}");
    assert!(2.0 * its[1] < ka, "{its:?} against BoomerAMG {ka}");
    let (uf, ua) = (
        num(&fine, &["qoi", "top_uy"]),
        num(&amg, &["qoi", "top_uy"]),
    );
    assert!(rel(uf, ua) < 1e-8, "top_uy {uf} against {ua}");
}

/// A linear scene builds the hierarchy once per distinct matrix: with a constant step (growth 1) the
/// undrained step (t = 0) and the first step set it up, later steps reuse it, so four steps have as
/// many Galerkin products (`MatPtAPNumeric`) as two, on 1 and 2 ranks.
#[test]
fn fracture_sa_hierarchy_is_built_once_in_a_linear_scene() {
    let case = repo().join("cases/four-fractures-conductive.toml");
    for ranks in [1, 2] {
        let mut counts = Vec::new();
        for (end, name) in [("100", "two"), ("300", "four")] {
            let out = out_dir(&format!("sa_ptap_{name}_{ranks}"));
            let t_end = format!("time.end={end}");
            let o = run(
                ranks,
                &case,
                &out,
                &[
                    "--set",
                    "mesh.size=0.3",
                    "--set",
                    &t_end,
                    "--set",
                    "time.growth=1.0",
                    "--set",
                    "time.output_times=[]",
                    "-fp_mass_balance_tol",
                    "0",
                    "-log_view",
                ],
            );
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            let stdout = String::from_utf8_lossy(&o.stdout).to_string();
            let s = summary(&out);
            counts.push((
                krylov_per_step(&s).len(),
                log_view_counts(&stdout, &["MatPtAPNumeric"])[0],
            ));
        }
        println!("{ranks} rank(s): (steps, MatPtAPNumeric) {counts:?}");
        assert!(counts[0].0 < counts[1].0, "{counts:?}");
        assert!(counts[0].1 >= 2, "a hierarchy of 2+ levels: {counts:?}");
        assert_eq!(counts[0].1, counts[1].1, "{ranks} rank(s): {counts:?}");
    }
}

/// Bad option values and fpsa where there are no displacements are one-line errors naming the
/// option or the PC type and the way out, not a crash.
#[test]
fn fracture_sa_input_errors() {
    let ff = repo().join("cases/four-fractures-conductive.toml");
    let with = |extra: &[&'static str]| -> Vec<&'static str> {
        let mut a = FOUR_FRACTURES_TINY.to_vec();
        a.extend_from_slice(extra);
        a
    };
    let o = run(
        1,
        &ff,
        &out_dir("sa_bad_switch"),
        &with(&["-fp_fracture_sa", "maybe"]),
    );
    assert_one_line_error(&o, 2, &["-fp_fracture_sa", "maybe"]);
    let o = run(
        1,
        &ff,
        &out_dir("sa_bad_omega"),
        &with(&["-fieldsplit_u_pc_fpsa_omega", "3"]),
    );
    assert_one_line_error(&o, 1, &["-pc_fpsa_omega"]);
    let o = run(
        1,
        &ff,
        &out_dir("sa_bad_sweeps"),
        &with(&["-fieldsplit_u_pc_fpsa_fine_sweeps", "0"]),
    );
    assert_one_line_error(&o, 1, &["-pc_fpsa_fine_sweeps"]);
    let o = run(
        1,
        &ff,
        &out_dir("sa_bad_coarse"),
        &with(&["-fp_sa_max_coarse", "none"]),
    );
    assert_one_line_error(&o, 2, &["-fp_sa_max_coarse", "none"]);
    let flow = repo().join("cases/fracture-parallel-flow.toml");
    let o = run(1, &flow, &out_dir("sa_flow"), &["-pc_type", "fpsa"]);
    assert_one_line_error(&o, 1, &["fpsa", "mechanics"]);
}

/// The smoother iterations of each fpsa level, from a `-ksp_view`: the finest level (the largest
/// PCMG level number) gets `-pc_fpsa_fine_sweeps` (2 in the recipe), the coarser ones one, and
/// the PCMG option for every level still overrides both.
#[test]
fn fracture_sa_smooths_twice_on_the_finest_level_once_below() {
    let ff = repo().join("cases/four-fractures-conductive.toml");
    let sweeps = |name: &str, extra: &[&'static str]| -> Vec<(usize, usize)> {
        // h = 0.3: two coarse levels (h = 0.6 has one).
        let mut args = FOUR_FRACTURES_TINY.to_vec();
        args[1] = "mesh.size=0.3";
        args.push("-ksp_view");
        args.extend_from_slice(extra);
        let o = run(1, &ff, &out_dir(name), &args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let text = String::from_utf8_lossy(&o.stdout).to_string();
        // (level, maximum iterations) of every pre-smoother in the views, each level once.
        let mut levels: Vec<(usize, usize)> = Vec::new();
        let mut lines = text.lines();
        while let Some(l) = lines.next() {
            let Some(rest) = l.split("Down solver (pre-smoother) on level ").nth(1) else {
                continue;
            };
            let level: usize = rest.split_whitespace().next().unwrap().parse().unwrap();
            let its = lines
                .by_ref()
                .find_map(|l| l.split("maximum iterations=").nth(1))
                .and_then(|r| r.split(',').next())
                .and_then(|n| n.trim().parse().ok())
                .expect("a smoother's maximum iterations");
            match levels.iter().find(|(k, _)| *k == level) {
                Some(&(_, seen)) => assert_eq!(seen, its, "level {level} in two views"),
                None => levels.push((level, its)),
            }
        }
        levels.sort();
        levels
    };
    let default = sweeps("sa_sweeps_default", &[]);
    println!("(level, smoother iterations): {default:?}");
    assert!(
        default.len() >= 2,
        "two or more smoothed levels: {default:?}"
    );
    let (finest, below) = default.split_last().unwrap();
    assert_eq!(finest.1, 2, "{default:?}");
    assert!(below.iter().all(|&(_, n)| n == 1), "{default:?}");
    let three = sweeps(
        "sa_sweeps_three",
        &["-fieldsplit_u_pc_fpsa_fine_sweeps", "3"],
    );
    assert_eq!(three.last().unwrap().1, 3, "{three:?}");
    assert!(
        three[..three.len() - 1].iter().all(|&(_, n)| n == 1),
        "{three:?}"
    );
    let every = sweeps(
        "sa_sweeps_every",
        &["-fieldsplit_u_fpsa_mg_levels_ksp_max_it", "2"],
    );
    assert!(every.iter().all(|&(_, n)| n == 2), "{every:?}");
}
