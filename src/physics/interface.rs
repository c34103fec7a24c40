//! Fracture faces in the mechanics (split nodes) and the aperture they give to the flow.
//!
//! A fracture cell is one mesh edge with two node copies on each side. Its 8 displacement DOFs are
//! ordered `[+0x, +0y, +1x, +1y, -0x, -0y, -1x, -1y]` (`+`/`-`: the copies on the side the normal
//! `n` points to / comes from; `0`/`1`: the edge's two ends). At end `k` the jump is
//! `J_k = u(+k) - u(-k)`, the opening `w_k = J_k . n` and the slip `s_k = J_k . t` with the tangent
//! `t = (-n_y, n_x)` (the direction from end 0 to end 1).
//!
//! Tractions on the `+` face (formulation.md section 4): `t+ = (b_f dpf - sigma_n(w)) n - ks s t`
//! with `sigma_n(w) = kn w + kc min(0, w0 + w)` — `kc` is the penalty stiffness of the optional
//! normal contact (faces that would interpenetrate, `w0 + w < 0`, are pushed apart with stiffness
//! `kc`). The `-` face feels `-t+`.
//!
//! Integration *(choice)*: the pressure load `b_f dpf` is constant along the edge, so its nodal
//! loads are exactly `L/2` at each end. The springs (kn, ks) and the contact penalty are integrated
//! with the two-point Lobatto (trapezoidal) rule: each end carries `L/2` of its own jump, without
//! the `L/6` off-diagonal coupling of the consistent rule. This "lumped" interface integration is
//! the standard remedy for the spurious traction oscillations of stiff interface elements
//! (Schellekens & de Borst 1993) and makes the contact condition nodal.

/// Geometry of one fracture cell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaceGeometry {
    /// Unit normal from the `-` side to the `+` side.
    pub normal: [f64; 2],
    /// Edge length L (m).
    pub length: f64,
}

impl FaceGeometry {
    /// Unit tangent `t = (-n_y, n_x)`.
    pub fn tangent(&self) -> [f64; 2] {
        [-self.normal[1], self.normal[0]]
    }
}

/// Constitutive data of one fracture cell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaceLaw {
    /// Normal stiffness kn (Pa/m).
    pub kn: f64,
    /// Shear stiffness ks (Pa/m).
    pub ks: f64,
    /// Fracture Biot coefficient b_f.
    pub biot: f64,
    /// Initial aperture w0 (m): contact when `w0 + w < 0`.
    pub aperture: f64,
    /// Contact penalty stiffness kc (Pa/m); 0 = no contact model.
    pub contact: f64,
}

/// Openings `w_k` and slips `s_k` at the two ends.
pub fn end_jumps(u: &[f64; 8], g: &FaceGeometry) -> ([f64; 2], [f64; 2]) {
    let n = g.normal;
    let t = g.tangent();
    let mut w = [0.0; 2];
    let mut s = [0.0; 2];
    for k in 0..2 {
        let j = [u[2 * k] - u[4 + 2 * k], u[2 * k + 1] - u[4 + 2 * k + 1]];
        w[k] = j[0] * n[0] + j[1] * n[1];
        s[k] = j[0] * t[0] + j[1] * t[1];
    }
    (w, s)
}

/// Mean opening over the cell, `(w_0 + w_1) / 2` (exact mean of the linear jump).
pub fn mean_opening(u: &[f64; 8], g: &FaceGeometry) -> f64 {
    let (w, _) = end_jumps(u, g);
    0.5 * (w[0] + w[1])
}

/// Gradient of [`mean_opening`] with respect to the 8 DOFs (constant).
pub fn mean_opening_gradient(g: &FaceGeometry) -> [f64; 8] {
    let n = g.normal;
    let h = 0.5;
    [
        h * n[0],
        h * n[1],
        h * n[0],
        h * n[1],
        -h * n[0],
        -h * n[1],
        -h * n[0],
        -h * n[1],
    ]
}

