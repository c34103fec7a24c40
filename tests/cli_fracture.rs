//! Discrete-fracture flow through the binary: exact fluxes with a conductive and a blocking
//! fracture, a random network on 1 and 2 ranks, fracture output. Fracture mechanics:
//! tests/cli_fracture_mechanics.rs.

mod common;
use common::*;

#[test]
fn exact_fluxes_with_one_fracture_on_1_and_2_ranks() {
    for kind in ["parallel", "barrier"] {
        let case = repo().join(format!("cases/fracture-{kind}-flow.toml"));
        for ranks in [1, 2] {
            let s = run_ok(ranks, &case, &out_dir(&format!("frac_{kind}_{ranks}")), &[]);
            let e = num(&s, &["errors", "flux_rel"]);
            let out = -num(&s, &["qoi", "inflow_right"]);
            let exact = num(&s, &["qoi", "inflow_exact"]);
            println!(
                "{kind}, {ranks} rank(s): flux_rel {e:.3e}, outflow rel {:.3e}, pf DOFs {}",
                (out - exact).abs() / exact,
                s["dofs"]["pf"]
            );
            assert!(e <= 1e-10, "{kind}: flux_rel {e:e}");
            assert!(
                (out - exact).abs() <= 1e-10 * exact,
                "{kind}: outflow {out} vs {exact}"
            );
            assert!(num(&s, &["dofs", "pf"]) > 0.0);
        }
        let s = run_ok(
            1,
            &case,
            &out_dir(&format!("frac_{kind}_centroid")),
            &["--set", "flow.cell_centre=centroid"],
        );
        println!(
            "{kind}, centroid centres: flux_rel {:.3e} (reported, not asserted)",
            num(&s, &["errors", "flux_rel"])
        );
    }
}

#[test]
fn fracture_cells_are_written_in_the_same_time_series() {
    let out = out_dir("frac_output");
    let s = run_ok(
        1,
        &repo().join("cases/fracture-parallel-flow.toml"),
        &out,
        &[],
    );
    let pvd = std::fs::read_to_string(out.join("fracture-parallel-flow.pvd")).unwrap();
    assert!(
        pvd.contains("fracture-parallel-flow_0000_fractures.vtu") && pvd.contains("part=\"1\""),
        "{pvd}"
    );
    let vtu = out.join("fracture-parallel-flow_0000_fractures.vtu");
    let pf = vtu_array(&vtu, "fracture_pressure");
    let bytes = std::fs::read(&vtu).unwrap();
    let head = String::from_utf8_lossy(&bytes[..bytes.len().min(4096)]);
    let nf = num(&s, &["dofs", "pf"]) as usize;
    assert!(nf > 10 && pf.len() == nf);
    assert!(head.contains(&format!("NumberOfCells=\"{nf}\"")), "{head}");
    // Only the points of the fracture cells: every point is used, and each cell is a VTK line.
    let conn = vtu_array_i64(&vtu, "connectivity");
    let points = vtu_array(&vtu, "Points").len() / 3;
    let mut used: Vec<i64> = conn.clone();
    used.sort_unstable();
    used.dedup();
    assert_eq!(used, (0..points as i64).collect::<Vec<_>>());
    assert_eq!(conn.len(), 2 * nf);
    // Pressure along a conductive fracture on the drop is linear: between the end values.
    assert!(pf.iter().all(|&p| (0.0..=1e6).contains(&p)));
}

