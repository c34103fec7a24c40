//! Mechanics (P1 plane strain): the element forces, body forces, tractions and point forces of
//! the residual, and the stiffness and Biot blocks of the Jacobian. The Biot term of the
//! displacement rows is here; that of the flow rows is in `flow.rs` (residual) and here
//! (Jacobian: both blocks of one cell at once).

use super::loads::FieldLoads;
use super::{MatSink, StepInfo, System, VecSink};
use crate::physics::mechanics;
use nalgebra::Matrix3;

/// Body force density (N/m^3).
pub enum BodyForce {
    Constant([f64; 2]),
    /// A field of position and time.
    Field(Box<dyn Fn([f64; 2], f64) -> [f64; 2] + Sync>),
}

/// Mechanics data of a scene (P1 plane strain).
pub struct MechanicsData {
    /// Plane-strain elasticity matrix (Voigt, engineering shear), Pa.
    pub d: Matrix3<f64>,
    pub body_force: BodyForce,
    /// (boundary edge index, traction in Pa) for every loaded boundary edge.
    pub tractions: Vec<(usize, [f64; 2])>,
    /// Prescribed value of each constrained component, indexed `2 * node + comp` (all nodes).
    pub dirichlet: Vec<Option<f64>>,
    /// Whether that value comes from the exact solution (re-evaluated each step when it is time-dependent).
    pub dirichlet_exact: Vec<bool>,
    /// External forces on single DOFs (rigid plates): (global DOF, force N/m).
    pub point_forces: Vec<(i32, f64)>,
}