/// Normal spring and contact traction magnitude `sigma_n(w)` (Pa) and its derivative.
fn normal_traction(w: f64, law: &FaceLaw) -> (f64, f64) {
    let mut s = law.kn * w;
    let mut ds = law.kn;
    if law.contact > 0.0 && law.aperture + w < 0.0 {
        s += law.contact * (law.aperture + w);
        ds += law.contact;
    }
    (s, ds)
}

/// Residual contribution of the face to its 8 DOFs (internal minus external force, as the element
/// residual): `R(+k) = L/2 [ (sigma_n(w_k) - b_f dpf) n + ks s_k t ]`, `R(-k) = -R(+k)`.
pub fn face_residual(u: &[f64; 8], dpf: f64, g: &FaceGeometry, law: &FaceLaw) -> [f64; 8] {
    let (w, s) = end_jumps(u, g);
    let n = g.normal;
    let t = g.tangent();
    let h = 0.5 * g.length;
    let mut r = [0.0; 8];
    for k in 0..2 {
        let (sn, _) = normal_traction(w[k], law);
        let a = sn - law.biot * dpf;
        let b = law.ks * s[k];
        for c in 0..2 {
            let v = h * (a * n[c] + b * t[c]);
            r[2 * k + c] = v;
            r[4 + 2 * k + c] = -v;
        }
    }
    r
}

/// Jacobian of [`face_residual`] with respect to the 8 DOFs (row-major 8x8). It depends on `u` only
/// through the contact state.
pub fn face_stiffness(u: &[f64; 8], g: &FaceGeometry, law: &FaceLaw) -> [f64; 64] {
    let (w, _) = end_jumps(u, g);
    let n = g.normal;
    let t = g.tangent();
    let h = 0.5 * g.length;
    let mut m = [0.0; 64];
    for (k, &wk) in w.iter().enumerate() {
        let (_, dsn) = normal_traction(wk, law);
        // 2x2 block S = h (dsn n n^T + ks t t^T) between + and - copies of end k.
        let mut s = [[0.0; 2]; 2];
        for (i, row) in s.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = h * (dsn * n[i] * n[j] + law.ks * t[i] * t[j]);
            }
        }
        let (pk, mk) = (2 * k, 4 + 2 * k);
        for i in 0..2 {
            for j in 0..2 {
                m[8 * (pk + i) + pk + j] += s[i][j];
                m[8 * (pk + i) + mk + j] -= s[i][j];
                m[8 * (mk + i) + pk + j] -= s[i][j];
                m[8 * (mk + i) + mk + j] += s[i][j];
            }
        }
    }
    m
}

/// Derivative of [`face_residual`] with respect to the fracture pressure: `-b_f L/2 n` on the `+`
/// copies, `+b_f L/2 n` on the `-` copies (the F block).
pub fn face_pressure_column(g: &FaceGeometry, law: &FaceLaw) -> [f64; 8] {
    let n = g.normal;
    let h = 0.5 * g.length * law.biot;
    [
        -h * n[0],
        -h * n[1],
        -h * n[0],
        -h * n[1],
        h * n[0],
        h * n[1],
        h * n[0],
        h * n[1],
    ]
}

/// Smallest hydraulic aperture the cubic law uses, as a fraction of the initial aperture w0
/// *(choice)*: a fracture closed by compression (or by the contact penalty) keeps
/// `0.01 w0`, so that its transmissibility stays positive.
pub const MIN_APERTURE_FRACTION: f64 = 0.01;

