//! Poroelasticity through the binary: Terzaghi and Mandel against their exact solutions, the P1-P0
//! stabilization, reuse of the Jacobian and preconditioner in linear scenes, physics selection,
//! 1 against 2 ranks, and Krylov iterations under refinement.

mod common;
use common::*;

const DIRECT: &[&str] = &["-options_file", "petsc-options/poro-direct.opts"];

fn history(s: &serde_json::Value, key: &str) -> Vec<(f64, serde_json::Value)> {
    s[key]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| (r["time"].as_f64().unwrap(), r["errors"].clone()))
        .collect()
}

fn at(h: &[(f64, serde_json::Value)], t: f64) -> serde_json::Value {
    h.iter()
        .find(|(x, _)| (x - t).abs() <= 1e-9 * t.max(1.0))
        .unwrap_or_else(|| panic!("no record at t = {t}"))
        .1
        .clone()
}

#[test]
fn terzaghi_matches_the_exact_solution() {
    let s = run_ok(
        1,
        &repo().join("cases/terzaghi.toml"),
        &out_dir("terzaghi"),
        &[],
    );
    let eh = history(&s, "error_history");
    let t01 = 8.465333333333334; // 0.1 H^2/c
    let e = at(&eh, t01);
    let p_err = e["pressure_l2_rel"].as_f64().unwrap();
    println!(
        "Terzaghi at 0.1 H^2/c: pressure L2 rel {p_err:.3e}, displacement L2 rel {:.3e}",
        e["displacement_l2_rel"].as_f64().unwrap()
    );
    assert!(p_err <= 1e-2, "pressure error {p_err:e} > 1e-2");
    // Settlement history: the largest deviation over the run, relative to the largest settlement.
    let q = history(&s, "qoi_history");
    let smax = q
        .iter()
        .map(|(_, v)| v["top_uy_exact"].as_f64().unwrap().abs())
        .fold(0.0, f64::max);
    let dev = q
        .iter()
        .map(|(_, v)| (v["top_uy"].as_f64().unwrap() - v["top_uy_exact"].as_f64().unwrap()).abs())
        .fold(0.0, f64::max);
    let pointwise = q
        .iter()
        .filter(|(t, _)| *t > 0.0)
        .map(|(_, v)| {
            ((v["top_uy"].as_f64().unwrap() / v["top_uy_exact"].as_f64().unwrap()) - 1.0).abs()
        })
        .fold(0.0, f64::max);
    println!("settlement: max deviation / max settlement = {:.3e}; largest pointwise relative deviation {pointwise:.3e} ({} records)", dev / smax, q.len());
    assert!(dev / smax <= 1e-2);
    // Undrained response at t = 0 is exact to round-off.
    let e0 = at(&eh, 0.0);
    assert!(
        e0["pressure_l2_rel"].as_f64().unwrap() < 1e-8
            && e0["displacement_l2_rel"].as_f64().unwrap() < 1e-7
    );
}

#[test]
fn mandel_shows_the_mandel_cryer_effect_and_matches_the_exact_solution() {
    let s = run_ok(
        1,
        &repo().join("cases/mandel.toml"),
        &out_dir("mandel"),
        &[],
    );
    let eh = history(&s, "error_history");
    for t in [0.08494, 0.8494, 4.247] {
        let e = at(&eh, t);
        let p = e["pressure_l2_rel"].as_f64().unwrap();
        println!(
            "Mandel at t = {t}: pressure L2 rel {p:.3e}, displacement L2 rel {:.3e}",
            e["displacement_l2_rel"].as_f64().unwrap()
        );
        assert!(p <= 2e-2, "pressure error {p:e} at t = {t}");
    }
    let q = history(&s, "qoi_history");
    let p0 = q[0].1["corner_pressure"].as_f64().unwrap();
    let pmax = q
        .iter()
        .map(|(_, v)| v["corner_pressure"].as_f64().unwrap())
        .fold(0.0, f64::max);
    let pmax_exact = q
        .iter()
        .map(|(_, v)| v["corner_pressure_exact"].as_f64().unwrap())
        .fold(0.0, f64::max);
    println!(
        "centre pressure: t = 0+ {p0:.1} Pa, peak {pmax:.1} Pa (exact peak {pmax_exact:.1} Pa)"
    );
    assert!(pmax > 1.05 * p0, "no Mandel-Cryer rise: {p0} -> {pmax}");
    assert!((pmax - pmax_exact).abs() < 0.01 * pmax_exact);
    let worst = q
        .iter()
        .map(|(_, v)| {
            (v["plate_0_displacement"].as_f64().unwrap() / v["top_uy_exact"].as_f64().unwrap()
                - 1.0)
                .abs()
        })
        .fold(0.0, f64::max);
    println!(
        "plate displacement: largest relative deviation {worst:.3e} over {} records",
        q.len()
    );
    assert!(worst <= 1e-2);
}

