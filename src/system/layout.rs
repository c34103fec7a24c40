//! What one rank evaluates and reads: the evaluation lists of [`System::new`] (owned cells, faces,
//! fracture cells, connections and faces) and the local (ghosted) layout of the values they read.

use super::{ConnLaw, FlowData, FractureFlow, FractureMechanics, MechanicsData, System};
use crate::dof::DofMap;
use crate::mesh::Mesh;
use crate::physics::flow::dfm::ConnKind;

/// Local (ghosted) value layout: the global DOFs a rank reads, and where each node/cell lives.
#[derive(Clone, Debug, Default)]
pub struct LocalLayout {
    /// Global DOF of each local slot (the ghost-gather list).
    pub global: Vec<i32>,
    /// Local slot of each node's (ux, uy), u32::MAX when absent.
    pub node_slot: Vec<[u32; 2]>,
    /// Local slot of each cell's pressure, u32::MAX when absent.
    pub cell_slot: Vec<u32>,
    /// Local slot of each fracture cell's pressure, u32::MAX when absent.
    pub frac_slot: Vec<u32>,
}

impl LocalLayout {
    fn build(
        mesh: &Mesh,
        dofs: &DofMap,
        nodes: &[bool],
        cells: &[bool],
        fracs: &[bool],
    ) -> LocalLayout {
        let mut slot_of = std::collections::BTreeMap::new();
        let mut global = Vec::new();
        let mut slot = |g: i32, global: &mut Vec<i32>| -> u32 {
            *slot_of.entry(g).or_insert_with(|| {
                global.push(g);
                (global.len() - 1) as u32
            })
        };
        let mut node_slot = vec![[u32::MAX; 2]; mesh.num_nodes()];
        if dofs.fields.displacement {
            for v in 0..mesh.num_nodes() {
                if nodes[v] {
                    for (c, s) in node_slot[v].iter_mut().enumerate() {
                        *s = slot(dofs.u(v as u32, c), &mut global);
                    }
                }
            }
        }
        let mut cell_slot = vec![u32::MAX; mesh.num_cells()];
        if dofs.fields.pressure {
            for c in 0..mesh.num_cells() {
                if cells[c] {
                    cell_slot[c] = slot(dofs.p(c as u32), &mut global);
                }
            }
        }
        let mut frac_slot = vec![u32::MAX; fracs.len()];
        for (f, &need) in fracs.iter().enumerate() {
            if need {
                frac_slot[f] = slot(dofs.pf(f as u32), &mut global);
            }
        }
        LocalLayout {
            global,
            node_slot,
            cell_slot,
            frac_slot,
        }
    }
}

impl<'a> System<'a> {
    /// Builds the per-rank evaluation lists for `rank`.
    pub fn new(
        mesh: &'a Mesh,
        dofs: &'a DofMap,
        part: &crate::partition::Partition,
        rank: usize,
        mech: Option<MechanicsData>,
        flow: Option<FlowData>,
    ) -> System<'a> {
        Self::with_fracture_mechanics(mesh, dofs, part, rank, mech, flow, None)
    }

    /// [`System::new`] with split-node fracture mechanics (`mesh` is then the split mesh).
    pub fn with_fracture_mechanics(
        mesh: &'a Mesh,
        dofs: &'a DofMap,
        part: &crate::partition::Partition,
        rank: usize,
        mech: Option<MechanicsData>,
        mut flow: Option<FlowData>,
        fmech: Option<FractureMechanics>,
    ) -> System<'a> {
        let cells = part.owned_cells(rank);
        let mut own = vec![false; mesh.num_cells()];
        for &c in &cells {
            own[c as usize] = true;
        }
        let mut need_cell = own.clone();
        let mut faces = Vec::new();
        let mut boundary_faces = Vec::new();
        if let Some(f) = &mut flow {
            f.wells.retain(|w| own[w.cell as usize]);
            for (k, face) in f.tpfa.faces.iter().enumerate() {
                if own[face.cells[0] as usize] {
                    faces.push(k as u32);
                    need_cell[face.cells[1] as usize] = true;
                }
            }
            for (k, bf) in f.tpfa.boundary_faces.iter().enumerate() {
                if own[bf.cell as usize] {
                    boundary_faces.push(k as u32);
                }
            }
        }
        let mut need_node = vec![false; mesh.num_nodes()];
        for &c in &cells {
            for &v in &mesh.triangles[c as usize] {
                need_node[v as usize] = true;
            }
        }
        let tractions = match &mech {
            Some(m) => m
                .tractions
                .iter()
                .copied()
                .filter(|(e, _)| own[mesh.boundary_edges[*e].cell as usize])
                .collect(),
            None => Vec::new(),
        };
        let (fracture_cells, fracture_connections, fracture_boundary, mut need_frac) =
            match flow.as_ref().and_then(|f| f.fractures.as_ref()) {
                Some(fr) => fracture_flow_lists(fr, &own, rank),
                None => (Vec::new(), Vec::new(), Vec::new(), Vec::new()),
            };
        let fracture_faces = match &fmech {
            Some(fm) => fracture_face_lists(
                fm,
                rank,
                &fracture_connections,
                &mut need_frac,
                &mut need_node,
            ),
            None => Vec::new(),
        };
        let layout = LocalLayout::build(mesh, dofs, &need_node, &need_cell, &need_frac);
        let range = dofs.range(rank);
        System {
            mesh,
            dofs,
            mech,
            flow,
            cells,
            faces,
            boundary_faces,
            tractions,
            fracture_cells,
            fracture_connections,
            fracture_boundary,
            fmech,
            fracture_faces,
            layout,
            range,
            loads: Default::default(),
        }
    }
}