/// Hydraulic aperture `max(w0 + opening, 0.01 w0)` and its derivative with respect to the opening.
pub fn hydraulic_aperture(w0: f64, opening: f64) -> (f64, f64) {
    let w = w0 + opening;
    let floor = MIN_APERTURE_FRACTION * w0;
    if w > floor {
        (w, 1.0)
    } else {
        (floor, 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geom(theta: f64, l: f64) -> FaceGeometry {
        FaceGeometry {
            normal: [theta.cos(), theta.sin()],
            length: l,
        }
    }

    #[test]
    fn rigid_translation_gives_no_force_and_opening_is_normal_jump() {
        let g = geom(0.3, 0.7);
        let law = FaceLaw {
            kn: 3e9,
            ks: 1e9,
            biot: 1.0,
            aperture: 1e-4,
            contact: 1e12,
        };
        let u = [1.0, 2.0, 1.0, 2.0, 1.0, 2.0, 1.0, 2.0];
        assert!(face_residual(&u, 0.0, &g, &law)
            .iter()
            .all(|v| v.abs() < 1e-3));
        // Pure opening d along n at both ends.
        let d = 2e-3;
        let n = g.normal;
        let u = [d * n[0], d * n[1], d * n[0], d * n[1], 0.0, 0.0, 0.0, 0.0];
        let (w, s) = end_jumps(&u, &g);
        assert!((w[0] - d).abs() < 1e-15 && (w[1] - d).abs() < 1e-15);
        assert!(s[0].abs() < 1e-15 && s[1].abs() < 1e-15);
        // Force on the + copies: kn d L/2 along n each, total kn d L = spring force.
        let r = face_residual(&u, 0.0, &g, &law);
        let fx = r[0] + r[2];
        assert!((fx - law.kn * d * g.length * n[0]).abs() < 1e-6 * law.kn * d);
        // Pressure alone: total force on the + face is -b_f p L n in residual form.
        let r = face_residual(&[0.0; 8], 5e6, &g, &law);
        let fy = r[1] + r[3];
        assert!((fy + 5e6 * g.length * n[1]).abs() < 1e-6 * 5e6);
        assert!((r[1] + r[5]).abs() < 1e-9);
    }

    #[test]
    fn stiffness_and_pressure_column_match_finite_differences() {
        let g = geom(-1.1, 0.4);
        for contact in [0.0, 1e11] {
            let law = FaceLaw {
                kn: 2e9,
                ks: 7e8,
                biot: 0.8,
                aperture: 1e-4,
                contact,
            };
            // A state with end 0 open and end 1 interpenetrating beyond w0.
            let n = g.normal;
            let u = [
                3e-4 * n[0],
                3e-4 * n[1] + 1e-5,
                -4e-4 * n[0],
                -4e-4 * n[1],
                0.0,
                1e-6,
                2e-6,
                0.0,
            ];
            let k = face_stiffness(&u, &g, &law);
            let h = 1e-9;
            for j in 0..8 {
                let mut up = u;
                up[j] += h;
                let mut um = u;
                um[j] -= h;
                let rp = face_residual(&up, 1e6, &g, &law);
                let rm = face_residual(&um, 1e6, &g, &law);
                for i in 0..8 {
                    let fd = (rp[i] - rm[i]) / (2.0 * h);
                    let scale = 2e11 * g.length;
                    assert!(
                        (fd - k[8 * i + j]).abs() < 1e-6 * scale,
                        "({i},{j}) fd {fd} vs {}",
                        k[8 * i + j]
                    );
                }
            }
            let col = face_pressure_column(&g, &law);
            let r0 = face_residual(&u, 1e6, &g, &law);
            let r1 = face_residual(&u, 1e6 + 10.0, &g, &law);
            for i in 0..8 {
                assert!(((r1[i] - r0[i]) / 10.0 - col[i]).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn mean_opening_gradient_is_exact_and_aperture_floor_holds() {
        let g = geom(2.0, 1.0);
        let u = [0.1, 0.2, -0.3, 0.4, 0.05, -0.1, 0.2, 0.3];
        let gr = mean_opening_gradient(&g);
        let lin: f64 = gr.iter().zip(&u).map(|(a, b)| a * b).sum();
        assert!((lin - mean_opening(&u, &g)).abs() < 1e-15);
        assert_eq!(hydraulic_aperture(1e-4, 1e-4), (2e-4, 1.0));
        let (w, d) = hydraulic_aperture(1e-4, -2e-4);
        assert!((w - 1e-6).abs() < 1e-20 && d == 0.0);
    }
}