#[test]
fn stabilization_keeps_the_first_step_monotone() {
    // One tiny step after the undrained response, on a coarse mesh: the classic P1-P0 trap.
    let tail =
        "[time]\nend = 1.0e-4\nsteps = 1\n\n[exact]\nsolution = \"terzaghi\"\nload = 1.0e4\n";
    let case = case_with_tail("cases/terzaghi.toml", "terzaghi_first_step", tail);
    let mut overshoot = Vec::new();
    for stab in ["1.0", "0.0"] {
        let out = out_dir(&format!("stab_{stab}"));
        let set = format!("flow.stabilization={stab}");
        let s = run_ok(
            1,
            &case,
            &out,
            &[
                "--set",
                &set,
                "--set",
                "mesh.size=0.05",
                DIRECT[0],
                DIRECT[1],
            ],
        );
        let p0 = 1.0e4 * 7.575757575757576e9 / (1.2e8 + 7.575757575757576e9); // undrained pressure
        let vtu = out.join("terzaghi_first_step_0001.vtu");
        let p = vtu_array(&vtu, "pressure");
        let pts = vtu_array(&vtu, "Points");
        let conn = vtu_array_i64(&vtu, "connectivity");
        // Mean pressure in horizontal layers of 0.05 m, from the base up.
        let nb = 20;
        let mut sum = vec![0.0; nb];
        let mut cnt = vec![0usize; nb];
        for (c, tri) in conn.chunks_exact(3).enumerate() {
            let y = tri.iter().map(|&v| pts[3 * v as usize + 1]).sum::<f64>() / 3.0;
            let b = ((y / 0.05) as usize).min(nb - 1);
            sum[b] += p[c];
            cnt[b] += 1;
        }
        let layers: Vec<f64> = (0..nb).map(|b| sum[b] / cnt[b] as f64).collect();
        // Largest rise from one layer to the one above, relative to p0: 0 for a monotone profile.
        let rise = layers
            .windows(2)
            .map(|w| (w[1] - w[0]) / p0)
            .fold(0.0, f64::max);
        let monotone = rise <= 1e-5;
        println!(
            "layers (base to top, relative to the undrained pressure): {:?}",
            layers
                .iter()
                .map(|v| format!("{:.6}", v / p0))
                .collect::<Vec<_>>()
        );
        let pmax = num(&s, &["qoi", "pressure_max"]);
        println!("stabilization {stab}: max pressure / undrained = {:.6}, largest layer-to-layer rise {rise:.2e} p0", pmax / p0);
        if stab == "1.0" {
            assert!(monotone, "layer pressures not monotone: {layers:?}");
            assert!(pmax <= p0 * (1.0 + 1e-4), "overshoot {pmax} > {p0}");
            assert!(num(&s, &["qoi", "pressure_min"]) >= 0.0);
        }
        overshoot.push(pmax / p0 - 1.0);
    }
    // Without the stabilization the same step overshoots the undrained pressure (the trap is real).
    assert!(
        overshoot[1] > 1e-3 && overshoot[1] > 100.0 * overshoot[0].max(0.0),
        "expected an overshoot without stabilization, got {:e} (stabilized {:e})",
        overshoot[1],
        overshoot[0]
    );
}

#[test]
fn linear_scene_assembles_and_sets_up_once_per_step_length() {
    let mut counts = Vec::new();
    for steps in [5, 20] {
        let tail = format!("[time]\nend = 10.0\nsteps = {steps}\n\n[exact]\nsolution = \"terzaghi\"\nload = 1.0e4\n");
        let case = case_with_tail(
            "cases/terzaghi.toml",
            &format!("terzaghi_fixed_{steps}"),
            &tail,
        );
        let o = run(
            1,
            &case,
            &out_dir(&format!("logview_{steps}")),
            &["-log_view"],
        );
        assert!(o.status.success());
        let c = log_view_counts(
            &String::from_utf8_lossy(&o.stdout),
            &["FpJacobian", "PCSetUp", "KSPSolve"],
        );
        println!(
            "{steps} steps: FpJacobian {}, PCSetUp {}, KSPSolve {}",
            c[0], c[1], c[2]
        );
        counts.push(c);
    }
    // Two step lengths (the undrained dt = 0 and the constant dt): two assemblies, whatever the step count.
    assert_eq!(counts[0][0], 2);
    assert_eq!(counts[1][0], 2);
    assert_eq!(
        counts[0][1], counts[1][1],
        "preconditioner set-ups must not grow with the number of steps"
    );
    assert_eq!(counts[0][2], 6);
    assert_eq!(counts[1][2], 21);
}

