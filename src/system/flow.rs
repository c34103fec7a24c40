//! Matrix flow (cell-centred TPFA): accumulation (storage and Biot change), face fluxes,
//! boundary fluxes, wells, sources and stabilization, residual and Jacobian.

use super::loads::FieldLoads;
use super::{dom, DomainError, FractureFlow, MatSink, StepInfo, System, VecSink};
use crate::physics::mechanics;

/// A time-dependent scalar field of position (for sources and boundary values).
pub type ScalarField = Box<dyn Fn([f64; 2], f64) -> f64 + Sync>;

/// A well in a cell.
#[derive(Clone, Copy, Debug)]
pub enum WellKind {
    /// Injection rate (m^2/s, + = injection).
    Rate(f64),
    /// Bottom-hole pressure (Pa) with a well index WI (m^2, Peaceman).
    Pressure { pressure: f64, index: f64 },
}

impl WellKind {
    /// The well's outflow term (m^2/s, the negative of its injection rate) at the pressure `p` of
    /// its cell, mobility `mobility`: `-Q` for a rate, `WI mobility (p - p_bh)` for a bottom-hole
    /// pressure.
    pub fn outflow(self, mobility: f64, p: f64) -> Result<f64, crate::physics::flow::FlowError> {
        match self {
            WellKind::Rate(q) => crate::physics::flow::rate_well_flux(q),
            WellKind::Pressure { pressure, index } => {
                crate::physics::flow::bhp_well_flux(index, mobility, p, pressure).map(|r| r.0)
            }
        }
    }
}

#[derive(Clone, Copy, Debug)]
pub struct WellData {
    pub cell: u32,
    pub kind: WellKind,
}

/// Flow data of a scene (cell-centred TPFA).
pub struct FlowData {
    pub tpfa: crate::physics::flow::Tpfa,
    /// 1/mu (1/(Pa s)).
    pub mobility: f64,
    /// 1/M (1/Pa).
    pub inv_biot_modulus: f64,
    /// Biot coefficient b (used only with mechanics).
    pub biot_coefficient: f64,
    /// rho_f (kg/m^3) and gravity (m/s^2) acting on the fluid (zero gravity when off).
    pub fluid_density: f64,
    pub gravity: [f64; 2],
    /// Reference (initial) pressure p0 (Pa): stresses see p - p0.
    pub initial_pressure: f64,
    /// Per boundary face (order of mesh.boundary_edges): prescribed pressure (Pa).
    pub bc_pressure: Vec<Option<f64>>,
    /// Per boundary face: prescribed inflow velocity (m/s, + = into the domain).
    pub bc_flux: Vec<Option<f64>>,
    /// Time-dependent prescribed pressure (Pa) for the faces flagged in `bc_pressure_exact`.
    pub bc_pressure_field: Option<ScalarField>,
    pub bc_pressure_exact: Vec<bool>,
    /// Distributed fluid source (1/s: volume per volume per time, + = injection).
    pub source: Option<ScalarField>,
    /// Fracture cells (their pressures are DOFs after the matrix pressures of each rank).
    pub fractures: Option<FractureFlow>,
    pub wells: Vec<WellData>,
    /// Row scaling of the mass balance (Pa): the flow residual and its Jacobian rows are multiplied by
    /// it so that they are of the size of the momentum rows; (lambda + 2 mu)/b when coupled, else 1.
    pub row_scale: f64,
    /// Per interior face: stabilization coefficient S (m^2/Pa) of the P1-P0 term
    /// `S [(p_i - p_j) - (p_i^n - p_j^n)]` (Rodrigo, Gaspar, Hu, Zikatanov 2016); zeros when off.
    pub stabilization: Vec<f64>,
}

