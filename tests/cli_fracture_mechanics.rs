//! Split-node fracture mechanics through the binary: Sneddon's crack (error, order, inclined crack,
//! 1 and 2 ranks), pieces cut loose, Newton's quadratic convergence with the cubic law, and the
//! report's four scenes on 1 and 2 ranks with their figures.

mod common;
use common::*;
use std::path::Path;

fn sneddon(name: &str, h: f64, ranks: usize) -> serde_json::Value {
    let case = repo().join(format!("cases/{name}.toml"));
    let size = format!("mesh.size={}", 25.0 * h);
    let refine = format!("mesh.refine.0.size={h}");
    run_ok(
        ranks,
        &case,
        &out_dir(&format!("{name}_{h}_{ranks}")),
        &["--set", &size, "--set", &refine],
    )
}

/// Sneddon: opening error at most 3% on the default mesh, observed order at least 1 when both mesh
/// sizes are halved, and the same on 2 ranks.
#[test]
fn sneddon_opening_error_and_order() {
    let sizes = [0.16, 0.08, 0.04];
    let mut prev: Option<(f64, f64)> = None;
    let mut errs = Vec::new();
    for &h in &sizes {
        let s = sneddon("sneddon", h, 1);
        let e = num(&s, &["errors", "opening_l2_rel"]);
        let n = num(&s, &["dofs", "u"]);
        let wmax = num(&s, &["qoi", "opening_max"]);
        let wex = num(&s, &["qoi", "opening_max_exact"]);
        println!(
            "h = {h}: {n} u DOFs, opening_l2_rel {e:.4e}, opening max {wmax:.5e} (exact {wex:.5e})"
        );
        if let Some((n0, e0)) = prev {
            let order = (e0 / e).ln() / 2f64.ln();
            println!(
                "  observed order in h: {order:.3} (DOF ratio {:.2})",
                n / n0
            );
            // The coarsest pair (a/h = 6 to 12) is pre-asymptotic: reported, not asserted.
            if h < 0.05 {
                assert!(order >= 1.0, "order {order} below 1 at h = {h}");
            }
        }
        prev = Some((n, e));
        errs.push(e);
    }
    // The last size is the case's default mesh.
    let s = run_ok(
        1,
        &repo().join("cases/sneddon.toml"),
        &out_dir("sneddon_default"),
        &[],
    );
    let e = num(&s, &["errors", "opening_l2_rel"]);
    assert!((e - errs[2]).abs() <= 1e-12 * e, "default mesh is h = 0.04");
    assert!(e <= 0.03, "opening error {e} above 3%");
    let s2 = run_ok(
        2,
        &repo().join("cases/sneddon.toml"),
        &out_dir("sneddon_default_2"),
        &[],
    );
    let e2 = num(&s2, &["errors", "opening_l2_rel"]);
    println!("default mesh: 1 rank {e:.6e}, 2 ranks {e2:.6e}");
    assert!((e - e2).abs() <= 1e-6 * e);
}

/// The crack inclined at 30 degrees agrees with the horizontal one within 1%.
#[test]
fn sneddon_inclined_agrees_within_one_percent() {
    let a = run_ok(
        1,
        &repo().join("cases/sneddon.toml"),
        &out_dir("sneddon_h"),
        &[],
    );
    let b = run_ok(
        1,
        &repo().join("cases/sneddon-inclined.toml"),
        &out_dir("sneddon_i"),
        &[],
    );
    let (ea, eb) = (
        num(&a, &["errors", "opening_l2_rel"]),
        num(&b, &["errors", "opening_l2_rel"]),
    );
    let (wa, wb) = (
        num(&a, &["qoi", "opening_max"]),
        num(&b, &["qoi", "opening_max"]),
    );
    println!(
        "horizontal: error {ea:.4e}, w_max {wa:.6e}; inclined 30 deg: error {eb:.4e}, w_max {wb:.6e}; max opening differs by {:.3e}",
        (wb - wa).abs() / wa
    );
    assert!((ea - eb).abs() <= 0.01, "errors {ea} and {eb}");
    assert!((wa - wb).abs() <= 0.01 * wa, "max openings {wa} and {wb}");
}

