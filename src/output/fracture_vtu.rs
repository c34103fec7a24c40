//! The cell arrays of the fracture VTU (a line mesh of the fracture cells): pressure, apertures,
//! fluxes, opening and slip.

use super::fields::Fieldset;
use crate::quantities::face_jumps;
use crate::system::System;

/// A named cell array of the fracture VTU.
pub type CellArray = (&'static str, Vec<f64>);

/// The cell arrays of the fracture VTU: pressure, apertures, fluxes (with flow); opening, slip and
/// the mechanical aperture `w0 + opening` (with mechanics).
pub fn fracture_cell_data(
    system: &System,
    fs: &Fieldset,
    flow_apertures: &[f64],
) -> Vec<CellArray> {
    use crate::physics::interface;
    let mut out = Vec::new();
    // Opening and slip per fracture cell from the gathered displacement (split mesh).
    let mut hydraulic: Option<Vec<(f64, f64)>> = None;
    if let Some(fm) = &system.fmech {
        let mut opening = Vec::with_capacity(fm.faces.len());
        let mut slip = Vec::with_capacity(fm.faces.len());
        let mut aperture = Vec::with_capacity(fm.faces.len());
        let mut hyd = Vec::with_capacity(fm.faces.len());
        for (k, (w, sl)) in face_jumps(fm, fs).into_iter().enumerate() {
            let wn = 0.5 * (w[0] + w[1]);
            opening.push(wn);
            slip.push(0.5 * (sl[0] + sl[1]));
            let w0 = fm.law[k].aperture;
            aperture.push(w0 + wn);
            hyd.push(match &fm.coupling {
                Some(c) if c.cubic[k] => interface::hydraulic_aperture(w0, wn),
                _ => (w0, 0.0),
            });
        }
        if !fs.pf.is_empty() {
            out.push(("fracture_pressure", fs.pf.clone()));
        }
        out.push(("opening", opening));
        out.push(("slip", slip));
        out.push(("aperture", aperture));
        if fm.coupling.is_some() {
            out.push(("hydraulic_aperture", hyd.iter().map(|h| h.0).collect()));
        }
        hydraulic = Some(hyd);
    } else if !fs.pf.is_empty() {
        out.push(("fracture_pressure", fs.pf.clone()));
        out.push(("aperture", flow_apertures.to_vec()));
    }
    if !fs.pf.is_empty() {
        let t = |k: usize| match &hydraulic {
            Some(h) => {
                system
                    .connection_transmissibility(k as u32, &|c| h[c as usize])
                    .0
            }
            None => system
                .flow
                .as_ref()
                .and_then(|f| f.fractures.as_ref())
                .map_or(0.0, |fr| fr.dfm.connections[k].transmissibility),
        };
        let ff = fracture_fluxes(system.flow.as_ref(), fs, &t);
        out.push(("fracture_flux", ff.along));
        out.push(("matrix_exchange", ff.exchange));
    }
    out
}

/// Fluxes of the fracture cells (m^2/s per m of thickness): the mean magnitude of the along-fracture
/// fluxes through the cell's ends, and the net flow from the matrix into the cell.
#[derive(Default)]
struct FlowFields {
    along: Vec<f64>,
    exchange: Vec<f64>,
}

fn fracture_fluxes(
    flow: Option<&crate::system::FlowData>,
    fs: &Fieldset,
    transmissibility: &dyn Fn(usize) -> f64,
) -> FlowFields {
    use crate::physics::flow::dfm::ConnKind;
    let Some((f, fr)) = flow.and_then(|f| f.fractures.as_ref().map(|fr| (f, fr))) else {
        return FlowFields::default();
    };
    let n = fr.dfm.num_fracture_cells();
    let mut along = vec![0.0; n];
    let mut ends = vec![0usize; n];
    let mut exchange = vec![0.0; n];
    for (k, c) in fr.dfm.connections.iter().enumerate() {
        let t = transmissibility(k);
        match c.kind {
            ConnKind::MatrixFracture => {
                let q = f.mobility * t * (fs.p[c.a as usize] - fs.pf[c.b as usize]);
                exchange[c.b as usize] += q;
            }
            ConnKind::FractureFracture => {
                let q = (f.mobility * t * (fs.pf[c.a as usize] - fs.pf[c.b as usize])).abs();
                for k in [c.a, c.b] {
                    along[k as usize] += q;
                    ends[k as usize] += 1;
                }
            }
        }
    }
    for (a, e) in along.iter_mut().zip(&ends) {
        if *e > 0 {
            *a /= *e as f64;
        }
    }
    FlowFields { along, exchange }
}
