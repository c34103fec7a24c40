//! Wells: cell location, Peaceman equivalent radius and index, steady radial flow.
mod flow_common;

use flow_common::{delaunay, mesh_from, perturbed_delaunay_grid, split_square_grid, Lcg, Triplets};
use fracporo::geometry::length;
use fracporo::physics::flow::{
    bhp_well_flux, boundary_pressure_flux, build_tpfa, face_flux, locate_cell,
    peaceman_equivalent_radius, peaceman_well_index, rate_well_flux, CellCentre, FlowError,
};
use std::f64::consts::PI;

const K: f64 = 1e-13;
const MU: f64 = 1e-3;

#[test]
fn locate_cell_inside_on_edges_outside() {
    let mesh = split_square_grid(4, 4, 1.0, 1.0);
    // Strictly inside the lower-right triangle of square (1, 2).
    let c = locate_cell(&mesh, [0.3, 0.52]).unwrap();
    let l = fracporo::geometry::barycentric(&mesh.cell_coords(c), [0.3, 0.52]).unwrap();
    assert!(l.iter().all(|&v| v > 0.0));
    // On a diagonal (shared edge), at a vertex, on the outer boundary: some cell, deterministic.
    for p in [[0.375, 0.375], [0.5, 0.5], [0.0, 0.3], [1.0, 1.0]] {
        let c = locate_cell(&mesh, p).unwrap();
        assert_eq!(Some(c), locate_cell(&mesh, p));
        let l = fracporo::geometry::barycentric(&mesh.cell_coords(c), p).unwrap();
        assert!(l.iter().all(|&v| v >= -1e-12), "{p:?} {l:?}");
    }
    assert_eq!(locate_cell(&mesh, [1.2, 0.5]), None);
    assert_eq!(locate_cell(&mesh, [f64::NAN, 0.5]), None);
}

/// The bucket locator (line sampling) answers exactly like the scan, also on vertices and edges
/// (where several cells contain the point and the tie rule decides), on the boundary, just
/// outside it and far away.
#[test]
fn bucket_locator_agrees_with_the_scan_everywhere() {
    use fracporo::mesh::CellLocator;
    for mesh in [
        split_square_grid(7, 5, 3.0, 2.0),
        perturbed_delaunay_grid(12, 9, 1.0, 0.7, 0.3, 7),
    ] {
        let loc = CellLocator::new(&mesh);
        let mut pts: Vec<[f64; 2]> = mesh.points.clone();
        for t in &mesh.triangles {
            for a in 0..3 {
                let (p, q) = (
                    mesh.points[t[a] as usize],
                    mesh.points[t[(a + 1) % 3] as usize],
                );
                pts.push([0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1])]);
                pts.push([0.25 * p[0] + 0.75 * q[0], 0.25 * p[1] + 0.75 * q[1]]);
            }
        }
        let (xmax, ymax) = mesh
            .points
            .iter()
            .fold((0.0f64, 0.0f64), |(a, b), p| (a.max(p[0]), b.max(p[1])));
        let mut rng = Lcg(11);
        for _ in 0..2000 {
            pts.push([
                (0.5 + 0.6 * rng.next()) * xmax,
                (0.5 + 0.6 * rng.next()) * ymax,
            ]);
        }
        pts.extend([
            [-1e-14, 0.3 * ymax],
            [xmax + 1e-14, 0.5 * ymax],
            [0.5 * xmax, -1e-3],
            [1e6, 1e6],
            [f64::NAN, 0.0],
            [0.0, f64::INFINITY],
        ]);
        let mut inside = 0;
        for p in pts {
            let a = locate_cell(&mesh, p);
            assert_eq!(loc.locate(&mesh, p), a, "{p:?}");
            inside += a.is_some() as usize;
        }
        assert!(inside > 1000, "{inside}");
    }
}

#[test]
fn peaceman_square_grid_recovers_classical_radius() {
    // Split squares: the well cell's cocircular partner is merged; its stencil is the classical
    // five-point one, so r_e = exp(-pi/2) dx = 0.2079 dx (Peaceman 1978).
    let dx = 10.0;
    let mesh = split_square_grid(9, 9, 9.0 * dx, 9.0 * dx);
    let t = build_tpfa(&mesh, &|_| [[K, 0.0], [0.0, K]], CellCentre::Circumcentre).unwrap();
    let w = [4.5 * dx, 4.5 * dx];
    let c = locate_cell(&mesh, w).unwrap();
    let re = peaceman_equivalent_radius(&t, c, w, K, &[]).unwrap();
    println!(
        "split squares: r_e / dx = {:.6} (exp(-pi/2) = {:.6})",
        re / dx,
        (-PI / 2.0).exp()
    );
    assert!((re / dx - (-PI / 2.0).exp()).abs() < 1e-5);
}