/// The fracture cells, DFM connections and prescribed fracture ends that `rank` evaluates (`own`:
/// the cells it owns), and which fracture cells' pressures it reads.
fn fracture_flow_lists(
    fr: &FractureFlow,
    own: &[bool],
    rank: usize,
) -> (Vec<u32>, Vec<u32>, Vec<u32>, Vec<bool>) {
    let mut fracture_cells = Vec::new();
    let mut fracture_connections = Vec::new();
    let mut fracture_boundary = Vec::new();
    let mut need_frac = vec![false; fr.owner.len()];
    for (k, &o) in fr.owner.iter().enumerate() {
        if o as usize == rank {
            fracture_cells.push(k as u32);
            need_frac[k] = true;
        }
    }
    for (k, c) in fr.dfm.connections.iter().enumerate() {
        let mine = match c.kind {
            ConnKind::MatrixFracture => own[c.a as usize],
            ConnKind::FractureFracture => fr.owner[c.a as usize] as usize == rank,
        };
        if mine {
            fracture_connections.push(k as u32);
            match c.kind {
                ConnKind::MatrixFracture => need_frac[c.b as usize] = true,
                ConnKind::FractureFracture => {
                    need_frac[c.a as usize] = true;
                    need_frac[c.b as usize] = true;
                }
            }
        }
    }
    for (k, b) in fr.boundary.iter().enumerate() {
        if fr.owner[b.0 as usize] as usize == rank {
            fracture_boundary.push(k as u32);
        }
    }
    (
        fracture_cells,
        fracture_connections,
        fracture_boundary,
        need_frac,
    )
}

/// The fracture cells whose faces `rank` evaluates, and what they read: in `need_frac` (empty
/// without fracture flow) their pressures and, with the aperture coupling, the star-delta groups
/// of `fracture_connections`; in `need_node` the nodes of their faces and, with the aperture
/// coupling, of every fracture cell whose pressure is read (its opening is read too).
fn fracture_face_lists(
    fm: &FractureMechanics,
    rank: usize,
    fracture_connections: &[u32],
    need_frac: &mut [bool],
    need_node: &mut [bool],
) -> Vec<u32> {
    let mut fracture_faces = Vec::new();
    let with_pf = !need_frac.is_empty();
    for (k, &o) in fm.owner.iter().enumerate() {
        if o as usize == rank {
            fracture_faces.push(k as u32);
            if with_pf {
                need_frac[k] = true;
            }
        }
    }
    // Every fracture cell whose pressure is read also has its opening read (volume change,
    // aperture-dependent transmissibilities); groups of owned star-delta connections too.
    if let Some(c) = &fm.coupling {
        for &k in fracture_connections {
            if let Some(ConnLaw::FractureFracture { group }) = &c.connections[k as usize] {
                for &g in group {
                    need_frac[g as usize] = true;
                }
            }
        }
    }
    let mut need_face = vec![false; fm.faces.len()];
    for &k in &fracture_faces {
        need_face[k as usize] = true;
    }
    if fm.coupling.is_some() {
        for (k, &n) in need_frac.iter().enumerate() {
            need_face[k] |= n;
        }
    }
    for (k, face) in fm.faces.iter().enumerate() {
        if need_face[k] {
            for side in face {
                for &v in side {
                    need_node[v as usize] = true;
                }
            }
        }
    }
    fracture_faces
}