fn write_case(name: &str, text: &str) -> std::path::PathBuf {
    let dir = out_dir(&format!("case_{name}"));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

/// A fracture across the whole column with kn = 0 cuts the top piece loose (rollers on the sides
/// only): refused before the solve with a message naming the piece; with kn > 0 it runs.
#[test]
fn pieces_cut_loose_are_refused() {
    let text = std::fs::read_to_string(repo().join("cases/terzaghi.toml")).unwrap();
    let frac = "[[fracture]]\nname = \"cut\"\npoints = [[0.0, 0.5], [0.1, 0.5]]\naperture = 1.0e-4\npermeability = 1.0e-10\nnormal_stiffness = KN\n\n[[boundary]]\npart = \"bottom\"";
    let with = |kn: &str| text.replace("[[boundary]]\npart = \"bottom\"", &frac.replace("KN", kn));
    let case = write_case("cut_loose", &with("0.0"));
    let o = run(1, &case, &out_dir("cut_loose_out"), &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    println!("{err}");
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("piece 2") && err.contains("`cut`") && err.contains("normal_stiffness"));
    assert!(!err.contains("panicked"));
    let case = write_case("cut_held", &with("1.0e10"));
    let tail = ["--set", "time.end=1.0", "--set", "time.output_times=[1.0]"];
    let s = run_ok(1, &case, &out_dir("cut_held_out"), &tail);
    assert!(num(&s, &["qoi", "displacement_y_max_abs"]) > 0.0);
}

/// Parses `-snes_monitor` output into one residual history per Newton solve.
fn newton_histories(stdout: &str) -> Vec<Vec<f64>> {
    let mut out: Vec<Vec<f64>> = Vec::new();
    for l in stdout.lines() {
        let w: Vec<&str> = l.split_whitespace().collect();
        if w.len() >= 5 && w[1] == "SNES" && w[2] == "Function" {
            let (Ok(k), Ok(r)) = (w[0].parse::<usize>(), w[4].parse::<f64>()) else {
                continue;
            };
            if k == 0 {
                out.push(Vec::new());
            }
            if let Some(h) = out.last_mut() {
                h.push(r);
            }
        }
    }
    out
}

/// Newton on the cubic-law case: every step converges (to 1e-6 of its first residual; the
/// residual reaches its round-off floor near 1e-7), and the last iterations of each solve show quadratic
/// convergence: the observed order log(r_{k+1}/r_k) / log(r_k/r_{k-1}) of the last triple before
/// the floor is at least 1.6.
#[test]
fn newton_converges_quadratically_with_the_cubic_law() {
    let case = repo().join("cases/cubic-law-injection.toml");
    let out = out_dir("cubic_newton");
    let o = run(1, &case, &out, &["-snes_monitor"]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let hs = newton_histories(&stdout);
    assert!(hs.len() >= 8, "one history per step: {}", hs.len());
    let mut orders = Vec::new();
    for h in &hs {
        let txt: Vec<String> = h.iter().map(|r| format!("{r:.3e}")).collect();
        println!("Newton residuals: {}", txt.join(" -> "));
        assert!(
            h[h.len() - 1] <= 1e-6 * h[0],
            "converged: {:e}",
            h[h.len() - 1] / h[0]
        );
        // The rate is measured above the round-off floor of the residual (the value Newton
        // stagnates at, about 1e-7 of the first residual here): iterates within a factor 10 of
        // the final value are left out.
        let floor = h[h.len() - 1];
        let n = h.iter().take_while(|&&r| r > 10.0 * floor).count();
        if n < 3 {
            // The undrained step (no flow yet: linear), or too few iterates above the floor.
            continue;
        }
        let q = (h[n - 1] / h[n - 2]).ln() / (h[n - 2] / h[n - 3]).ln();
        orders.push(q);
    }
    assert!(
        orders.len() >= 4,
        "steps with a measurable rate: {}",
        orders.len()
    );
    println!("observed orders of the last triple: {orders:?}");
    for q in orders {
        assert!(q >= 1.6, "order {q}");
    }
    let s = summary(&out);
    assert!(num(&s, &["jacobian_assemblies"]) >= 2.0 * hs.len() as f64);
}

fn files_with(dir: &Path, suffix: &str) -> usize {
    std::fs::read_dir(dir)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .ends_with(suffix)
        })
        .count()
}