#[test]
fn peaceman_index_properties() {
    let re = 2.0;
    let wi: Vec<f64> = [0.05, 0.1, 0.2, 0.5]
        .iter()
        .map(|&rw| peaceman_well_index(K, re, rw).unwrap())
        .collect();
    assert!(wi.iter().all(|&v| v > 0.0));
    assert!(
        wi.windows(2).all(|w| w[1] > w[0]),
        "WI grows with the well radius"
    );
    assert!(matches!(
        peaceman_well_index(K, re, 2.5),
        Err(FlowError::WellRadiusTooLarge { .. })
    ));
    assert!(peaceman_well_index(-K, re, 0.1).is_err());
}

/// Disc of radius ~R meshed by Delaunay rings around an equilateral central triangle whose
/// circumcentre is the origin.
fn disc_mesh() -> fracporo::mesh::Mesh {
    let a = 1.0; // circumradius of the central triangle
    let mut pts = Vec::new();
    for k in 0..3 {
        let th = PI / 2.0 + 2.0 * PI * k as f64 / 3.0;
        pts.push([a * th.cos(), a * th.sin()]);
    }
    let mut r = a;
    let mut ring = 0;
    let mut n = 3usize;
    let mut outer = 0;
    while r < 60.0 {
        ring += 1;
        n = (n * 2).min(60);
        let dr = (2.0 * PI * r / n as f64).max(0.0);
        r += dr.max(0.6 * a);
        outer = pts.len();
        let off = if ring % 2 == 1 { 0.5 } else { 0.0 };
        for k in 0..n {
            let th = PI / 2.0 + 2.0 * PI * (k as f64 + off) / n as f64;
            pts.push([r * th.cos(), r * th.sin()]);
        }
    }
    let _ = outer;
    let (pts, tris) = delaunay(&pts);
    mesh_from(pts, tris, &["outer"], &|_| 0)
}

#[test]
fn steady_radial_flow_well_index() {
    let mesh = disc_mesh();
    let t = build_tpfa(&mesh, &|_| [[K, 0.0], [0.0, K]], CellCentre::Circumcentre).unwrap();
    let w = [0.0, 0.0];
    let wc = locate_cell(&mesh, w).unwrap();
    assert!(length(t.cell_centres[wc as usize], w) < 1e-12);
    let (q, rw, pw) = (1e-5, 0.1, 2.0e7); // m^2/s injection, m, Pa
    let lam = 1.0 / MU;
    let exact = |x: [f64; 2]| pw - q / (2.0 * PI * K * lam) * (length(x, w) / rw).ln();
    let n = mesh.num_cells();
    let mut jac = Triplets::new(n);
    let mut rhs = vec![0.0; n];
    let x = &t.cell_centres;
    for f in &t.faces {
        let [i, j] = [f.cells[0] as usize, f.cells[1] as usize];
        let (_, di, dj) =
            face_flux(f.transmissibility, lam, 0.0, 0.0, 0.0, [0.0; 2], x[i], x[j]).unwrap();
        jac.add(i, i, di);
        jac.add(i, j, dj);
        jac.add(j, i, -di);
        jac.add(j, j, -dj);
    }
    for b in &t.boundary_faces {
        let i = b.cell as usize;
        let (q0, d) = boundary_pressure_flux(
            b.half_transmissibility,
            lam,
            0.0,
            exact(b.midpoint),
            0.0,
            [0.0; 2],
            x[i],
            b.midpoint,
        )
        .unwrap();
        jac.add(i, i, d);
        rhs[i] -= q0;
    }
    rhs[wc as usize] -= rate_well_flux(q).unwrap();
    let p = jac.solve_cg(&rhs, 1e-14);
    let re = peaceman_equivalent_radius(&t, wc, w, K, &[]).unwrap();
    let wi = peaceman_well_index(K, re, rw).unwrap();
    // Bottom-hole pressure that makes the BHP well inject q: q = WI λ (p_bh − p_cell).
    let p_bh = p[wc as usize] + q / (wi * lam);
    let drawdown = pw - exact([60.0, 0.0]);
    let rel = (p_bh - pw) / drawdown;
    // Away from the well the discrete pressure follows the log profile.
    let mut far = 0.0f64;
    for (c, xc) in x.iter().enumerate() {
        let r = length(*xc, w);
        if r > 5.0 {
            far = far.max(((p[c] - exact(*xc)) / drawdown).abs());
        }
    }
    println!(
        "radial: {} cells, r_e = {re:.4} m (well cell circumradius 1), p_bh error / drawdown = {rel:.3e}, max far-field error / drawdown = {far:.3e}, cocircular {}",
        n, t.cocircular_faces
    );
    assert!(rel.abs() < 0.02, "{rel}");
    // Consistency of the BHP kernel with this p_bh: the well injects q.
    let (out, _) = bhp_well_flux(wi, lam, p[wc as usize], p_bh).unwrap();
    assert!((out + q).abs() < 1e-9 * q);
}
