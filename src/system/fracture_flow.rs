//! Fracture flow (discrete fracture model): storage of the fracture cells, matrix-fracture and
//! fracture-fracture fluxes, fracture wells and prescribed fracture ends, residual and Jacobian.
//! Their dependence on the opening is in [`super::aperture`].

use super::{dom, DomainError, FlowData, MatSink, StepInfo, System, VecSink, WellKind};

/// Fracture cells of the flow problem (discrete fracture model).
pub struct FractureFlow {
    pub dfm: crate::physics::flow::dfm::Dfm,
    /// Storage coefficient of each fracture cell (m^2/Pa): w L c_f with fracture storage, else 0.
    pub storage: Vec<f64>,
    /// Prescribed-pressure fracture ends: (fracture cell, alpha (m^2), boundary pressure (Pa), end point).
    pub boundary: Vec<(u32, f64, f64, [f64; 2])>,
    /// Wells in fracture cells: (fracture cell, control). `WellKind::Pressure` carries the fracture
    /// well index of `physics::flow::wells::fracture_well_index` (m^2).
    pub wells: Vec<(u32, WellKind)>,
    /// The case names of `wells` (same order), for output.
    pub well_names: Vec<String>,
    /// Owning rank of each fracture cell.
    pub owner: Vec<u32>,
}

impl System<'_> {
    /// The `a` end of a DFM connection: its pressure at `x`, its centre and its global DOF (a
    /// matrix cell or a fracture cell).
    pub(super) fn connection_end_a(
        &self,
        f: &FlowData,
        fr: &FractureFlow,
        c: &crate::physics::flow::dfm::DfmConnection,
        x: &[f64],
    ) -> (f64, [f64; 2], i32) {
        use crate::physics::flow::dfm::ConnKind;
        match c.kind {
            ConnKind::MatrixFracture => (
                self.p_value(c.a, x),
                f.tpfa.cell_centres[c.a as usize],
                self.dofs.p(c.a),
            ),
            ConnKind::FractureFracture => (
                self.pf_value(c.a, x),
                fr.dfm.fracture_centres[c.a as usize],
                self.dofs.pf(c.a),
            ),
        }
    }

    #[inline]
    pub(super) fn pf_value(&self, f: u32, x: &[f64]) -> f64 {
        x[self.layout.frac_slot[f as usize] as usize]
    }

    /// Fracture terms of the mass balance: storage (or, at the undrained step without storage,
    /// `pf - pf^n`), matrix-fracture and fracture-fracture fluxes, prescribed fracture ends.
    pub(super) fn fracture_flow_residual(
        &self,
        x: &[f64],
        x_old: &[f64],
        step: StepInfo,
        sink: &mut dyn VecSink,
    ) -> Result<(), DomainError> {
        let Some(f) = &self.flow else { return Ok(()) };
        let Some(fr) = &f.fractures else {
            return Ok(());
        };
        let (dt, sc) = (step.dt, f.row_scale);
        for &k in &self.fracture_cells {
            let (p, po) = (self.pf_value(k, x), self.pf_value(k, x_old));
            let r = if dt == 0.0 && fr.storage[k as usize] == 0.0 {
                p - po
            } else {
                fr.storage[k as usize] * (p - po)
            };
            // The volume change joins the storage; at the undrained step a fracture without storage
            // keeps its pressure (pf = pf^n) and its opening is free.
            let r = if dt == 0.0 && fr.storage[k as usize] == 0.0 {
                r
            } else {
                r + self.volume_change(k, x, x_old).0
            };
            sink.add(&[self.dofs.pf(k)], &[sc * r]);
        }
        if dt > 0.0 {
            for &k in &self.fracture_connections {
                let c = &fr.dfm.connections[k as usize];
                let (pa, xa, ga) = self.connection_end_a(f, fr, c, x);
                let (pb, xb, gb) = (
                    self.pf_value(c.b, x),
                    fr.dfm.fracture_centres[c.b as usize],
                    self.dofs.pf(c.b),
                );
                let (flux, _, _) = crate::physics::flow::face_flux(
                    self.conn_transmissibility(k, x).0,
                    f.mobility,
                    pa,
                    pb,
                    f.fluid_density,
                    f.gravity,
                    xa,
                    xb,
                )
                .map_err(dom)?;
                sink.add(&[ga, gb], &[sc * dt * flux, -sc * dt * flux]);
            }
            for &(fc, kind) in &fr.wells {
                let g = self.dofs.pf(fc);
                if g >= self.range.0 as i32 && g < self.range.1 as i32 {
                    let r = kind
                        .outflow(f.mobility, self.pf_value(fc, x))
                        .map_err(dom)?;
                    sink.add(&[g], &[sc * dt * r]);
                }
            }
            for &k in &self.fracture_boundary {
                let (fc, alpha, pb, xe) = fr.boundary[k as usize];
                let (flux, _) = crate::physics::flow::boundary_pressure_flux(
                    self.boundary_alpha(fc, alpha, x).0,
                    f.mobility,
                    self.pf_value(fc, x),
                    pb,
                    f.fluid_density,
                    f.gravity,
                    fr.dfm.fracture_centres[fc as usize],
                    xe,
                )
                .map_err(dom)?;
                sink.add(&[self.dofs.pf(fc)], &[sc * dt * flux]);
            }
        }
        Ok(())
    }

    /// Jacobian of [`System::fracture_flow_residual`]. Connection entries are inserted even when zero
    /// (undrained step) so that the assembled pattern never changes.
    pub(super) fn fracture_flow_jacobian(&self, x: &[f64], step: StepInfo, sink: &mut dyn MatSink) {
        use crate::physics::flow::dfm::ConnKind;
        let Some(f) = &self.flow else { return };
        let Some(fr) = &f.fractures else { return };
        let (dt, sc) = (step.dt, f.row_scale);
        for &k in &self.fracture_cells {
            let d = if dt == 0.0 && fr.storage[k as usize] == 0.0 {
                1.0
            } else {
                fr.storage[k as usize]
            };
            let g = self.dofs.pf(k);
            sink.add(&[g], &[g], &[sc * d]);
        }
        for &k in &self.fracture_connections {
            let c = &fr.dfm.connections[k as usize];
            let ga = match c.kind {
                ConnKind::MatrixFracture => self.dofs.p(c.a),
                ConnKind::FractureFracture => self.dofs.pf(c.a),
            };
            let idx = [ga, self.dofs.pf(c.b)];
            let t = sc * dt * f.mobility * self.conn_transmissibility(k, x).0;
            sink.add(&idx, &idx, &[t, -t, -t, t]);
        }
        for &k in &self.fracture_boundary {
            let (fc, alpha, _, _) = fr.boundary[k as usize];
            let g = self.dofs.pf(fc);
            let alpha = self.boundary_alpha(fc, alpha, x).0;
            sink.add(&[g], &[g], &[sc * dt * f.mobility * alpha]);
        }
        for &(fc, kind) in &fr.wells {
            let g = self.dofs.pf(fc);
            if let (WellKind::Pressure { index, .. }, true) =
                (kind, g >= self.range.0 as i32 && g < self.range.1 as i32)
            {
                sink.add(&[g], &[g], &[sc * dt * f.mobility * index]);
            }
        }
    }
}
