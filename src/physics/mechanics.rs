//! P1 plane-strain mechanics kernels (linear elasticity on one triangle), no PETSc, no MPI.
//!
//! Conventions used throughout:
//! - element DOF order `[ux0, uy0, ux1, uy1, ux2, uy2]` (node-interleaved), triangle counter-clockwise;
//! - Voigt order `[xx, yy, xy]` with **engineering** shear strain `γ_xy = 2 ε_xy` in strain vectors
//!   and the true shear stress `σ_xy` in stress vectors, so `σ = D ε` and `ε·σ` is the energy density;
//! - displacement gradients are `g[i][j] = ∂u_i/∂x_j` (dimensionless);
//! - units: coordinates and displacements in m, Young's modulus and stresses in Pa, body force in
//!   N/m³, traction in Pa (N/m² — per unit thickness: N/m per m of edge), nodal forces in N per m of
//!   thickness (plane strain, unit thickness).
//!
//! Poroelastic coupling (`− b (p − p0) I`) is not included in [`element_stress`]; it acts through
//! [`volumetric_strain`] (`div u`) and the Biot coupling block assembled elsewhere.

use nalgebra::{Matrix3, SMatrix, SymmetricEigen};

use crate::geometry::p1_gradients;
use crate::physics::quadrature::{barycentric_to_point, TRIANGLE_DEGREE_5};

/// Plane-strain elasticity matrix `D` (Pa) in Voigt order `[xx, yy, xy]` with engineering shear:
/// `σ = D ε`, `D = E / ((1 + ν)(1 − 2ν)) · [[1 − ν, ν, 0], [ν, 1 − ν, 0], [0, 0, (1 − 2ν)/2]]`.
///
/// `young_modulus` in Pa (> 0), `poisson_ratio` dimensionless in (−1, 0.5).
pub fn plane_strain_d(young_modulus: f64, poisson_ratio: f64) -> Matrix3<f64> {
    let (lambda, mu) = lame(young_modulus, poisson_ratio);
    Matrix3::new(
        lambda + 2.0 * mu,
        lambda,
        0.0,
        lambda,
        lambda + 2.0 * mu,
        0.0,
        0.0,
        0.0,
        mu,
    )
}

/// Lamé parameters `(λ, μ)` in Pa from Young's modulus (Pa) and Poisson's ratio:
/// `λ = E ν / ((1 + ν)(1 − 2ν))`, `μ = E / (2 (1 + ν))` (μ is the shear modulus).
pub fn lame(young_modulus: f64, poisson_ratio: f64) -> (f64, f64) {
    let nu = poisson_ratio;
    let lambda = young_modulus * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
    let mu = young_modulus / (2.0 * (1.0 + nu));
    (lambda, mu)
}

/// Strain–displacement matrix `B` (1/m) of a P1 triangle from its shape-function gradients:
/// `ε = B u_e` with `u_e = [ux0, uy0, ux1, uy1, ux2, uy2]` and `ε = [ε_xx, ε_yy, γ_xy]`.
pub fn b_matrix(grads: &[[f64; 2]; 3]) -> SMatrix<f64, 3, 6> {
    let mut b = SMatrix::<f64, 3, 6>::zeros();
    for (a, g) in grads.iter().enumerate() {
        b[(0, 2 * a)] = g[0];
        b[(1, 2 * a + 1)] = g[1];
        b[(2, 2 * a)] = g[1];
        b[(2, 2 * a + 1)] = g[0];
    }
    b
}

/// Element stiffness `K_e = area · Bᵀ D B` (N/m per m of thickness) of the counter-clockwise
/// triangle `x` (m) with elasticity matrix `d` (Pa). Exact for P1 (constant integrand).
pub fn element_stiffness(x: &[[f64; 2]; 3], d: &Matrix3<f64>) -> SMatrix<f64, 6, 6> {
    let (area, grads) = p1_gradients(x);
    SMatrix::<f64, 6, 6>::from_row_slice(&stiffness_entries(area, &grads, d))
}

