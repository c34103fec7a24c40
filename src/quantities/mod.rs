//! Quantities of interest and errors against exact solutions, from the gathered fields of one
//! time: the same values on every rank (the errors are reduced over the ranks' own cells).

mod errors;
mod scalars;

pub use errors::{compute_errors, opening_error};
pub use scalars::{boundary_inflows, fracture_well_rates, quantities};

use crate::mesh::Mesh;
use crate::output::fields::Fieldset;
use crate::output::summary::{ErrorRecord, Summary};
use crate::scene::Exact;
use crate::system::System;
use mpi::topology::SimpleCommunicator;
use std::collections::BTreeMap;

/// The quantities of every recorded time: `(time, name -> value)`.
pub type History = Vec<(f64, BTreeMap<String, f64>)>;

/// What the quantities and errors of a state are computed from.
pub struct Quantities<'a> {
    pub world: &'a SimpleCommunicator,
    /// The mesh of the displacements (the split mesh with fracture mechanics).
    pub mesh: &'a Mesh,
    pub system: &'a System<'a>,
    pub exact: Option<&'a Exact>,
    /// Plane-strain elasticity matrix (with mechanics).
    pub d: Option<&'a nalgebra::Matrix3<f64>>,
    /// Cell centres (with flow).
    pub centres: Option<&'a [[f64; 2]]>,
    /// Initial pressure (Pa).
    pub p0: f64,
}

impl Quantities<'_> {
    /// Records the state `fs` at time `t`: its errors into `summary` (the latest and the history),
    /// its quantities into `history`. Collective (the errors are reduced).
    pub fn record(&self, t: f64, fs: &Fieldset, summary: &mut Summary, history: &mut History) {
        if let Some(ex) = self.exact {
            let mut errs = compute_errors(
                self.world,
                self.mesh,
                &self.system.cells,
                ex,
                fs,
                self.d,
                self.p0,
                t,
            );
            if let Some(e) = opening_error(self.mesh, self.system, fs, ex) {
                errs.insert("opening_l2_rel".into(), e);
            }
            summary.error_history.push(ErrorRecord {
                time: t,
                errors: errs.clone(),
            });
            summary.errors = errs;
        }
        let mut q = quantities(self.mesh, fs, self.d, self.exact, self.centres, self.p0, t);
        if let Some(f) = &self.system.flow {
            q.extend(boundary_inflows(self.mesh, f, fs));
            q.extend(fracture_well_rates(f, fs));
        }
        if !fs.u.is_empty() {
            let uy = fs.u.iter().fold(0.0f64, |a, u| a.max(u[1].abs()));
            let ux = fs.u.iter().fold(0.0f64, |a, u| a.max(u[0].abs()));
            q.insert("displacement_y_max_abs".into(), uy);
            q.insert("displacement_x_max_abs".into(), ux);
        }
        if let Some(fm) = &self.system.fmech {
            let wmax = face_jumps(fm, fs)
                .iter()
                .flat_map(|(w, _)| *w)
                .fold(f64::NEG_INFINITY, f64::max);
            if wmax.is_finite() {
                q.insert("opening_max".into(), wmax);
            }
            if let Some(Exact::Sneddon {
                half_length, scale, ..
            }) = self.exact
            {
                q.insert("opening_max_exact".into(), scale * half_length);
            }
        }
        if let (Some(Exact::FractureFlow { inflow }), Some(qin)) =
            (self.exact, q.get("inflow_left"))
        {
            let rel = (qin - inflow).abs() / inflow.abs();
            summary.errors.insert("flux_rel".into(), rel);
            if let Some(r) = summary.error_history.last_mut().filter(|r| r.time == t) {
                r.errors.insert("flux_rel".into(), rel);
            }
            q.insert("inflow_exact".into(), *inflow);
        }
        history.push((t, q));
    }
}

/// Openings and slips at the two ends of every fracture cell, from the gathered displacement (on
/// the split mesh).
pub fn face_jumps(
    fm: &crate::system::FractureMechanics,
    fs: &Fieldset,
) -> Vec<([f64; 2], [f64; 2])> {
    fm.faces
        .iter()
        .zip(&fm.geometry)
        .map(|(f, g)| {
            let mut u = [0.0; 8];
            for side in 0..2 {
                for e in 0..2 {
                    let v = fs.u[f[side][e] as usize];
                    u[4 * side + 2 * e] = v[0];
                    u[4 * side + 2 * e + 1] = v[1];
                }
            }
            crate::physics::interface::end_jumps(&u, g)
        })
        .collect()
}