#[test]
fn a_scene_has_only_the_fields_it_names() {
    let m = run_ok(
        1,
        &repo().join("cases/elastic-patch.toml"),
        &out_dir("fields_m"),
        &[],
    );
    let f = run_ok(
        1,
        &repo().join("cases/flow-wells.toml"),
        &out_dir("fields_f"),
        &[],
    );
    let c = run_ok(
        1,
        &repo().join("cases/terzaghi.toml"),
        &out_dir("fields_c"),
        &["--set", "mesh.size=0.05"],
    );
    let keys = |s: &serde_json::Value| {
        s["dofs"]
            .as_object()
            .unwrap()
            .keys()
            .cloned()
            .collect::<Vec<_>>()
    };
    assert_eq!(keys(&m), vec!["u"]);
    assert_eq!(keys(&f), vec!["p"]);
    assert_eq!(keys(&c), vec!["p", "u"]);
    assert_eq!(num(&f, &["dofs", "p"]), num(&f, &["mesh", "cells"]));
    assert_eq!(num(&c, &["dofs", "p"]), num(&c, &["mesh", "cells"]));
    assert_eq!(num(&c, &["dofs", "u"]), 2.0 * num(&c, &["mesh", "nodes"]));
}

#[test]
fn hydrostatic_column_is_exact() {
    let s = run_ok(
        1,
        &repo().join("cases/flow-hydrostatic.toml"),
        &out_dir("hydro"),
        &[],
    );
    let pmax = num(&s, &["qoi", "pressure_max"]);
    // p at the base cell centres approaches 1e5 + rho g H = 198100 Pa from below; all pressures lie
    // between the top value and that bound (a maximum principle).
    assert!(
        pmax <= 198100.0 * (1.0 + 1e-12) && pmax > 197000.0,
        "{pmax}"
    );
    assert!(num(&s, &["qoi", "pressure_min"]) >= 1e5 * (1.0 - 1e-12));
}

#[test]
fn poroelastic_runs_agree_on_1_and_2_ranks() {
    let case = repo().join("cases/terzaghi.toml");
    let set = ["--set", "mesh.size=0.04"];
    let o1 = out_dir("poro_r1");
    let o2 = out_dir("poro_r2");
    let s1 = run_ok(1, &case, &o1, &[&set[..], DIRECT].concat());
    let s2 = run_ok(2, &case, &o2, &[&set[..], DIRECT].concat());
    assert_eq!(s1["dofs"], s2["dofs"]);
    let last = "terzaghi_0003";
    assert!(o1.join(format!("{last}.vtu")).exists() && o2.join(format!("{last}.pvtu")).exists());
    // On 2 ranks every rank writes the VTU of its own cells: together they hold every cell once.
    let pieces = pvtu_pieces(&o2.join(format!("{last}.pvtu")));
    assert_eq!(pieces.len(), 2);
    let mut cells: Vec<i64> = pieces
        .iter()
        .flat_map(|p| vtu_array_i64(p, "cell_id"))
        .collect();
    cells.sort_unstable();
    let n = vtu_array(&o1.join(format!("{last}.vtu")), "pressure").len();
    assert_eq!(cells, (0..n as i64).collect::<Vec<_>>());
    let pvd = std::fs::read_to_string(o2.join("terzaghi.pvd")).unwrap();
    assert!(pvd.contains("file=\"terzaghi_0003.pvtu\""), "{pvd}");
    for field in ["pressure", "displacement", "effective_stress", "Points"] {
        let a = vtu_array(&output_file(&o1, last), field);
        let b = vtu_array(&output_file(&o2, last), field);
        let d = a
            .iter()
            .zip(&b)
            .map(|(x, y)| (x - y).powi(2))
            .sum::<f64>()
            .sqrt();
        let n = a.iter().map(|x| x * x).sum::<f64>().sqrt();
        println!(
            "direct, {field}: |1 rank - 2 ranks| / |1 rank| = {:.3e}",
            d / n
        );
        assert!(d / n < 1e-8);
    }
    // Default field split: the same errors to within the solver tolerance.
    let f1 = run_ok(1, &case, &out_dir("poro_fs1"), &set);
    let f2 = run_ok(2, &case, &out_dir("poro_fs2"), &set);
    for key in ["pressure_l2_rel", "displacement_l2_rel"] {
        let (a, b) = (num(&f1, &["errors", key]), num(&f2, &["errors", key]));
        println!("field split, {key}: 1 rank {a:.6e}, 2 ranks {b:.6e}");
        assert!((a - b).abs() <= 1e-5 * a);
        assert!((a - num(&s1, &["errors", key])).abs() <= 1e-5 * a);
    }
}

