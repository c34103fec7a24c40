//! Split-node fracture mechanics: the tractions on the two faces of every fracture cell
//! (pressure, springs, contact), residual and Jacobian.

use super::{ApertureCoupling, MatSink, System, VecSink};
use crate::physics::interface;

/// Split-node fracture mechanics (see [`crate::physics::interface`]). With it, [`System::mesh`] is the
/// split mesh ([`crate::fracture::split_mesh`]): its nodes are the node copies.
pub struct FractureMechanics {
    /// Per fracture cell: the copies of its ends on the `+` and `-` sides, `[[+0, +1], [-0, -1]]`.
    pub faces: Vec<[[u32; 2]; 2]>,
    pub geometry: Vec<crate::physics::interface::FaceGeometry>,
    pub law: Vec<crate::physics::interface::FaceLaw>,
    /// Scenes without flow: the pressure change `pf - p0` (Pa) on each fracture cell's faces.
    pub prescribed: Vec<f64>,
    /// Owning rank of each fracture cell.
    pub owner: Vec<u32>,
    /// Coupled scenes: how the fracture flow depends on the opening.
    pub coupling: Option<ApertureCoupling>,
}

impl System<'_> {
    /// Global rows of the 8 face DOFs of fracture cell `k` (-1 for prescribed components).
    pub(super) fn face_rows(&self, fm: &FractureMechanics, k: u32) -> [i32; 8] {
        let dir = &self.mech.as_ref().expect("mechanics").dirichlet;
        let f = &fm.faces[k as usize];
        let mut rows = [0i32; 8];
        for side in 0..2 {
            for e in 0..2 {
                let v = f[side][e];
                for c in 0..2 {
                    rows[4 * side + 2 * e + c] = if dir[2 * v as usize + c].is_some() {
                        -1
                    } else {
                        self.dofs.u(v, c)
                    };
                }
            }
        }
        rows
    }

    /// The 8 face displacements of fracture cell `k` in the local array `x`.
    pub(super) fn face_values(&self, fm: &FractureMechanics, k: u32, x: &[f64]) -> [f64; 8] {
        let f = &fm.faces[k as usize];
        let mut u = [0.0; 8];
        for side in 0..2 {
            for e in 0..2 {
                let s = self.layout.node_slot[f[side][e] as usize];
                u[4 * side + 2 * e] = x[s[0] as usize];
                u[4 * side + 2 * e + 1] = x[s[1] as usize];
            }
        }
        u
    }

    /// Pressure change `pf - p0` acting on the faces of fracture cell `k`.
    fn face_pressure_change(&self, fm: &FractureMechanics, k: u32, x: &[f64]) -> f64 {
        match &self.flow {
            Some(f) if f.fractures.is_some() => self.pf_value(k, x) - f.initial_pressure,
            _ => fm.prescribed.get(k as usize).copied().unwrap_or(0.0),
        }
    }

    /// Face tractions of the owned fracture cells (pressure, springs, contact).
    pub(super) fn face_residual(&self, x: &[f64], sink: &mut dyn VecSink) {
        let Some(fm) = &self.fmech else { return };
        for &k in &self.fracture_faces {
            let u = self.face_values(fm, k, x);
            let dp = self.face_pressure_change(fm, k, x);
            let r = interface::face_residual(&u, dp, &fm.geometry[k as usize], &fm.law[k as usize]);
            sink.add(&self.face_rows(fm, k), &r);
        }
    }

    /// Jacobian of [`System::face_residual`]: the spring/contact stiffness and the F block.
    pub(super) fn face_jacobian(&self, x: &[f64], sink: &mut dyn MatSink) {
        let Some(fm) = &self.fmech else { return };
        let with_pf = self.flow.as_ref().is_some_and(|f| f.fractures.is_some());
        for &k in &self.fracture_faces {
            let (g, law) = (&fm.geometry[k as usize], &fm.law[k as usize]);
            let rows = self.face_rows(fm, k);
            let u = self.face_values(fm, k, x);
            sink.add(&rows, &rows, &interface::face_stiffness(&u, g, law));
            if with_pf {
                sink.add(
                    &rows,
                    &[self.dofs.pf(k)],
                    &interface::face_pressure_column(g, law),
                );
            }
        }
    }
}
