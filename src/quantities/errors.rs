//! Errors against the exact solution of a case (L2 and energy norms of the displacement, L2 of the
//! pressure, the opening of Sneddon's crack).

use super::face_jumps;
use crate::mesh::Mesh;
use crate::output::fields::Fieldset;
use crate::physics::mechanics;
use crate::physics::quadrature::{barycentric_to_point, triangle_rule};
use crate::scene::Exact;
use crate::system::System;
use mpi::collective::SystemOperation;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use std::collections::BTreeMap;

/// Errors against the exact solution at time t, reduced over ranks (owned cells only).
#[allow(clippy::too_many_arguments)]
pub fn compute_errors(
    world: &SimpleCommunicator,
    mesh: &Mesh,
    cells: &[u32],
    exact: &Exact,
    fs: &Fieldset,
    d: Option<&nalgebra::Matrix3<f64>>,
    p0: f64,
    t: f64,
) -> BTreeMap<String, f64> {
    let mut acc = [0.0f64; 8];
    let ue = |c: u32| -> [f64; 6] {
        let tr = mesh.triangles[c as usize];
        let mut u = [0.0; 6];
        for a in 0..3 {
            u[2 * a] = fs.u[tr[a] as usize][0];
            u[2 * a + 1] = fs.u[tr[a] as usize][1];
        }
        u
    };
    for &c in cells {
        let x = mesh.cell_coords(c);
        if !fs.u.is_empty() && exact.has_displacement() {
            if let (Exact::Elastic(e), Some(d)) = (exact, d) {
                let r = mechanics::element_error_contributions(
                    &x,
                    &ue(c),
                    d,
                    |p| e.displacement(p),
                    |p| e.gradient(p),
                );
                acc[0] += r.l2_error_squared;
                acc[1] += r.l2_exact_squared;
                acc[2] += r.energy_error_squared;
                acc[3] += r.energy_exact_squared;
            } else {
                let u = ue(c);
                let (area, _) = crate::geometry::p1_gradients(&x);
                for &(l, w) in triangle_rule(5) {
                    let p = barycentric_to_point(&x, l);
                    let uh = [
                        l[0] * u[0] + l[1] * u[2] + l[2] * u[4],
                        l[0] * u[1] + l[1] * u[3] + l[2] * u[5],
                    ];
                    let ex = exact.displacement(p, t);
                    acc[0] += area * w * ((uh[0] - ex[0]).powi(2) + (uh[1] - ex[1]).powi(2));
                    acc[1] += area * w * (ex[0] * ex[0] + ex[1] * ex[1]);
                }
            }
        }
        if !fs.p.is_empty() && exact.pressure(x[0], t).is_some() {
            let (area, _) = crate::geometry::p1_gradients(&x);
            let ph = fs.p[c as usize] - p0;
            for &(l, w) in triangle_rule(5) {
                let p = barycentric_to_point(&x, l);
                let ex = exact.pressure(p, t).unwrap_or(0.0);
                acc[4] += area * w * (ph - ex).powi(2);
                acc[5] += area * w * ex * ex;
            }
        }
    }
    let mut g = [0.0f64; 8];
    world.all_reduce_into(&acc[..], &mut g[..], SystemOperation::sum());
    let mut out = BTreeMap::new();
    let rel = |a: f64, b: f64| if b > 0.0 { (a / b).sqrt() } else { a.sqrt() };
    if !fs.u.is_empty() && g[1] > 0.0 {
        out.insert("displacement_l2_rel".to_string(), rel(g[0], g[1]));
        if exact.is_elastic() {
            out.insert("displacement_energy_rel".to_string(), rel(g[2], g[3]));
        }
    }
    if g[5] > 0.0 {
        out.insert("pressure_l2_rel".to_string(), rel(g[4], g[5]));
    }
    out
}

/// Sneddon's crack: relative L2 error of the opening over the crack without the 10% of its length
/// nearest each tip (|s| <= 0.8 a), with the opening linear on each fracture cell (5-point Gauss on
/// the clipped piece). Computed from the gathered fields, so the same on every rank.
pub fn opening_error(mesh: &Mesh, system: &System, fs: &Fieldset, exact: &Exact) -> Option<f64> {
    let Exact::Sneddon {
        centre,
        tangent,
        half_length,
        ..
    } = exact
    else {
        return None;
    };
    let fm = system.fmech.as_ref()?;
    let smax = 0.8 * half_length;
    let (mut num, mut den) = (0.0, 0.0);
    for (f, (w, _)) in fm.faces.iter().zip(face_jumps(fm, fs)) {
        let x = [mesh.points[f[0][0] as usize], mesh.points[f[0][1] as usize]];
        let s = x.map(|p| (p[0] - centre[0]) * tangent[0] + (p[1] - centre[1]) * tangent[1]);
        let (lo, hi) = (s[0].min(s[1]).max(-smax), s[0].max(s[1]).min(smax));
        if hi <= lo || (s[1] - s[0]).abs() == 0.0 {
            continue;
        }
        for &(xi, wt) in crate::physics::quadrature::line_rule(9) {
            let sq = lo + (hi - lo) * xi;
            let t = (sq - s[0]) / (s[1] - s[0]);
            let wh = (1.0 - t) * w[0] + t * w[1];
            let p = [centre[0] + sq * tangent[0], centre[1] + sq * tangent[1]];
            let we = exact.opening(p).unwrap_or(0.0);
            let jw = (hi - lo) * wt;
            num += jw * (wh - we).powi(2);
            den += jw * we * we;
        }
    }
    (den > 0.0).then(|| (num / den).sqrt())
}