/// The entries of [`element_stiffness`], row by row, from the triangle's `area` and P1 gradients
/// `grads`: each 2x2 node block `area B_aᵀ (D B_b)` with `D B_b` formed once per node `b`
/// (what the Jacobian hands to its sink; the Biot term reuses the gradients).
pub fn stiffness_entries(area: f64, grads: &[[f64; 2]; 3], d: &Matrix3<f64>) -> [f64; 36] {
    // D B_b (3x2) per node, times the area.
    let mut db = [[[0.0; 2]; 3]; 3];
    for (b, g) in grads.iter().enumerate() {
        for i in 0..3 {
            db[b][i][0] = area * (d[(i, 0)] * g[0] + d[(i, 2)] * g[1]);
            db[b][i][1] = area * (d[(i, 1)] * g[1] + d[(i, 2)] * g[0]);
        }
    }
    let mut k = [0.0; 36];
    for (a, ga) in grads.iter().enumerate() {
        for (b, m) in db.iter().enumerate() {
            for c in 0..2 {
                k[6 * (2 * a) + 2 * b + c] = ga[0] * m[0][c] + ga[1] * m[2][c];
                k[6 * (2 * a + 1) + 2 * b + c] = ga[1] * m[1][c] + ga[0] * m[2][c];
            }
        }
    }
    k
}

/// Internal nodal forces `K_e u = area · Bᵀ (D (B u))` (N per m of thickness) of the nodal
/// displacements `u` (m) on a triangle of `area` (m²) and P1 gradients `grads` (1/m, as
/// `p1_gradients` gives them), through the strain and the stress instead of forming `K_e`:
/// about a fifth of the operations. Equal to [`element_stiffness`] times `u` up to round-off.
pub fn element_internal_force(
    area: f64,
    grads: &[[f64; 2]; 3],
    d: &Matrix3<f64>,
    u: &[f64; 6],
) -> [f64; 6] {
    let eps = strain_of_gradients(grads, u);
    let mut sig = [0.0; 3];
    for (i, s) in sig.iter_mut().enumerate() {
        *s = area * (d[(i, 0)] * eps[0] + d[(i, 1)] * eps[1] + d[(i, 2)] * eps[2]);
    }
    let mut f = [0.0; 6];
    for (a, g) in grads.iter().enumerate() {
        f[2 * a] = g[0] * sig[0] + g[1] * sig[2];
        f[2 * a + 1] = g[1] * sig[1] + g[0] * sig[2];
    }
    f
}

/// Consistent nodal forces (N per m of thickness) of a constant body force `f` (N/m³) on the
/// triangle `x`: `area/3 · f` at each node, in DOF order. Exact.
pub fn element_body_force(x: &[[f64; 2]; 3], f: [f64; 2]) -> [f64; 6] {
    body_force_of_area(p1_gradients(x).0, f)
}

/// [`element_body_force`] of a triangle of `area` (m²).
pub fn body_force_of_area(area: f64, f: [f64; 2]) -> [f64; 6] {
    let w = area / 3.0;
    [w * f[0], w * f[1], w * f[0], w * f[1], w * f[0], w * f[1]]
}

/// Consistent nodal forces `∫ N_a f dΩ` (N per m of thickness) of a variable body force
/// `f(x)` (N/m³) on the triangle `x`, with the 7-point degree-5 rule
/// (exact when `f` is a polynomial of degree ≤ 4).
pub fn element_body_force_fn(x: &[[f64; 2]; 3], f: impl Fn([f64; 2]) -> [f64; 2]) -> [f64; 6] {
    let (area, _) = p1_gradients(x);
    let mut out = [0.0; 6];
    for &(lambda, w) in TRIANGLE_DEGREE_5.iter() {
        let fq = f(barycentric_to_point(x, lambda));
        for a in 0..3 {
            out[2 * a] += area * w * lambda[a] * fq[0];
            out[2 * a + 1] += area * w * lambda[a] * fq[1];
        }
    }
    out
}