/// A network of 50 random segments (fixed seed) with many intersections meshes and solves; 1 and 2
/// ranks agree.
#[test]
fn random_network_of_50_fractures_on_1_and_2_ranks() {
    let mut seed: u64 = 12345;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64) / ((1u64 << 53) as f64)
    };
    let mut text =
        std::fs::read_to_string(repo().join("cases/fracture-parallel-flow.toml")).unwrap();
    let start = text.find("[[fracture]]").unwrap();
    let end = text.find("[[boundary]]").unwrap();
    let mut fr = String::new();
    for i in 0..50 {
        let (cx, cy) = (0.25 + 1.5 * rnd(), 0.25 + 0.5 * rnd());
        let (ang, half) = (std::f64::consts::PI * rnd(), 0.05 + 0.15 * rnd());
        let (dx, dy) = (half * ang.cos(), half * ang.sin());
        fr.push_str(&format!(
            "[[fracture]]\nname = \"f{i}\"\npoints = [[{:.6}, {:.6}], [{:.6}, {:.6}]]\naperture = 1.0e-3\npermeability = 1.0e-8\n\n",
            cx - dx,
            cy - dy,
            cx + dx,
            cy + dy
        ));
    }
    text.replace_range(start..end, &fr);
    let text = text.replace("[exact]\nsolution = \"fracture-parallel-flow\"\n", "");
    let dir = out_dir("case_network");
    std::fs::create_dir_all(&dir).unwrap();
    let case = dir.join("network.toml");
    std::fs::write(&case, text).unwrap();
    let s1 = run_ok(1, &case, &out_dir("network_1"), &[]);
    let s2 = run_ok(2, &case, &out_dir("network_2"), &[]);
    assert_eq!(s1["dofs"], s2["dofs"]);
    let (q1, q2) = (
        num(&s1, &["qoi", "inflow_left"]),
        num(&s2, &["qoi", "inflow_left"]),
    );
    let (o1, o2) = (
        -num(&s1, &["qoi", "inflow_right"]),
        -num(&s2, &["qoi", "inflow_right"]),
    );
    println!("network: dofs {}, inflow 1 rank {q1:.9e}, 2 ranks {q2:.9e}; outflow {o1:.9e} / {o2:.9e}; min angle {}", s1["dofs"], s1["mesh"]["min_angle_deg"]);
    assert!((q1 - q2).abs() <= 1e-9 * q1 && (q1 - o1).abs() <= 1e-9 * q1);
    // The fractures conduct: more flow than the matrix alone (k_m H dp / (mu L) = 5e-4).
    assert!(q1 > 5e-4 * 1.01);
    assert!(num(&s1, &["dofs", "pf"]) > 50.0);
}

fn read_line_csv(path: &std::path::Path) -> Vec<f64> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .skip(1)
        .map(|l| l.split(',').nth(3).unwrap().parse::<f64>().unwrap())
        .collect()
}

