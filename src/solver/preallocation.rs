//! Exact preallocation of the terms the mesh graph of [`crate::system::preallocation`] does not
//! see: the fracture connections of the flow, the split-node fracture faces, and the
//! pressure-pressure block of the fixed-stress Schur preconditioner.

use crate::dof::DofMap;
use crate::system::System;

/// Exact preallocation of the pressure-pressure block in the numbering of the "p" split (matrix
/// and fracture pressures): TPFA faces and the DFM pairs `fracture_pairs` (global DOFs).
pub fn pressure_preallocation(
    tpfa: &crate::physics::flow::Tpfa,
    dofs: &DofMap,
    rank: usize,
    fracture_pairs: &[[i32; 2]],
) -> (Vec<i32>, Vec<i32>) {
    let n = dofs.p_range(rank).1 + dofs.pf_range(rank).1;
    let first = dofs.p_split_first(rank);
    crate::system::count_pattern((first, first + n), dofs.global_size(), 1, |push| {
        for i in first..first + n {
            push(i as i32, &[i as i32]);
        }
        let pairs = tpfa
            .faces
            .iter()
            .map(|f| [dofs.p(f.cells[0]), dofs.p(f.cells[1])])
            .chain(fracture_pairs.iter().copied());
        for [a, b] in pairs {
            let (sa, sb) = (dofs.p_split_of_global(a), dofs.p_split_of_global(b));
            if sa >= 0 && sb >= 0 {
                push(sa, &[sb]);
                push(sb, &[sa]);
            }
        }
    })
}

/// Matrix pairs (global DOFs) of the split-node fracture terms: the 8 face DOFs of each fracture
/// cell with each other and with its pressure (F, volume change), and the pressure rows of the
/// DFM connections whose transmissibility depends on openings with the face DOFs of those cells.
pub fn fracture_face_pairs(
    system: &System,
    fm: &crate::system::FractureMechanics,
    dofs: &DofMap,
) -> Vec<[i32; 2]> {
    use crate::physics::flow::dfm::ConnKind;
    use crate::system::ConnLaw;
    let face_dofs = |k: usize| -> Vec<i32> {
        fm.faces[k]
            .iter()
            .flatten()
            .flat_map(|&v| [dofs.u(v, 0), dofs.u(v, 1)])
            .collect()
    };
    let with_pf = dofs.num_fracture_dofs() > 0;
    let mut out = Vec::new();
    for k in 0..fm.faces.len() {
        let fd = face_dofs(k);
        for &a in &fd {
            for &b in &fd {
                out.push([a, b]);
            }
            if with_pf {
                out.push([a, dofs.pf(k as u32)]);
            }
        }
    }
    if let (Some(cp), Some(fr)) = (
        &fm.coupling,
        system.flow.as_ref().and_then(|f| f.fractures.as_ref()),
    ) {
        for (k, c) in fr.dfm.connections.iter().enumerate() {
            let rows = match c.kind {
                ConnKind::MatrixFracture => [dofs.p(c.a), dofs.pf(c.b)],
                ConnKind::FractureFracture => [dofs.pf(c.a), dofs.pf(c.b)],
            };
            let cells: Vec<u32> = match &cp.connections[k] {
                Some(ConnLaw::MatrixFracture { .. }) => vec![c.b],
                Some(ConnLaw::FractureFracture { group }) => group.clone(),
                None => Vec::new(),
            };
            for g in cells {
                for b in face_dofs(g as usize) {
                    out.extend(rows.iter().map(|&r| [r, b]));
                }
            }
        }
    }
    out
}
