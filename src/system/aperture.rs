//! Coupling of the fracture flow to the opening: the hydraulic aperture, the aperture-dependent
//! transmissibilities (cubic law) and the volume change `L (w - w^n)` that
//! [`super::fracture_flow`] adds to its residual, and their u columns of the Jacobian
//! ([`System::aperture_jacobian`]).

use super::{FractureMechanics, MatSink, StepInfo, System};
use crate::physics::interface;

/// Dependence of the fracture flow on the opening (coupled scenes with fractures).
pub struct ApertureCoupling {
    /// Per fracture cell: the cubic law `kf = w^2/12` is evaluated at the current hydraulic aperture
    /// ([`crate::physics::interface::hydraulic_aperture`]).
    pub cubic: Vec<bool>,
    /// Per fracture cell: the mass balance has the volume change `L (w - w^n)`.
    pub volume_change: Vec<bool>,
    /// Per fracture cell: the fixed permeability (m^2) of the cells without the cubic law.
    pub permeability: Vec<f64>,
    /// Per DFM connection: its law when it involves a cubic-law cell, else `None` (constant).
    pub connections: Vec<Option<ConnLaw>>,
}

/// Aperture-dependent transmissibility of one DFM connection.
#[derive(Clone, Debug)]
pub enum ConnLaw {
    /// Matrix-fracture: `T = 1 / (1/alpha_m + 1/alpha_f)`, with `alpha_f = 2 L kf / w` of the fracture
    /// cell and the matrix half-transmissibility stored as `1/alpha_m`.
    MatrixFracture { inv_alpha_matrix: f64 },
    /// Fracture-fracture by star-delta at a node shared by the fracture cells `group`:
    /// `T_ab = alpha_a alpha_b / sum_k alpha_k` with `alpha_k = 2 w_k kf_k / L_k`.
    FractureFracture { group: Vec<u32> },
}