impl System<'_> {
    /// Global rows of the 6 displacement DOFs of triangle `t` (-1 for prescribed components).
    fn u_rows(&self, t: &[u32; 3]) -> [i32; 6] {
        let dir = &self.mech.as_ref().expect("mechanics").dirichlet;
        let mut rows = [0i32; 6];
        for a in 0..3 {
            for c in 0..2 {
                rows[2 * a + c] = if dir[2 * t[a] as usize + c].is_some() {
                    -1
                } else {
                    self.dofs.u(t[a], c)
                };
            }
        }
        rows
    }

    /// The 6 displacements of triangle `t` in the local array `x`.
    pub(super) fn u_values(&self, t: &[u32; 3], x: &[f64]) -> [f64; 6] {
        let mut u = [0.0; 6];
        for a in 0..3 {
            let s = self.layout.node_slot[t[a] as usize];
            u[2 * a] = x[s[0] as usize];
            u[2 * a + 1] = x[s[1] as usize];
        }
        u
    }

    /// Gradient-of-shape-function vector `area * [dN_a/dx, dN_a/dy]` (the Biot coupling row of a
    /// cell) from the cell's area and P1 gradients.
    fn biot_vector(area: f64, g: &[[f64; 2]; 3]) -> [f64; 6] {
        [
            area * g[0][0],
            area * g[0][1],
            area * g[1][0],
            area * g[1][1],
            area * g[2][0],
            area * g[2][1],
        ]
    }

    /// Mechanics terms of the residual: element internal forces minus body forces, the Biot term
    /// `-b (p - p0) area gradN` in a coupled scene, and the boundary tractions.
    pub(super) fn mechanics_residual(
        &self,
        m: &MechanicsData,
        x: &[f64],
        step: StepInfo,
        loads: &mut FieldLoads,
        sink: &mut dyn VecSink,
    ) {
        let coupled = self.coupled();
        let (b, p0) = match &self.flow {
            Some(f) => (f.biot_coefficient, f.initial_pressure),
            None => (0.0, 0.0),
        };
        let body = match &m.body_force {
            BodyForce::Field(f) => loads.body.at(step.time, &self.cells, |c| {
                mechanics::element_body_force_fn(&self.mesh.cell_coords(c), |p| f(p, step.time))
            }),
            BodyForce::Constant(_) => &[],
        };
        for (k, &c) in self.cells.iter().enumerate() {
            let t = &self.mesh.triangles[c as usize];
            // One set of P1 gradients per cell for the stress, the body force and the Biot
            // term (as in the Jacobian).
            let (area, g) = crate::geometry::p1_gradients(&self.mesh.cell_coords(c));
            let ue = self.u_values(t, x);
            let mut re = mechanics::element_internal_force(area, &g, &m.d, &ue);
            let fe = match &m.body_force {
                BodyForce::Constant(f) => mechanics::body_force_of_area(area, *f),
                BodyForce::Field(_) => body[k],
            };
            for (r, f) in re.iter_mut().zip(fe) {
                *r -= f;
            }
            if coupled {
                let dp = self.p_value(c, x) - p0;
                for (r, v) in re.iter_mut().zip(Self::biot_vector(area, &g)) {
                    *r -= b * dp * v;
                }
            }
            sink.add(&self.u_rows(t), &re);
        }
        for &(e, tr) in &self.tractions {
            let be = &self.mesh.boundary_edges[e];
            let (a, bb) = (be.nodes[0], be.nodes[1]);
            let fe = mechanics::edge_traction(
                self.mesh.points[a as usize],
                self.mesh.points[bb as usize],
                tr,
            );
            let mut rows = [0i32; 4];
            for (k, &v) in [a, bb].iter().enumerate() {
                for comp in 0..2 {
                    rows[2 * k + comp] = if m.dirichlet[2 * v as usize + comp].is_some() {
                        -1
                    } else {
                        self.dofs.u(v, comp)
                    };
                }
            }
            let neg = [-fe[0], -fe[1], -fe[2], -fe[3]];
            sink.add(&rows, &neg);
        }
    }

    /// External forces on single DOFs (rigid plates), on the owned rows.
    pub(super) fn point_force_residual(&self, m: &MechanicsData, sink: &mut dyn VecSink) {
        for &(g, fval) in &m.point_forces {
            if g >= self.range.0 as i32 && g < self.range.1 as i32 {
                sink.add(&[g], &[-fval]);
            }
        }
    }

    /// Jacobian of [`System::mechanics_residual`]: the stiffness (u-u) and, in a coupled scene, the
    /// Biot blocks u-p and p-u (the latter of the flow rows' Biot term).
    pub(super) fn mechanics_jacobian(&self, m: &MechanicsData, sink: &mut dyn MatSink) {
        let coupled = self.coupled();
        let b = self
            .flow
            .as_ref()
            .map(|f| f.biot_coefficient)
            .unwrap_or(0.0);
        for &c in &self.cells {
            let t = &self.mesh.triangles[c as usize];
            let rows = self.u_rows(t);
            let pc = [if coupled { self.dofs.p(c) } else { -1 }];
            // No displacement-row calls for a sink that keeps those rows.
            let whole = sink.wants_call(&rows);
            // The same calls without the values a sink does not read (the stiffness is
            // about a third of an evaluation's time at a million cells).
            let stiffness = whole && sink.wants_values(&rows);
            // One set of P1 gradients per cell for the stiffness and the Biot term.
            let (area, g) = if stiffness || (coupled && sink.wants_values(&pc)) {
                crate::geometry::p1_gradients(&self.mesh.cell_coords(c))
            } else {
                (0.0, [[0.0; 2]; 3])
            };
            let k = if stiffness {
                mechanics::stiffness_entries(area, &g, &m.d)
            } else {
                [0.0; 36]
            };
            if whole {
                sink.add(&rows, &rows, &k);
            }
            if coupled {
                let bv = Self::biot_vector(area, &g);
                // dR_u/dp = -b area gradN (-L^T); dR_p/du = b area gradN (L).
                if whole {
                    sink.add(&rows, &pc, &bv.map(|v| -b * v));
                }
                let sc = self.flow.as_ref().map(|f| f.row_scale).unwrap_or(1.0);
                sink.add(&pc, &rows, &bv.map(|v| sc * b * v));
            }
        }
    }
}