/// Consistent nodal forces (N per m of thickness) of a constant traction `t` (Pa) on the edge
/// `x0 → x1`: `L/2 · t` at each end, order `[fx0, fy0, fx1, fy1]`. Exact.
pub fn edge_traction(x0: [f64; 2], x1: [f64; 2], t: [f64; 2]) -> [f64; 4] {
    let half = 0.5 * crate::geometry::length(x0, x1);
    [half * t[0], half * t[1], half * t[0], half * t[1]]
}

/// Constant strain `[ε_xx, ε_yy, γ_xy]` (dimensionless, engineering shear) of the P1 field with
/// nodal displacements `u` (m) on the triangle `x` (m).
pub fn element_strain(x: &[[f64; 2]; 3], u: &[f64; 6]) -> [f64; 3] {
    strain_of_gradients(&p1_gradients(x).1, u)
}

/// [`element_strain`] from the triangle's P1 gradients `grads` (1/m).
#[inline]
pub fn strain_of_gradients(grads: &[[f64; 2]; 3], u: &[f64; 6]) -> [f64; 3] {
    let mut e = [0.0; 3];
    for (a, g) in grads.iter().enumerate() {
        let (ux, uy) = (u[2 * a], u[2 * a + 1]);
        e[0] += g[0] * ux;
        e[1] += g[1] * uy;
        e[2] += g[1] * ux + g[0] * uy;
    }
    e
}

/// Effective (drained) stress `[σ_xx, σ_yy, σ_xy]` (Pa) `= D ε` from a Voigt strain with
/// engineering shear. Tension positive. Pore pressure is not included.
pub fn element_stress(d: &Matrix3<f64>, strain: [f64; 3]) -> [f64; 3] {
    let s = d * nalgebra::Vector3::from(strain);
    [s[0], s[1], s[2]]
}

/// Out-of-plane effective stress `σ_zz = λ (ε_xx + ε_yy)` (Pa) of plane strain (`ε_zz = 0`), with
/// `λ = D[0][1]` of [`plane_strain_d`]; equal to `ν (σ_xx + σ_yy)`.
pub fn out_of_plane_stress(d: &Matrix3<f64>, strain: [f64; 3]) -> f64 {
    d[(0, 1)] * (strain[0] + strain[1])
}

/// Volumetric strain `ε_v = div u = ε_xx + ε_yy` (dimensionless), constant on a P1 triangle.
/// (In plane strain `ε_zz = 0`, so this is the full trace.)
pub fn volumetric_strain(x: &[[f64; 2]; 3], u: &[f64; 6]) -> f64 {
    let e = element_strain(x, u);
    e[0] + e[1]
}

/// Rigid-body modes of a set of nodes as node-interleaved vectors `[ux0, uy0, ux1, uy1, ...]`:
/// `[translation x (1, 0), translation y (0, 1), rotation about the origin (−y, x)]`.
///
/// The vectors are **not normalized**: translations have unit nodal components, the rotation is
/// the infinitesimal rotation of unit angle (1 rad) about the origin, so its entries have units
/// of m per rad. They are linearly independent for ≥ 2 distinct points.
pub fn rigid_body_modes(points: &[[f64; 2]]) -> [Vec<f64>; 3] {
    let n = points.len();
    let mut tx = vec![0.0; 2 * n];
    let mut ty = vec![0.0; 2 * n];
    let mut rot = vec![0.0; 2 * n];
    for (i, p) in points.iter().enumerate() {
        tx[2 * i] = 1.0;
        ty[2 * i + 1] = 1.0;
        rot[2 * i] = -p[1];
        rot[2 * i + 1] = p[0];
    }
    [tx, ty, rot]
}