impl System<'_> {
    /// (area, mean of `src` at `time`) of cell `c`.
    fn source_integral(&self, src: &ScalarField, c: u32, time: f64) -> (f64, f64) {
        let xc = self.mesh.cell_coords(c);
        let (area, _) = crate::geometry::p1_gradients(&xc);
        let q: f64 = crate::physics::quadrature::triangle_rule(5)
            .iter()
            .map(|&(l, w)| {
                w * src(
                    crate::physics::quadrature::barycentric_to_point(&xc, l),
                    time,
                )
            })
            .sum();
        (area, q)
    }

    #[inline]
    pub(super) fn p_value(&self, c: u32, x: &[f64]) -> f64 {
        x[self.layout.cell_slot[c as usize] as usize]
    }

    /// Flow terms of the residual (mass balance of the matrix cells, scaled by `f.row_scale`).
    pub(super) fn flow_residual(
        &self,
        f: &FlowData,
        x: &[f64],
        x_old: &[f64],
        step: StepInfo,
        loads: &mut FieldLoads,
        sink: &mut dyn VecSink,
    ) -> Result<(), DomainError> {
        let coupled = self.coupled();
        let dt = step.dt;
        let sc = f.row_scale;
        for &c in &self.cells {
            let vol = f.tpfa.cell_volumes[c as usize];
            let (p, po) = (self.p_value(c, x), self.p_value(c, x_old));
            let (ev, evo, b) = if coupled {
                // One set of P1 gradients for the strain now and at the step's start.
                let t = &self.mesh.triangles[c as usize];
                let (_, g) = crate::geometry::p1_gradients(&self.mesh.cell_coords(c));
                let ev = |u: &[f64]| {
                    let e = mechanics::strain_of_gradients(&g, &self.u_values(t, u));
                    e[0] + e[1]
                };
                (ev(x), ev(x_old), f.biot_coefficient)
            } else {
                (0.0, 0.0, 0.0)
            };
            // Storage and Biot change as two terms (the mass balance scale sees both).
            let ([rs, rb], _, _) = crate::physics::flow::accumulation_parts(
                vol,
                f.inv_biot_modulus,
                p,
                po,
                b,
                ev,
                evo,
            )
            .map_err(dom)?;
            let row = self.dofs.p(c);
            sink.add(&[row, row], &[sc * rs, sc * rb]);
        }
        if dt > 0.0 {
            for &k in &self.faces {
                let face = &f.tpfa.faces[k as usize];
                let [i, j] = face.cells;
                let (flux, _, _) = crate::physics::flow::face_flux(
                    face.transmissibility,
                    f.mobility,
                    self.p_value(i, x),
                    self.p_value(j, x),
                    f.fluid_density,
                    f.gravity,
                    f.tpfa.cell_centres[i as usize],
                    f.tpfa.cell_centres[j as usize],
                )
                .map_err(dom)?;
                sink.add(
                    &[self.dofs.p(i), self.dofs.p(j)],
                    &[sc * dt * flux, -sc * dt * flux],
                );
            }
            for &k in &self.boundary_faces {
                let bf = &f.tpfa.boundary_faces[k as usize];
                let c = bf.cell;
                let pb = match (&f.bc_pressure_field, f.bc_pressure_exact.get(k as usize)) {
                    (Some(field), Some(true)) => {
                        Some(f.initial_pressure + field(bf.midpoint, step.time))
                    }
                    _ => f.bc_pressure[k as usize],
                };
                let r = if let Some(pb) = pb {
                    crate::physics::flow::boundary_pressure_flux(
                        bf.half_transmissibility,
                        f.mobility,
                        self.p_value(c, x),
                        pb,
                        f.fluid_density,
                        f.gravity,
                        f.tpfa.cell_centres[c as usize],
                        bf.midpoint,
                    )
                    .map_err(dom)?
                    .0
                } else if let Some(v) = f.bc_flux[k as usize] {
                    crate::physics::flow::prescribed_boundary_flux(bf.length, v).map_err(dom)?
                } else {
                    continue;
                };
                sink.add(&[self.dofs.p(c)], &[sc * dt * r]);
            }
            for w in &f.wells {
                let r = w
                    .kind
                    .outflow(f.mobility, self.p_value(w.cell, x))
                    .map_err(dom)?;
                sink.add(&[self.dofs.p(w.cell)], &[sc * dt * r]);
            }
        }
        if let (Some(src), true) = (&f.source, dt > 0.0) {
            let source = loads.source.at(step.time, &self.cells, |c| {
                self.source_integral(src, c, step.time)
            });
            for (&c, &(area, q)) in self.cells.iter().zip(source) {
                sink.add(&[self.dofs.p(c)], &[-sc * dt * area * q]);
            }
        }
        // Stabilization acts on the pressure increment, so it vanishes at steady state.
        for &k in &self.faces {
            let s = f.stabilization[k as usize];
            if s == 0.0 {
                continue;
            }
            let [i, j] = f.tpfa.faces[k as usize].cells;
            let d = (self.p_value(i, x) - self.p_value(j, x))
                - (self.p_value(i, x_old) - self.p_value(j, x_old));
            sink.add(
                &[self.dofs.p(i), self.dofs.p(j)],
                &[sc * s * d, -sc * s * d],
            );
        }
        Ok(())
    }

    /// Jacobian of [`System::flow_residual`] in the pressures (the p-u Biot block is in
    /// [`System::mechanics_jacobian`]).
    pub(super) fn flow_jacobian(&self, f: &FlowData, step: StepInfo, sink: &mut dyn MatSink) {
        let dt = step.dt;
        let sc = f.row_scale;
        for &c in &self.cells {
            let vol = f.tpfa.cell_volumes[c as usize];
            sink.add(
                &[self.dofs.p(c)],
                &[self.dofs.p(c)],
                &[sc * vol * f.inv_biot_modulus],
            );
        }
        for &k in &self.faces {
            let face = &f.tpfa.faces[k as usize];
            let [i, j] = face.cells;
            // Inserted even when zero (undrained step without stabilization): AIJ assembly would
            // squeeze out never-set preallocated entries and a later step would need a malloc.
            let tt = sc * (dt * f.mobility * face.transmissibility + f.stabilization[k as usize]);
            let idx = [self.dofs.p(i), self.dofs.p(j)];
            sink.add(&idx, &idx, &[tt, -tt, -tt, tt]);
        }
        // Also at dt = 0 (zeros then): the sequence of sink calls must not depend on the step,
        // so that a recorded COO pattern stays valid (`solver::coo`).
        for &k in &self.boundary_faces {
            if f.bc_pressure[k as usize].is_some() {
                let bf = &f.tpfa.boundary_faces[k as usize];
                let g = self.dofs.p(bf.cell);
                sink.add(
                    &[g],
                    &[g],
                    &[sc * dt * f.mobility * bf.half_transmissibility],
                );
            }
        }
        for w in &f.wells {
            if let WellKind::Pressure { index, .. } = w.kind {
                let g = self.dofs.p(w.cell);
                sink.add(&[g], &[g], &[sc * dt * f.mobility * index]);
            }
        }
    }
}