#[test]
fn fieldsplit_iterations_stay_flat_under_refinement() {
    let case = repo().join("cases/mandel.toml");
    let mut rows = Vec::new();
    for h in ["0.1", "0.05", "0.025", "0.0125"] {
        let out = out_dir(&format!("iters_{h}"));
        let set = format!("mesh.size={h}");
        let s = run_ok(
            1,
            &case,
            &out,
            &[
                "--set",
                &set,
                "--set",
                "time.end=0.8494",
                "--set",
                "time.output_times=[0.8494]",
                "--set",
                "time.max_step=0.1",
            ],
        );
        let k: Vec<f64> = s["krylov_per_step"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let n: Vec<f64> = s["newton_per_step"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        // Per Newton iteration (linear solve): a step may hold a mass-balance correction solve
        // (`-fp_mass_balance_tol`), which counts as a Newton iteration of its step.
        let max = k
            .iter()
            .zip(&n)
            .map(|(k, n)| k / n.max(1.0))
            .fold(0.0, f64::max);
        let mean = k.iter().sum::<f64>() / n.iter().sum::<f64>();
        rows.push((num(&s, &["dofs", "u"]) + num(&s, &["dofs", "p"]), max, mean));
    }
    println!("DOFs, max and mean Krylov iterations per Newton step: {rows:?}");
    for r in &rows {
        assert!(
            r.1 <= 30.0,
            "more than 30 Krylov iterations per Newton iteration in a step: {r:?}"
        );
    }
    assert!(
        rows[3].2 <= 1.3 * rows[0].2,
        "mean iterations grew by more than 30%: {rows:?}"
    );
}

/// Spatial convergence on unstructured meshes with the manufactured solution that is linear in time
/// (backward Euler exact): circumcentre TPFA is consistent, centroids are not (reported, not asserted).
#[test]
fn poro_mms_spatial_convergence() {
    let case = repo().join("cases/poro-mms.toml");
    for centre in ["circumcentre", "centroid"] {
        let mut rows = Vec::new();
        for h in ["0.1", "0.05", "0.025"] {
            let out = out_dir(&format!("pmms_{centre}_{h}"));
            let (sh, sc) = (
                format!("mesh.size={h}"),
                format!("flow.cell_centre={centre}"),
            );
            let s = run_ok(1, &case, &out, &["--set", &sh, "--set", &sc]);
            let n = num(&s, &["dofs", "p"]);
            rows.push((
                n,
                num(&s, &["errors", "pressure_l2_rel"]),
                num(&s, &["errors", "displacement_l2_rel"]),
            ));
        }
        // p lives on cells (N_p ~ h^-2), so the order in h is -2 log(e1/e0) / log(N1/N0).
        let order = |i: usize, j: usize, f: fn(&(f64, f64, f64)) -> f64| {
            rate(rows[i].0, f(&rows[i]), rows[j].0, f(&rows[j]))
        };
        let (op, ou) = (order(0, 2, |r| r.1), order(0, 2, |r| r.2));
        println!("{centre}: (p cells, p L2 rel, u L2 rel) {rows:?}; orders p {op:.2}, u {ou:.2}");
        if centre == "circumcentre" {
            assert!(op >= 0.9, "pressure order {op:.2}");
            assert!(ou >= 1.8, "displacement order {ou:.2}");
            assert!(order(1, 2, |r| r.1) >= 0.9 && order(1, 2, |r| r.2) >= 1.8);
        }
    }
}

/// Temporal order with the manufactured solution quadratic in time, on a fixed mesh.
#[test]
fn poro_mms_temporal_order() {
    let case = repo().join("cases/poro-mms.toml");
    let mut e = Vec::new();
    for steps in [1, 2, 4] {
        let out = out_dir(&format!("pmms_t_{steps}"));
        let st = format!("time.steps={steps}");
        let s = run_ok(
            1,
            &case,
            &out,
            &[
                "--set",
                "mesh.size=0.025",
                "--set",
                "exact.solution=poro-mms-quadratic",
                "--set",
                &st,
            ],
        );
        e.push(num(&s, &["errors", "displacement_l2_rel"]));
    }
    let o1 = (e[0] / e[1]).log2();
    let o2 = (e[1] / e[2]).log2();
    println!("displacement errors with 1, 2, 4 steps: {e:?}; temporal orders {o1:.2}, {o2:.2}");
    assert!((0.85..=1.3).contains(&o1) && (0.85..=1.3).contains(&o2));
}