/// The report's four scenes (seven cases) on 1 and 2 ranks, shortened to their first output time:
/// same DOFs and the same answer, PNG figures and the fracture VTU written, no NaN.
#[test]
fn the_four_scenes_run_on_1_and_2_ranks_with_figures() {
    let scenes = [
        ("lamb-single-crack", "1.0e3"),
        ("four-fractures-conductive", "1.0e3"),
        ("four-fractures-blocking", "1.0e3"),
        ("stretch-crack-free", "1.0e3"),
        ("stretch-crack-pressure", "1.0e3"),
        ("two-wells-conductive", "1.0e4"),
        ("two-wells-blocking", "1.0e4"),
    ];
    for (name, t) in scenes {
        let case = repo().join(format!("cases/{name}.toml"));
        let end = format!("time.end={t}");
        let outs = format!("time.output_times=[{t}]");
        let args = ["--set", end.as_str(), "--set", outs.as_str()];
        let d1 = out_dir(&format!("scene_{name}_1"));
        let d2 = out_dir(&format!("scene_{name}_2"));
        // MUMPS, so that 1 and 2 ranks differ only by round-off.
        let direct = ["-options_file", "petsc-options/poro-direct.opts"];
        let s1 = run_ok(1, &case, &d1, &[&args[..], &direct[..]].concat());
        let s2 = run_ok(2, &case, &d2, &[&args[..], &direct[..]].concat());
        assert_eq!(s1["dofs"], s2["dofs"], "{name}");
        assert!(
            num(&s1, &["dofs", "pf"]) > 0.0,
            "{name}: fracture pressures"
        );
        for key in [
            "displacement_y_max_abs",
            "displacement_x_max_abs",
            "pressure_max",
        ] {
            let (a, b) = (num(&s1, &["qoi", key]), num(&s2, &["qoi", key]));
            assert!(
                a.is_finite() && (a - b).abs() <= 1e-6 * a.abs(),
                "{name} {key}: {a} vs {b}"
            );
        }
        for d in [&d1, &d2] {
            assert!(
                files_with(d, ".png") >= 2,
                "{name}: figures in {}",
                d.display()
            );
            assert!(files_with(d, "_fractures.vtu") >= 1, "{name}: fracture VTU");
        }
        let last = std::fs::read_dir(&d1)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.to_string_lossy().ends_with("_fractures.vtu"))
            .max()
            .unwrap();
        let opening = vtu_array(&last, "opening");
        assert!(!opening.is_empty() && opening.iter().all(|v| v.is_finite()));
        println!(
            "{name}: dofs {}, max |uy| {:.4e} m, max |ux| {:.4e} m, p_max {:.6e} Pa, max opening {:.3e} m",
            s1["dofs"],
            num(&s1, &["qoi", "displacement_y_max_abs"]),
            num(&s1, &["qoi", "displacement_x_max_abs"]),
            num(&s1, &["qoi", "pressure_max"]),
            opening.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b))
        );
    }
}

/// Penalty contact on the Lamb crack (compressed, traction-free faces): without contact the faces
/// interpenetrate by millimetres; with `contact_stiffness = 1e10` Pa/m they close instead, the
/// penetration being bounded by the contact traction over kc (tens of kPa / 1e10 Pa/m ~ 1e-5 m).
#[test]
fn contact_closes_the_faces_instead_of_interpenetrating() {
    let case = repo().join("cases/lamb-single-crack.toml");
    let mut gap = Vec::new();
    for kc in ["0.0", "1.0e10"] {
        let out = out_dir(&format!("contact_{kc}"));
        let set_kc = format!("fracture.0.contact_stiffness={kc}");
        let args = [
            "--set",
            set_kc.as_str(),
            "--set",
            "time.end=1.0e3",
            "--set",
            "time.output_times=[1.0e3]",
        ];
        let s = run_ok(1, &case, &out, &args);
        let vtu = out.join("lamb-single-crack_0001_fractures.vtu");
        // Aperture w0 + opening (w0 = 1 mm): negative where the faces overlap.
        let ap = vtu_array(&vtu, "aperture");
        let min = ap.iter().fold(f64::INFINITY, |a, &b| a.min(b));
        println!(
            "contact_stiffness {kc}: smallest w0 + opening {min:.4e} m, Newton {} in {} steps",
            s["newton_iterations"], s["steps"]
        );
        gap.push(min);
    }
    assert!(
        gap[0] < -1e-3,
        "without contact the faces overlap: {}",
        gap[0]
    );
    assert!(
        gap[1] > -2e-5,
        "with contact the overlap is the penalty's: {}",
        gap[1]
    );
}