/// Flemisch et al. 2018 benchmark 2: pressure along y = 0.7 and x = 0.5 (CSV and PNG) and the
/// difference to a run on a 4x finer mesh of our own.
#[test]
fn flemisch_regular_network_against_a_4x_refined_run() {
    for kind in ["conductive", "blocking"] {
        let case = repo().join(format!("cases/flemisch-regular-{kind}.toml"));
        let coarse = out_dir(&format!("flemisch_{kind}_h"));
        let fine = out_dir(&format!("flemisch_{kind}_h4"));
        let s = run_ok(1, &case, &coarse, &[]);
        let f = run_ok(1, &case, &fine, &["--set", "mesh.size=0.005"]);
        for line in ["y07", "x05"] {
            let name = format!("flemisch-regular-{kind}_line_{line}_0000");
            assert!(coarse.join(format!("{name}.png")).exists());
            let a = read_line_csv(&coarse.join(format!("{name}.csv")));
            let b = read_line_csv(&fine.join(format!("{name}.csv")));
            assert_eq!(a.len(), 201);
            assert_eq!(a.len(), b.len());
            let d = (a.iter().zip(&b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64)
                .sqrt();
            let n = (b.iter().map(|y| y * y).sum::<f64>() / b.len() as f64).sqrt();
            println!(
                "{kind}, line {line}: DOFs {} (p + pf) vs {} refined; relative L2 difference {:.3e}",
                num(&s, &["dofs", "p"]) + num(&s, &["dofs", "pf"]),
                num(&f, &["dofs", "p"]) + num(&f, &["dofs", "pf"]),
                d / n
            );
            assert!(d / n < 1e-2, "{kind} {line}: {:e}", d / n);
        }
    }
}

/// Fracture fluxes in the fracture VTU: along the conductive fracture of the parallel-flow case the
/// flux is k_f a dp / (mu L) in every cell and nothing leaks to the matrix (linear pressure).
#[test]
fn fracture_flux_output_matches_the_parallel_flow_solution() {
    let out = out_dir("frac_flux");
    run_ok(
        1,
        &repo().join("cases/fracture-parallel-flow.toml"),
        &out,
        &[],
    );
    let vtu = out.join("fracture-parallel-flow_0000_fractures.vtu");
    let along = vtu_array(&vtu, "fracture_flux");
    let exchange = vtu_array(&vtu, "matrix_exchange");
    let q = 1e-8 * 1e-3 * 1e6 / (1e-3 * 2.0);
    let worst = along.iter().map(|a| (a - q).abs() / q).fold(0.0, f64::max);
    let leak = exchange.iter().map(|e| e.abs()).fold(0.0, f64::max) / q;
    println!("fracture flux: worst relative deviation {worst:.2e}, largest matrix exchange / q {leak:.2e}");
    assert!(worst < 1e-8 && leak < 1e-8);
}

/// A rate well on a fracture is a source in that fracture cell: at steady state the boundaries take
/// out exactly what the well injects on top of the through-flow.
#[test]
fn rate_well_in_a_fracture_cell() {
    let text = std::fs::read_to_string(repo().join("cases/fracture-parallel-flow.toml")).unwrap();
    let text = text.replace(
        "[[boundary]]\npart = \"left\"",
        "[[well]]\nname = \"frac-injector\"\npoints_unused = 0\n\n[[boundary]]\npart = \"left\"",
    );
    let text = text.replace("points_unused = 0", "point = [1.0, 0.5]\nrate = 1.0e-3");
    let text = text.replace("[exact]\nsolution = \"fracture-parallel-flow\"\n", "");
    let dir = out_dir("case_frac_well");
    std::fs::create_dir_all(&dir).unwrap();
    let case = dir.join("frac_well.toml");
    std::fs::write(&case, text).unwrap();
    for ranks in [1, 2] {
        let s = run_ok(ranks, &case, &out_dir(&format!("frac_well_{ranks}")), &[]);
        let (l, r) = (
            num(&s, &["qoi", "inflow_left"]),
            num(&s, &["qoi", "inflow_right"]),
        );
        println!(
            "{ranks} rank(s): inflow left {l:.9e}, right {r:.9e}, sum + well {:.3e}",
            l + r + 1e-3
        );
        assert!(
            (l + r + 1e-3).abs() <= 1e-9 * 1e-3,
            "balance {l} + {r} + 1e-3"
        );
        // The well raises the pressure: less comes in on the left than without it (5.5e-3).
        assert!(l < 5.5e-3);
    }
}

/// `cases/fracture-parallel-flow.toml` without its exact solution and with a 2e5 Pa
/// bottom-hole-pressure well at (1.02, 0.5), on the fracture; `keys` adds its name and radius.
fn parallel_flow_with_well(name: &str, keys: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string(repo().join("cases/fracture-parallel-flow.toml")).unwrap();
    let text = text.replace(
        "[[boundary]]\npart = \"left\"",
        &format!("[[well]]\n{keys}\npoint = [1.02, 0.5]\nbottom_hole_pressure = 2.0e5\n\n[[boundary]]\npart = \"left\""),
    );
    let text = text.replace("[exact]\nsolution = \"fracture-parallel-flow\"\n", "");
    let dir = out_dir(&format!("case_{name}"));
    std::fs::create_dir_all(&dir).unwrap();
    let case = dir.join(format!("{name}.toml"));
    std::fs::write(&case, text).unwrap();
    case
}

/// A bottom-hole-pressure well on the conductive fracture of the parallel-flow case (fracture well
/// index 2 k_f w L / (L/2 - r_w)^2): at steady state the boundaries' net inflow is what the well
/// produces, and the production follows the index from the fracture pressure.
#[test]
fn bhp_well_in_a_fracture_cell_balances_the_boundaries() {
    let case = parallel_flow_with_well("frac_bhp", "name = \"fprod\"\nradius = 0.01");
    for ranks in [1, 2] {
        let s = run_ok(ranks, &case, &out_dir(&format!("frac_bhp_{ranks}")), &[]);
        let (l, r) = (
            num(&s, &["qoi", "inflow_left"]),
            num(&s, &["qoi", "inflow_right"]),
        );
        let w = num(&s, &["qoi", "well_rate_fprod"]);
        let bal = (l + r + w).abs() / w.abs();
        println!(
            "{ranks} rank(s): inflow left {l:.9e}, right {r:.9e}, well rate {w:.9e}; |in + well| / |well| = {bal:.3e}"
        );
        // A producer (negative injection rate) that takes a real share of the through-flow 5.5e-3.
        assert!(w < -1e-4, "well rate {w}");
        assert!(bal <= 1e-9, "balance {l} + {r} + {w}");
        // The well (2e5 Pa, below the fracture's 5e5 Pa at mid length without it) draws more in on
        // the left than the through-flow alone (5.5e-3).
        assert!(l > 5.5e-3, "{l} {r}");
    }
}

/// A bottom-hole-pressure well wider than half its fracture cell is refused with the well named.
#[test]
fn bhp_well_wider_than_its_fracture_cell_is_an_input_error() {
    let case = parallel_flow_with_well("frac_bhp_fat", "name = \"fat\"\nradius = 0.5");
    let o = run(1, &case, &out_dir("frac_bhp_fat_out"), &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("well.0 (`fat`)") && err.contains("well_radius") && !err.contains("panicked"),
        "{err}"
    );
}
