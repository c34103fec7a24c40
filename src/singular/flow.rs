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
    let anchors =
        |kind: &WellKind| matches!(kind, WellKind::Pressure { index, .. } if *index > 0.0);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::system::WellData;

    const CASE: &str = r#"
[physics]
mechanics = false
flow = true
[domain]
vertices = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
[domain.parts]
bottom = [0]
right = [1]
top = [2]
left = [3]
[mesh]
size = 0.2
[material]
porosity = 0.2
permeability = 1.0e-12
[fluid]
viscosity = 1.0e-3
compressibility = 0.0
[[boundary]]
part = "left"
pressure = 1.0e6
"#;

    fn scene() -> FlowData {
        let case = crate::case::from_str(CASE, "floating.toml", &[]).expect("case");
        let mesh = crate::mesh::build_mesh(&case).expect("mesh");
        let mut f = crate::scene::build(&case, &mesh)
            .expect("scene")
            .flow
            .unwrap();
        // Centroids instead of the TPFA centres (circumcentres may lie outside their cell).
        f.tpfa.cell_centres = (0..mesh.num_cells() as u32)
            .map(|c| mesh.centroid(c))
            .collect();
        f
    }

    /// The faces between cells on either side of x = 0.5 get no transmissibility: two pieces.
    fn cut(f: &mut FlowData) {
        let c = f.tpfa.cell_centres.clone();
        for face in &mut f.tpfa.faces {
            let [i, j] = face.cells.map(|k| c[k as usize][0] < 0.5);
            if i != j {
                face.transmissibility = 0.0;
            }
        }
    }

    #[test]
    fn a_pressure_condition_anchors_the_piece_it_touches_only() {
        let mut f = scene();
        assert_eq!(floating_piece(&f, &[]), None);
        cut(&mut f);
        let p = floating_piece(&f, &[]).expect("right half floats");
        assert_eq!((p.pieces, p.index), (2, p.index.min(1)));
        assert!(p.fracture_cells.is_empty());
        assert!(!p.cells.is_empty());
        assert!(p
            .cells
            .iter()
            .all(|&c| f.tpfa.cell_centres[c as usize][0] > 0.5));
        // Storage holds it; so does a bottom-hole-pressure well in it (not a rate well).
        let mut g = scene();
        cut(&mut g);
        g.inv_biot_modulus = 1e-10;
        assert_eq!(floating_piece(&g, &[]), None);
        let rate = WellData {
            cell: p.cells[0],
            kind: WellKind::Rate(1e-3),
        };
        f.wells.push(rate);
        assert!(floating_piece(&f, &[]).is_some());
        f.wells.push(WellData {
            cell: p.cells[p.cells.len() / 2],
            kind: WellKind::Pressure {
                pressure: 1e5,
                index: 1e-3,
            },
        });
        assert_eq!(floating_piece(&f, &[]), None);
    }

    #[test]
    fn without_any_pressure_condition_the_whole_domain_floats() {
        let mut f = scene();
        f.bc_pressure.iter_mut().for_each(|p| *p = None);
        let p = floating_piece(&f, &[]).expect("floating");
        assert_eq!((p.pieces, p.index), (1, 0));
        assert_eq!(p.cells.len(), f.tpfa.cell_volumes.len());
    }
}