impl System<'_> {
    /// Hydraulic aperture of fracture cell `k` at `x` and its derivative with respect to the mean
    /// opening: the current one for cubic-law cells of a coupled scene, else `(w0, 0)`.
    pub fn aperture(&self, k: u32, x: &[f64]) -> (f64, f64) {
        match &self.fmech {
            Some(fm) if fm.coupling.as_ref().is_some_and(|c| c.cubic[k as usize]) => {
                let u = self.face_values(fm, k, x);
                let w0 = fm.law[k as usize].aperture;
                interface::hydraulic_aperture(
                    w0,
                    interface::mean_opening(&u, &fm.geometry[k as usize]),
                )
            }
            Some(fm) => (fm.law[k as usize].aperture, 0.0),
            None => (0.0, 0.0),
        }
    }

    /// Half-transmissibilities of fracture cell `k` at hydraulic aperture `w`, with their
    /// derivatives in `w`: across (`2 L kf / w`, toward a matrix cell) and along (`2 w kf / L`).
    fn fracture_alphas(&self, fm: &FractureMechanics, k: u32, w: f64) -> [(f64, f64); 2] {
        let c = fm.coupling.as_ref().expect("aperture coupling");
        let l = fm.geometry[k as usize].length;
        if c.cubic[k as usize] {
            // kf = w^2/12: across 2 L (w^2/12) / w = L w / 6; along 2 w (w^2/12) / L = w^3 / (6 L).
            [
                (l * w / 6.0, l / 6.0),
                (w * w * w / (6.0 * l), w * w / (2.0 * l)),
            ]
        } else {
            let (w0, kf) = (fm.law[k as usize].aperture, c.permeability[k as usize]);
            [(2.0 * l * kf / w0, 0.0), (2.0 * w0 * kf / l, 0.0)]
        }
    }

    /// Transmissibility of DFM connection `k` with the apertures `ap(cell) = (w, dw/dopening)`,
    /// and its derivatives with respect to the mean openings of the fracture cells it depends on.
    pub fn connection_transmissibility(
        &self,
        k: u32,
        ap: &dyn Fn(u32) -> (f64, f64),
    ) -> (f64, Vec<(u32, f64)>) {
        let fr = self
            .flow
            .as_ref()
            .and_then(|f| f.fractures.as_ref())
            .expect("fractures");
        let c = &fr.dfm.connections[k as usize];
        let law = self
            .fmech
            .as_ref()
            .and_then(|fm| fm.coupling.as_ref().map(|cp| (fm, cp)))
            .and_then(|(fm, cp)| cp.connections[k as usize].as_ref().map(|l| (fm, l)));
        let Some((fm, law)) = law else {
            return (c.transmissibility, Vec::new());
        };
        match law {
            ConnLaw::MatrixFracture { inv_alpha_matrix } => {
                let (w, dw) = ap(c.b);
                let (a, da) = self.fracture_alphas(fm, c.b, w)[0];
                let t = 1.0 / (inv_alpha_matrix + 1.0 / a);
                (t, vec![(c.b, t * t / (a * a) * da * dw)])
            }
            ConnLaw::FractureFracture { group } => {
                let al: Vec<(f64, f64)> = group
                    .iter()
                    .map(|&g| {
                        let (w, dw) = ap(g);
                        let (a, da) = self.fracture_alphas(fm, g, w)[1];
                        (a, da * dw)
                    })
                    .collect();
                let sum: f64 = al.iter().map(|a| a.0).sum();
                let pos = |cell: u32| group.iter().position(|&g| g == cell).expect("in group");
                let (aa, ab) = (al[pos(c.a)].0, al[pos(c.b)].0);
                let t = aa * ab / sum;
                let d = group
                    .iter()
                    .zip(&al)
                    .map(|(&g, &(_, da))| {
                        let mut dt = -t / sum;
                        if g == c.a {
                            dt += ab / sum;
                        }
                        if g == c.b {
                            dt += aa / sum;
                        }
                        (g, dt * da)
                    })
                    .collect();
                (t, d)
            }
        }
    }

    /// [`System::connection_transmissibility`] at the state `x`.
    pub(super) fn conn_transmissibility(&self, k: u32, x: &[f64]) -> (f64, Vec<(u32, f64)>) {
        self.connection_transmissibility(k, &|c| self.aperture(c, x))
    }

    /// Half-transmissibility of a prescribed-pressure fracture end of cell `fc` (given `alpha0` at
    /// w0) at `x`, and its derivative with respect to the cell's mean opening.
    pub(super) fn boundary_alpha(&self, fc: u32, alpha0: f64, x: &[f64]) -> (f64, f64) {
        match &self.fmech {
            Some(fm) if fm.coupling.as_ref().is_some_and(|c| c.cubic[fc as usize]) => {
                let (w, dw) = self.aperture(fc, x);
                let (a, da) = self.fracture_alphas(fm, fc, w)[1];
                (a, da * dw)
            }
            _ => (alpha0, 0.0),
        }
    }

    /// Volume change `L (w - w^n)` of fracture cell `k` (0 without it) and `L`.
    pub(super) fn volume_change(&self, k: u32, x: &[f64], x_old: &[f64]) -> (f64, f64) {
        match &self.fmech {
            Some(fm)
                if fm
                    .coupling
                    .as_ref()
                    .is_some_and(|c| c.volume_change[k as usize]) =>
            {
                let g = &fm.geometry[k as usize];
                let dw = interface::mean_opening(&self.face_values(fm, k, x), g)
                    - interface::mean_opening(&self.face_values(fm, k, x_old), g);
                (g.length * dw, g.length)
            }
            _ => (0.0, 0.0),
        }
    }

    /// The u columns of the fracture mass balance: volume change and aperture-dependent
    /// transmissibilities (`L_f` and the derivative of `T(w)`).
    pub(super) fn aperture_jacobian(&self, x: &[f64], step: StepInfo, sink: &mut dyn MatSink) {
        let (Some(fm), Some(f)) = (&self.fmech, &self.flow) else {
            return;
        };
        let (Some(cp), Some(fr)) = (&fm.coupling, &f.fractures) else {
            return;
        };
        let sc = f.row_scale;
        let grad_cols = |g: u32, scale: f64| {
            let gr = interface::mean_opening_gradient(&fm.geometry[g as usize]);
            (self.face_rows(fm, g), gr.map(|v| v * scale))
        };
        for &k in &self.fracture_cells {
            let undrained_fixed = step.dt == 0.0 && fr.storage[k as usize] == 0.0;
            if cp.volume_change[k as usize] {
                // Zeros when the undrained step keeps pf = pf^n: a pattern independent of the step.
                let l = if undrained_fixed {
                    0.0
                } else {
                    fm.geometry[k as usize].length
                };
                let (cols, vals) = grad_cols(k, sc * l);
                sink.add(&[self.dofs.pf(k)], &cols, &vals);
            }
        }
        let dt = step.dt;
        for &k in &self.fracture_connections {
            let (_, derivs) = self.conn_transmissibility(k, x);
            let c = &fr.dfm.connections[k as usize];
            let (pa, xa, ga) = self.connection_end_a(f, fr, c, x);
            let gb = self.dofs.pf(c.b);
            // Flux per unit transmissibility (inserted even when zero: a fixed pattern).
            let unit = crate::physics::flow::face_flux(
                1.0,
                f.mobility,
                pa,
                self.pf_value(c.b, x),
                f.fluid_density,
                f.gravity,
                xa,
                fr.dfm.fracture_centres[c.b as usize],
            )
            .map(|r| r.0)
            .unwrap_or(0.0);
            for (g, dt_dw) in derivs {
                let (cols, vals) = grad_cols(g, sc * dt * unit * dt_dw);
                sink.add(&[ga], &cols, &vals);
                sink.add(&[gb], &cols, &vals.map(|v| -v));
            }
        }
        for &k in &self.fracture_boundary {
            let (fc, alpha0, pb, xe) = fr.boundary[k as usize];
            if !cp.cubic[fc as usize] {
                continue;
            }
            let (_, da) = self.boundary_alpha(fc, alpha0, x);
            let unit = crate::physics::flow::boundary_pressure_flux(
                1.0,
                f.mobility,
                self.pf_value(fc, x),
                pb,
                f.fluid_density,
                f.gravity,
                fr.dfm.fracture_centres[fc as usize],
                xe,
            )
            .map(|r| r.0)
            .unwrap_or(0.0);
            let (cols, vals) = grad_cols(fc, sc * dt * unit * da);
            sink.add(&[self.dofs.pf(fc)], &cols, &vals);
        }
    }
}
