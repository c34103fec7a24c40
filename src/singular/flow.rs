//! Pieces of the pressure graph whose pressure level nothing fixes.
//!
//! The unknowns are the matrix cells and the fracture cells, joined by the TPFA faces and the
//! matrix-fracture and fracture-fracture connections of non-zero transmissibility. A connected
//! piece is singular when nothing fixes its pressure level: no prescribed-pressure boundary face
//! (or fracture end), no bottom-hole-pressure well, and no storage in any of its cells (the
//! storage coefficient `1/M`, the Biot coupling to the displacements, a fracture's own storage or
//! its volume change through the opening).

use super::rigid::classes;
use crate::physics::flow::dfm::ConnKind;
use crate::system::{FlowData, WellKind};

/// A piece of the pressure graph with no storage and no pressure condition.
#[derive(Debug, Clone, PartialEq)]
pub struct Floating {
    /// Its matrix cells and fracture cells, increasing.
    pub cells: Vec<u32>,
    pub fracture_cells: Vec<u32>,
    /// How many pieces the pressure graph has.
    pub pieces: usize,
    /// Its number among them (0-based, by lowest matrix cell, fracture cells after).
    pub index: usize,
}

/// The first floating piece of `flow`. `fracture_storage[k]`: fracture cell `k` has a storage-like
/// term besides `FractureFlow::storage` (the volume change of a coupled scene whose faces feel the
/// pressure); empty for none.
pub fn floating_piece(flow: &FlowData, fracture_storage: &[bool]) -> Option<Floating> {
    let nc = flow.tpfa.cell_volumes.len();
    let fr = flow.fractures.as_ref();
    let nf = fr.map_or(0, |f| f.dfm.num_fracture_cells());
    let tpfa = flow
        .tpfa
        .faces
        .iter()
        .filter(|f| f.transmissibility > 0.0)
        .map(|f| (f.cells[0], f.cells[1]));
    let conns = fr
        .into_iter()
        .flat_map(|f| &f.dfm.connections)
        .filter(|c| c.transmissibility > 0.0)
        .map(|c| match c.kind {
            ConnKind::MatrixFracture => (c.a, nc as u32 + c.b),
            ConnKind::FractureFracture => (nc as u32 + c.a, nc as u32 + c.b),
        });
    let (piece, count) = classes(nc + nf, tpfa.chain(conns));
    let mut fixed = vec![false; count];
    let mut fix = |unknown: usize| fixed[piece[unknown] as usize] = true;
    let matrix_storage = flow.inv_biot_modulus > 0.0 || flow.biot_coefficient > 0.0;
    if matrix_storage {
        (0..nc).for_each(&mut fix);
    }
    for (k, bf) in flow.tpfa.boundary_faces.iter().enumerate() {
        let prescribed = flow.bc_pressure.get(k).is_some_and(|p| p.is_some())
            || flow.bc_pressure_exact.get(k).copied().unwrap_or(false);
        if prescribed && bf.half_transmissibility > 0.0 {
            fix(bf.cell as usize);
        }
    }
    let anchors = |kind: &WellKind| matches!(kind, WellKind::Pressure { index, .. } if *index > 0.0);
    for w in flow.wells.iter().filter(|w| anchors(&w.kind)) {
        fix(w.cell as usize);
    }
    if let Some(f) = fr {
        for &(fc, alpha, _, _) in &f.boundary {
            if alpha > 0.0 {
                fix(nc + fc as usize);
            }
        }
        for (fc, kind) in &f.wells {
            if anchors(kind) {
                fix(nc + *fc as usize);
            }
        }
        for k in 0..nf {
            if f.storage[k] > 0.0 || fracture_storage.get(k).copied().unwrap_or(false) {
                fix(nc + k);
            }
        }
    }
    let index = fixed.iter().position(|&f| !f)?;
    let members = |range: std::ops::Range<usize>, base: usize| -> Vec<u32> {
        range
            .filter(|&u| piece[u] as usize == index)
            .map(|u| (u - base) as u32)
            .collect()
    };
    Some(Floating {
        cells: members(0..nc, 0),
        fracture_cells: members(nc..nc + nf, nc),
        pieces: count,
        index,
    })
}