/// Check that a set of Dirichlet constraints removes all rigid-body motions of a connected body.
///
/// `constraints` are `(point (m), component)` pairs, component 0 = ux, 1 = uy (a value of zero or
/// any prescribed value: only the position matters). Returns `None` when the constraints have rank
/// 3 on the rigid-body modes (no motion is free), else `Some(description)` of the free mode(s),
/// e.g. `"translation in x"`, `"rotation about (0, 0) m"`, or all three when there is no
/// constraint.
///
/// This checks the constraint set only: a body cut into disconnected pieces (fractures through the
/// body with `kn = 0`) has rigid modes per piece and must be checked per piece.
///
/// # Panics
/// If a component is not 0 or 1.
pub fn unconstrained_rigid_modes(
    constraints: impl Iterator<Item = ([f64; 2], usize)>,
) -> Option<String> {
    let constraints: Vec<([f64; 2], usize)> = constraints.collect();
    if constraints.is_empty() {
        return Some(
            "all rigid-body motions (translation in x, translation in y, rotation): \
             no displacement constraint"
                .to_string(),
        );
    }
    // Centre and length scale so that the rotation column is well scaled.
    let n = constraints.len() as f64;
    let centre = [
        constraints.iter().map(|c| c.0[0]).sum::<f64>() / n,
        constraints.iter().map(|c| c.0[1]).sum::<f64>() / n,
    ];
    let scale = constraints
        .iter()
        .map(|c| (c.0[0] - centre[0]).hypot(c.0[1] - centre[1]))
        .fold(0.0, f64::max);
    let scale = if scale > 0.0 { scale } else { 1.0 };
    // Gram matrix G = Aᵀ A of the rows (value of the constrained component for mode
    // [tx, ty, θ·scale] with rotation about `centre`).
    let mut gram = Matrix3::<f64>::zeros();
    for &(p, component) in &constraints {
        let (dx, dy) = ((p[0] - centre[0]) / scale, (p[1] - centre[1]) / scale);
        let row = match component {
            0 => nalgebra::Vector3::new(1.0, 0.0, -dy),
            1 => nalgebra::Vector3::new(0.0, 1.0, dx),
            c => panic!("displacement component {c} is not 0 (x) or 1 (y)"),
        };
        gram += row * row.transpose();
    }
    let eigen = SymmetricEigen::new(gram);
    let tolerance = 1e-10 * gram.trace();
    let null: Vec<nalgebra::Vector3<f64>> = (0..3)
        .filter(|&k| eigen.eigenvalues[k] <= tolerance)
        .map(|k| eigen.eigenvectors.column(k).into_owned())
        .collect();
    let describe_translation = |a: f64, b: f64| -> String {
        let norm = a.hypot(b);
        let (a, b) = (a / norm, b / norm);
        if b.abs() < 1e-8 {
            "translation in x".to_string()
        } else if a.abs() < 1e-8 {
            "translation in y".to_string()
        } else {
            format!("translation along ({a:.6}, {b:.6})")
        }
    };
    // A mode (a, b, θ) in scaled units is u = (a − θ dy, b + θ dx): a rotation about the point
    // where u = 0, i.e. dx = −b/θ, dy = a/θ.
    let describe_rotation = |a: f64, b: f64, theta: f64| -> String {
        let snap = |v: f64| {
            if v.abs() < 1e-9 * (scale + centre[0].abs() + centre[1].abs()) {
                0.0
            } else {
                v
            }
        };
        let px = snap(centre[0] - b / theta * scale);
        let py = snap(centre[1] + a / theta * scale);
        format!("rotation about ({px:.6e}, {py:.6e}) m")
    };
    match null.len() {
        0 => None,
        1 => {
            let v = null[0];
            if v[2].abs() < 1e-8 {
                Some(describe_translation(v[0], v[1]))
            } else {
                Some(describe_rotation(v[0], v[1], v[2]))
            }
        }
        2 => {
            // The null plane meets θ = 0 in a translation direction t (its normal is m = v0 × v1,
            // t = m × e_θ); the rotation mode is chosen orthogonal to t.
            let m = null[0].cross(&null[1]);
            let t = m.cross(&nalgebra::Vector3::new(0.0, 0.0, 1.0));
            let mut parts = Vec::new();
            let rotation = if t.norm() < 1e-8 {
                // Null plane is θ = 0: both translations are free, rotation is fixed.
                parts.push("translation in x".to_string());
                parts.push("translation in y".to_string());
                None
            } else {
                let t = t / t.norm();
                parts.push(describe_translation(t[0], t[1]));
                // Component of the null space orthogonal to t.
                let r = if (null[0] - t * t.dot(&null[0])).norm()
                    > (null[1] - t * t.dot(&null[1])).norm()
                {
                    null[0] - t * t.dot(&null[0])
                } else {
                    null[1] - t * t.dot(&null[1])
                };
                Some(r)
            };
            if let Some(r) = rotation {
                parts.push(describe_rotation(r[0], r[1], r[2]));
            }
            Some(parts.join(" and "))
        }
        _ => Some(
            "all rigid-body motions (translation in x, translation in y, rotation)".to_string(),
        ),
    }
}

/// Per-element contributions to the displacement error norms of a P1 solution, integrated with
/// the 7-point degree-5 rule. Sum over cells (and ranks), then take square roots.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ElementErrorContributions {
    /// `∫ |u − u_h|² dΩ` (m⁴ per m of thickness: m² · m²).
    pub l2_error_squared: f64,
    /// `∫ |u|² dΩ` (m⁴).
    pub l2_exact_squared: f64,
    /// Energy-norm error `∫ (ε(u) − ε(u_h)) : C : (ε(u) − ε(u_h)) dΩ` (J per m of thickness = N).
    pub energy_error_squared: f64,
    /// `∫ ε(u) : C : ε(u) dΩ` (N).
    pub energy_exact_squared: f64,
}

impl std::ops::AddAssign for ElementErrorContributions {
    fn add_assign(&mut self, other: Self) {
        self.l2_error_squared += other.l2_error_squared;
        self.l2_exact_squared += other.l2_exact_squared;
        self.energy_error_squared += other.energy_error_squared;
        self.energy_exact_squared += other.energy_exact_squared;
    }
}

/// Error-norm contributions of one triangle `x` (m, counter-clockwise) with P1 nodal values
/// `u_h` (m, DOF order), elasticity matrix `d` (Pa), the exact displacement `exact_displacement`
/// (m) and its gradient `exact_gradient` (`g[i][j] = ∂u_i/∂x_j`). Degree-5 quadrature.
pub fn element_error_contributions(
    x: &[[f64; 2]; 3],
    u_h: &[f64; 6],
    d: &Matrix3<f64>,
    exact_displacement: impl Fn([f64; 2]) -> [f64; 2],
    exact_gradient: impl Fn([f64; 2]) -> [[f64; 2]; 2],
) -> ElementErrorContributions {
    let (area, _) = p1_gradients(x);
    let strain_h = nalgebra::Vector3::from(element_strain(x, u_h));
    let mut out = ElementErrorContributions::default();
    for &(lambda, w) in TRIANGLE_DEGREE_5.iter() {
        let p = barycentric_to_point(x, lambda);
        let u = exact_displacement(p);
        let uh = [
            lambda[0] * u_h[0] + lambda[1] * u_h[2] + lambda[2] * u_h[4],
            lambda[0] * u_h[1] + lambda[1] * u_h[3] + lambda[2] * u_h[5],
        ];
        let g = exact_gradient(p);
        let strain = nalgebra::Vector3::new(g[0][0], g[1][1], g[0][1] + g[1][0]);
        let de = strain - strain_h;
        let weight = area * w;
        out.l2_error_squared += weight * ((u[0] - uh[0]).powi(2) + (u[1] - uh[1]).powi(2));
        out.l2_exact_squared += weight * (u[0] * u[0] + u[1] * u[1]);
        out.energy_error_squared += weight * de.dot(&(d * de));
        out.energy_exact_squared += weight * strain.dot(&(d * strain));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn d_matrix_matches_textbook_form_and_lame() {
        let (e, nu) = (3.0e10, 0.25);
        let d = plane_strain_d(e, nu);
        let c = e / ((1.0 + nu) * (1.0 - 2.0 * nu));
        let textbook = Matrix3::new(
            c * (1.0 - nu),
            c * nu,
            0.0,
            c * nu,
            c * (1.0 - nu),
            0.0,
            0.0,
            0.0,
            c * (1.0 - 2.0 * nu) / 2.0,
        );
        assert!((d - textbook).norm() < 1e-12 * d.norm());
        let (lambda, mu) = lame(e, nu);
        // ν = 0.25 gives λ = μ = E / 2.5.
        assert!((lambda - e / 2.5).abs() < 1e-6 && (mu - e / 2.5).abs() < 1e-6);
        // Uniaxial strain ε_xx = 1e-3: σ_xx = (λ + 2μ) ε, σ_yy = λ ε, σ_zz (plane strain) implied.
        let s = element_stress(&d, [1e-3, 0.0, 0.0]);
        assert!((s[0] - (lambda + 2.0 * mu) * 1e-3).abs() < 1e-3);
        assert!((s[1] - lambda * 1e-3).abs() < 1e-3 && s[2] == 0.0);
        // Pure shear γ = 2e-3: σ_xy = μ γ.
        let s = element_stress(&d, [0.0, 0.0, 2e-3]);
        assert!((s[2] - mu * 2e-3).abs() < 1e-3 && s[0] == 0.0);
    }

    #[test]
    fn out_of_plane_stress_is_nu_times_the_in_plane_trace() {
        // Plane strain, ε_zz = 0: σ_zz = λ (ε_xx + ε_yy) = ν (σ_xx + σ_yy), and no shear enters.
        for (e, nu) in [(3.0e10, 0.25), (4.0e7, 0.3), (1.0e9, 0.499)] {
            let d = plane_strain_d(e, nu);
            let strain = [1.3e-3, -0.4e-3, 2.1e-3];
            let s = element_stress(&d, strain);
            let szz = out_of_plane_stress(&d, strain);
            assert!(
                (szz - nu * (s[0] + s[1])).abs() < 1e-12 * s[0].abs(),
                "{szz}"
            );
            assert_eq!(out_of_plane_stress(&d, [0.0, 0.0, 1.0]), 0.0);
        }
    }

    #[test]
    fn strain_of_linear_field_and_volumetric_strain() {
        let x = [[0.1, 0.2], [1.3, 0.1], [0.4, 0.9]];
        // u = (a + 2x − y·0.5, b + 0.3x + 4y) → ε = [2, 4, −0.5 + 0.3], div u = 6.
        let mut u = [0.0; 6];
        for a in 0..3 {
            u[2 * a] = 1.0 + 2.0 * x[a][0] - 0.5 * x[a][1];
            u[2 * a + 1] = -1.0 + 0.3 * x[a][0] + 4.0 * x[a][1];
        }
        let e = element_strain(&x, &u);
        assert!((e[0] - 2.0).abs() < 1e-13 && (e[1] - 4.0).abs() < 1e-13);
        assert!((e[2] + 0.2).abs() < 1e-13);
        assert!((volumetric_strain(&x, &u) - 6.0).abs() < 1e-13);
        // Same strain from B.
        let (_, g) = p1_gradients(&x);
        let eb = b_matrix(&g) * nalgebra::SVector::<f64, 6>::from(u);
        for k in 0..3 {
            assert!((eb[k] - e[k]).abs() < 1e-13);
        }
    }

    /// The stiffness by node blocks is `area Bᵀ D B`, for several shapes and materials.
    #[test]
    fn stiffness_entries_are_the_b_transpose_d_b_product() {
        for x in [
            [[0.1, 0.2], [1.3, 0.1], [0.4, 0.9]],
            [[0.0, 0.0], [1e-3, 0.0], [0.0, 2e-3]],
        ] {
            for (e, nu) in [(3.0e10, 0.25), (1.0e9, 0.499)] {
                let d = plane_strain_d(e, nu);
                let (area, g) = p1_gradients(&x);
                let b = b_matrix(&g);
                let want = b.transpose() * d * b * area;
                let got = stiffness_entries(area, &g, &d);
                let scale = want.amax();
                for i in 0..6 {
                    for j in 0..6 {
                        let w = want[(i, j)];
                        assert!((got[6 * i + j] - w).abs() < 1e-13 * scale, "{i} {j}");
                    }
                }
            }
        }
    }

    /// The internal forces through strain and stress are `K_e u` of the formed stiffness, for
    /// several shapes, materials and displacements; a rigid mode gives none.
    #[test]
    fn internal_force_is_the_stiffness_times_the_displacements() {
        let shapes = [
            [[0.1, 0.2], [1.3, 0.1], [0.4, 0.9]],
            [[0.0, 0.0], [1e-3, 0.0], [0.0, 2e-3]],
            [[5.0, 5.0], [5.2, 5.01], [4.9, 5.3]],
        ];
        for x in shapes {
            for (e, nu) in [(3.0e10, 0.25), (1.0e9, 0.499)] {
                let d = plane_strain_d(e, nu);
                let ke = element_stiffness(&x, &d);
                let (area, g) = p1_gradients(&x);
                let u = [1e-3, -2e-4, 3e-4, 5e-4, -7e-4, 1e-4];
                let f = element_internal_force(area, &g, &d, &u);
                let kf = ke * nalgebra::SVector::<f64, 6>::from(u);
                let scale = kf.amax();
                assert!(scale > 0.0);
                for i in 0..6 {
                    assert!(
                        (f[i] - kf[i]).abs() < 1e-13 * scale,
                        "{i}: {} {}",
                        f[i],
                        kf[i]
                    );
                }
                for mode in rigid_body_modes(&x) {
                    let m: [f64; 6] = mode.try_into().unwrap();
                    let r = element_internal_force(area, &g, &d, &m);
                    assert!(r.iter().all(|v| v.abs() < 1e-12 * e * area.sqrt()), "{r:?}");
                }
            }
        }
    }

    #[test]
    fn rigid_modes_have_zero_strain() {
        let x = [[0.1, 0.2], [1.3, 0.1], [0.4, 0.9]];
        for mode in rigid_body_modes(&x) {
            let u: [f64; 6] = mode.try_into().unwrap();
            assert!(element_strain(&x, &u).iter().all(|e| e.abs() < 1e-14));
        }
    }

    #[test]
    fn rigid_mode_descriptions() {
        assert!(unconstrained_rigid_modes(std::iter::empty()).is_some());
        let d = unconstrained_rigid_modes([([2.0, 3.0], 1)].into_iter()).unwrap();
        assert!(
            d.contains("translation in x") && d.contains("rotation about"),
            "{d}"
        );
        assert!(d.contains("2.0") && d.contains("3.0"), "{d}");
        // ux = 0 at two points on a vertical line: free translation y; rotation fixed.
        let d = unconstrained_rigid_modes([([1.0, 0.0], 0), ([1.0, 1.0], 0)].into_iter()).unwrap();
        assert_eq!(d, "translation in y");
        // ux = 0 at (1,0) and uy = 0 at (0,1): rotation about the origin is free.
        let d = unconstrained_rigid_modes([([1.0, 0.0], 0), ([0.0, 1.0], 1)].into_iter()).unwrap();
        assert_eq!(d, "rotation about (0.000000e0, 0.000000e0) m");
        // ux = 0 at (0,1) and uy = 0 at (1,0): rotation about (1, 1).
        let d = unconstrained_rigid_modes([([0.0, 1.0], 0), ([1.0, 0.0], 1)].into_iter()).unwrap();
        assert_eq!(d, "rotation about (1.000000e0, 1.000000e0) m");
    }
}
