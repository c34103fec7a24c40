//! Discrete fracture model (DFM) connectivity: fracture cells on mesh edges, matrix–fracture and
//! fracture–fracture transmissibilities (Karimi-Fard et al. 2004), see `docs/formulation.md`
//! section 5.
//!
//! A fracture is a chain of mesh edges; every such edge is one *fracture cell* with its own
//! pressure, located at the edge midpoint. Units as in [`super::tpfa`] (unit out-of-plane
//! thickness): lengths m, permeabilities m², transmissibilities m².
//!
//! # Connections
//! * **matrix–matrix**: the TPFA faces of [`Tpfa::faces`] that are *not* fracture edges
//!   ([`Dfm::matrix_faces`]); the two triangles across a fracture edge are not connected directly.
//! * **matrix–fracture** across fracture edge e (length A) for each of its two triangles i:
//!   `T = α_m α_f / (α_m + α_f)` with `α_f = A k_f / (w/2)` and the matrix half transmissibility
//!   `α_m` defined exactly as in [`super::tpfa`]:
//!   - circumcentres: `α_m = A (n·K n) / d_i`, `d_i = (m − c_i)·n` the signed distance from the
//!     circumcentre to the edge along the unit normal n out of i. The series form
//!     `1/T = d_i/(A n·K n) + 1/α_f` is used, which equals `α_m α_f/(α_m + α_f)` for d_i > 0 and
//!     stays consistent (exact for pressure linear on the cell's side of the fracture) when the
//!     angle facing the edge is 90° or more (d_i ≤ 0, the edge is not Gabriel; counted in
//!     [`Dfm::non_gabriel_fracture_faces`]). The total resistance is floored at `η δ_i/(A n·K n)`,
//!     `δ_i = (m − g_i)·n > 0` the centroid normal distance, `η` =
//!     [`DEFAULT_DISTANCE_FLOOR_FRACTION`], so T is always finite and positive (floored faces:
//!     [`Dfm::floored_fracture_faces`], first-order local error there).
//!   - centroids: `α_m = A (K n·f)/D`, f the unit vector from the centroid to the edge midpoint and
//!     D that distance (must be > 0).
//! * **fracture–fracture** through a node shared by fracture cells f = 1..n (any fractures):
//!   `α_f = w_f k_f / (L_f/2)` and for every pair `T_fg = α_f α_g / Σ_k α_k` (star–delta; for
//!   n = 2 this is the harmonic combination `α_1 α_2 / (α_1 + α_2)`). The intersection cell is
//!   eliminated (no volume at junctions).
//! * **tips**: a node with one fracture cell that is not on the domain boundary is a no-flow tip
//!   ([`Dfm::tips`]).
//! * **fracture boundary**: a node with one fracture cell on the domain boundary gets one entry in
//!   [`Dfm::fracture_boundary`] per distinct boundary part touching the node, with
//!   `α = w k_f / (L/2)`: the transmissibility of a prescribed pressure at the node. At a corner
//!   between two parts there are two entries; apply at most one. (A node inside a fracture chain
//!   that touches the boundary gets no boundary connection.)
//!
//! Fracture storage is not included here (the fracture volume `w L` is provided for it).

use std::collections::{BTreeMap, BTreeSet, HashMap, HashSet};

use super::tpfa::{CellCentre, Tpfa, TpfaFace, DEFAULT_DISTANCE_FLOOR_FRACTION};
use crate::geometry::{centroid, dot, length, midpoint, signed_distance_to_line, sub};
use crate::mesh::{CellId, Mesh, NodeId};

/// Hydraulic properties of one fracture (index = fracture id).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FractureProps {
    /// Hydraulic aperture w (m), finite and > 0.
    pub aperture: f64,
    /// Fracture permeability k_f (m²), finite and > 0 (e.g. the cubic law `w²/12`).
    pub permeability: f64,
}

/// Kind of a DFM connection.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ConnKind {
    /// `a` = matrix cell, `b` = fracture cell.
    MatrixFracture,
    /// `a`, `b` = fracture cells, `a < b`.
    FractureFracture,
}

/// A two-point connection involving at least one fracture cell. Fluxes are
/// `λ T (p_a − p_b)` from a to b.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DfmConnection {
    pub kind: ConnKind,
    /// Matrix cell (MatrixFracture) or fracture cell (FractureFracture).
    pub a: u32,
    /// Fracture cell.
    pub b: u32,
    /// Transmissibility (m² per unit thickness), finite and > 0.
    pub transmissibility: f64,
}

/// DFM connectivity of a mesh with fractures.
#[derive(Clone, Debug, PartialEq)]
pub struct Dfm {
    /// Fracture cells: `(edge nodes, fracture id)`, in the order of the `fracture_edges` input.
    pub fracture_cells: Vec<([NodeId; 2], u32)>,
    /// Fracture cell volume `w L` (m² = m³ per m of thickness).
    pub fracture_volume: Vec<f64>,
    /// Fracture cell length L (m).
    pub fracture_length: Vec<f64>,
    /// Fracture cell centre (edge midpoint, m).
    pub fracture_centres: Vec<[f64; 2]>,
    /// The two matrix cells on either side of each fracture cell (`[c0, c1]`, c0 < c1).
    pub fracture_neighbours: Vec<[CellId; 2]>,
    /// Matrix–matrix faces that are not on a fracture (a subset of [`Tpfa::faces`], same order).
    pub matrix_faces: Vec<TpfaFace>,
    /// Matrix–fracture connections (first, in fracture cell order, two per cell) then
    /// fracture–fracture connections (by increasing node id, then pairs in cell order).
    pub connections: Vec<DfmConnection>,
    /// `(fracture cell, boundary part, α)`: fracture ends on the domain boundary (see module docs).
    pub fracture_boundary: Vec<(u32, u32, f64)>,
    /// Nodes that are no-flow fracture tips (one fracture cell, not on the boundary), increasing.
    pub tips: Vec<NodeId>,
    /// Matrix–fracture connections (circumcentres) whose circumcentre lies on or beyond the
    /// fracture edge (the angle facing the edge is ≥ 90°: the edge is not Gabriel). Still
    /// consistent unless also counted in `floored_fracture_faces`.
    pub non_gabriel_fracture_faces: usize,
    /// Matrix–fracture connections (circumcentres) on which the resistance floor was active: the
    /// circumcentre lies so far beyond the edge that the series resistance `d/(A k_n) + 1/α_f`
    /// fell below `η δ/(A k_n)` (first-order local error; warn when non-zero).
    pub floored_fracture_faces: usize,
}

impl Dfm {
    pub fn num_fracture_cells(&self) -> usize {
        self.fracture_cells.len()
    }
}

/// Bad input to [`build_dfm`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DfmError {
    /// Aperture or permeability of a fracture out of range.
    #[error("fracture {fracture}: {name} = {value:e} is invalid: must be finite and > 0")]
    InvalidFractureProps {
        fracture: usize,
        name: &'static str,
        value: f64,
    },
    /// A fracture edge names a fracture without properties.
    #[error("fracture edge {nodes:?} belongs to fracture {fracture} but properties are given for {num_props} fractures only")]
    UnknownFracture {
        nodes: [NodeId; 2],
        fracture: u32,
        num_props: usize,
    },
    /// A fracture edge that is not an edge shared by two triangles.
    #[error("fracture edge {nodes:?} is not an interior mesh edge: {reason} (fractures must be chains of interior mesh edges, e.g. Mesh::constraint_edges of a segment inside the domain)")]
    NotInteriorEdge {
        nodes: [NodeId; 2],
        reason: &'static str,
    },
    /// The same edge listed twice.
    #[error("fracture edge {nodes:?} is listed more than once (overlapping fractures are not supported)")]
    DuplicateFractureEdge { nodes: [NodeId; 2] },
    /// The TPFA connectivity was not built on this mesh.
    #[error("the TPFA data has {tpfa_cells} cells but the mesh has {mesh_cells}: build both from the same mesh")]
    MeshMismatch {
        tpfa_cells: usize,
        mesh_cells: usize,
    },
    /// The permeability of a matrix cell next to a fracture is not positive in the normal direction.
    #[error("permeability of cell {cell} is {tensor:?} m^2: the normal permeability at fracture edge {nodes:?} is not finite and > 0")]
    InvalidPermeability {
        cell: CellId,
        nodes: [NodeId; 2],
        tensor: [[f64; 2]; 2],
    },
    /// A centroid-based half transmissibility came out non-positive.
    #[error("matrix half transmissibility of cell {cell} at fracture edge {nodes:?} is {value:e} m^2 <= 0: the mesh is too far from K-orthogonal for TPFA with this permeability")]
    NonPositiveHalfTransmissibility {
        cell: CellId,
        nodes: [NodeId; 2],
        value: f64,
    },
}

fn sorted(e: [NodeId; 2]) -> [NodeId; 2] {
    if e[0] < e[1] {
        e
    } else {
        [e[1], e[0]]
    }
}

/// Matrix–fracture transmissibility of `cell` across the fracture edge with midpoint `m`, unit
/// normal `n` out of the cell and length `a_len`, fracture half transmissibility `alpha_f`, with
/// the matrix side defined as in [`super::tpfa`]. Returns `(T, non_gabriel, floored)`.
///
/// Circumcentres: the resistances in series, `1/T = d/(A k_n) + 1/α_f` with the *signed* distance
/// d, which is `α_m α_f/(α_m + α_f)` when d > 0 and stays consistent (exact for linear pressure on
/// the cell's side) when the circumcentre lies on or beyond the edge (d ≤ 0, the facing angle is
/// 90° or more), as long as the total resistance stays above the floor `η δ/(A k_n)`.
#[allow(clippy::too_many_arguments)]
fn matrix_fracture_transmissibility(
    mesh: &Mesh,
    tpfa: &Tpfa,
    k: [[f64; 2]; 2],
    cell: CellId,
    nodes: [NodeId; 2],
    m: [f64; 2],
    n: [f64; 2],
    a_len: f64,
    alpha_f: f64,
) -> Result<(f64, bool, bool), DfmError> {
    let kn = [
        k[0][0] * n[0] + k[0][1] * n[1],
        k[1][0] * n[0] + k[1][1] * n[1],
    ];
    let g = centroid(&mesh.cell_coords(cell));
    match tpfa.centre {
        CellCentre::Circumcentre => {
            let k_normal = dot(kn, n);
            if !(k_normal.is_finite() && k_normal > 0.0) {
                return Err(DfmError::InvalidPermeability {
                    cell,
                    nodes,
                    tensor: k,
                });
            }
            let d = signed_distance_to_line(tpfa.cell_centres[cell as usize], m, n);
            let floor = DEFAULT_DISTANCE_FLOOR_FRACTION * signed_distance_to_line(g, m, n);
            let r_floor = floor / (a_len * k_normal);
            let r = d / (a_len * k_normal) + 1.0 / alpha_f;
            Ok((1.0 / r.max(r_floor), d < floor, r < r_floor))
        }
        CellCentre::Centroid => {
            let f = sub(m, g);
            let alpha = a_len * dot(kn, f) / dot(f, f);
            if !(alpha.is_finite() && alpha > 0.0) {
                return Err(DfmError::NonPositiveHalfTransmissibility {
                    cell,
                    nodes,
                    value: alpha,
                });
            }
            Ok((alpha * alpha_f / (alpha + alpha_f), false, false))
        }
    }
}

/// Builds the DFM connectivity.
///
/// * `tpfa`: the matrix TPFA of `mesh` (its cell centres and centre choice are reused);
/// * `permeability(cell)`: the same matrix permeability tensor (m²) as given to
///   [`super::build_tpfa`] (needed for the matrix half transmissibilities, which `Tpfa` does not
///   store per side);
/// * `fracture_edges`: `(edge nodes, fracture id)`, e.g. [`Mesh::constraint_edges`];
/// * `props[fracture id]`: aperture and permeability of each fracture.
///
/// Errors: invalid props, an unknown fracture id, a fracture edge that is not an interior mesh
/// edge or is listed twice, a `tpfa` of another mesh, a non-positive matrix half transmissibility.
pub fn build_dfm(
    mesh: &Mesh,
    tpfa: &Tpfa,
    permeability: &dyn Fn(CellId) -> [[f64; 2]; 2],
    fracture_edges: &[([NodeId; 2], u32)],
    props: &[FractureProps],
) -> Result<Dfm, DfmError> {
    check_inputs(mesh, tpfa, props)?;
    let edges = MeshEdges::of(mesh, tpfa);
    let mut cells = FractureCells::with_capacity(fracture_edges.len());
    for (fc, &(nodes, fracture)) in fracture_edges.iter().enumerate() {
        let (key, fi, pr) = cells.claim_edge(mesh, &edges, props, nodes, fracture)?;
        cells.add(
            mesh,
            tpfa,
            permeability,
            fc as u32,
            key,
            &tpfa.faces[fi],
            pr,
        )?;
    }
    let (tips, fracture_boundary) = fracture_fracture_connections(
        fracture_edges,
        props,
        &cells.length,
        &cells.node_cells,
        &edges.node_parts,
        &mut cells.connections,
    );
    let matrix_faces = tpfa
        .faces
        .iter()
        .filter(|f| !cells.on_fracture.contains(&sorted(f.nodes)))
        .copied()
        .collect();
    Ok(Dfm {
        fracture_cells: fracture_edges.to_vec(),
        fracture_volume: cells.volume,
        fracture_length: cells.length,
        fracture_centres: cells.centres,
        fracture_neighbours: cells.neighbours,
        matrix_faces,
        connections: cells.connections,
        fracture_boundary,
        tips,
        non_gabriel_fracture_faces: cells.non_gabriel,
        floored_fracture_faces: cells.floored,
    })
}

/// `tpfa` was built on `mesh` (same number of cells) and every fracture's aperture and
/// permeability are finite and > 0.
fn check_inputs(mesh: &Mesh, tpfa: &Tpfa, props: &[FractureProps]) -> Result<(), DfmError> {
    if tpfa.cell_centres.len() != mesh.num_cells() {
        return Err(DfmError::MeshMismatch {
            tpfa_cells: tpfa.cell_centres.len(),
            mesh_cells: mesh.num_cells(),
        });
    }
    for (i, p) in props.iter().enumerate() {
        for (name, value) in [("aperture", p.aperture), ("permeability", p.permeability)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(DfmError::InvalidFractureProps {
                    fracture: i,
                    name,
                    value,
                });
            }
        }
    }
    Ok(())
}

/// The mesh edges a fracture edge is looked up in.
struct MeshEdges {
    /// The TPFA face (index into `Tpfa::faces`) of each interior edge (sorted node pair).
    face_of: HashMap<[NodeId; 2], usize>,
    /// The boundary edges (sorted node pairs).
    boundary_edges: HashSet<[NodeId; 2]>,
    /// The boundary parts touching each boundary node.
    node_parts: HashMap<NodeId, BTreeSet<u32>>,
}

impl MeshEdges {
    fn of(mesh: &Mesh, tpfa: &Tpfa) -> MeshEdges {
        let face_of: HashMap<[NodeId; 2], usize> = tpfa
            .faces
            .iter()
            .enumerate()
            .map(|(i, f)| (sorted(f.nodes), i))
            .collect();
        let boundary_edges: HashSet<[NodeId; 2]> = mesh
            .boundary_edges
            .iter()
            .map(|b| sorted(b.nodes))
            .collect();
        let mut node_parts: HashMap<NodeId, BTreeSet<u32>> = HashMap::new();
        for b in &mesh.boundary_edges {
            for v in b.nodes {
                node_parts.entry(v).or_default().insert(b.part);
            }
        }
        MeshEdges {
            face_of,
            boundary_edges,
            node_parts,
        }
    }
}

/// The fracture cells built so far: the [`Dfm`] fields of their names, and the fracture cells
/// at each node.
struct FractureCells {
    volume: Vec<f64>,
    length: Vec<f64>,
    centres: Vec<[f64; 2]>,
    neighbours: Vec<[CellId; 2]>,
    /// The fracture edges (sorted node pairs).
    on_fracture: HashSet<[NodeId; 2]>,
    connections: Vec<DfmConnection>,
    non_gabriel: usize,
    floored: usize,
    /// The fracture cells at each node, in cell order.
    node_cells: BTreeMap<NodeId, Vec<u32>>,
}

impl FractureCells {
    fn with_capacity(nf: usize) -> FractureCells {
        FractureCells {
            volume: Vec::with_capacity(nf),
            length: Vec::with_capacity(nf),
            centres: Vec::with_capacity(nf),
            neighbours: Vec::with_capacity(nf),
            on_fracture: HashSet::with_capacity(nf),
            connections: Vec::with_capacity(2 * nf),
            non_gabriel: 0,
            floored: 0,
            node_cells: BTreeMap::new(),
        }
    }

    /// Checks fracture edge `nodes` of fracture `fracture` (an interior mesh edge not listed
    /// before, a fracture with properties) and marks it as a fracture edge. Returns its sorted
    /// node pair, its TPFA face and its fracture's properties.
    fn claim_edge<'p>(
        &mut self,
        mesh: &Mesh,
        edges: &MeshEdges,
        props: &'p [FractureProps],
        nodes: [NodeId; 2],
        fracture: u32,
    ) -> Result<([NodeId; 2], usize, &'p FractureProps), DfmError> {
        let bad = |reason| DfmError::NotInteriorEdge { nodes, reason };
        if nodes.iter().any(|&v| v as usize >= mesh.num_nodes()) {
            return Err(bad("a node id is out of range"));
        }
        if nodes[0] == nodes[1] {
            return Err(bad("its two nodes are the same"));
        }
        let key = sorted(nodes);
        let Some(&fi) = edges.face_of.get(&key) else {
            return Err(bad(if edges.boundary_edges.contains(&key) {
                "it is a boundary edge (one triangle)"
            } else {
                "the two nodes are not joined by a mesh edge"
            }));
        };
        if !self.on_fracture.insert(key) {
            return Err(DfmError::DuplicateFractureEdge { nodes });
        }
        let Some(pr) = props.get(fracture as usize) else {
            return Err(DfmError::UnknownFracture {
                nodes,
                fracture,
                num_props: props.len(),
            });
        };
        Ok((key, fi, pr))
    }

    /// Adds fracture cell `fc` on the edge `key` of TPFA face `face`, with properties `pr`: its
    /// volume, length, centre and neighbours, and its two matrix–fracture connections.
    #[allow(clippy::too_many_arguments)]
    fn add(
        &mut self,
        mesh: &Mesh,
        tpfa: &Tpfa,
        permeability: &dyn Fn(CellId) -> [[f64; 2]; 2],
        fc: u32,
        key: [NodeId; 2],
        face: &TpfaFace,
        pr: &FractureProps,
    ) -> Result<(), DfmError> {
        let (xa, xb) = (mesh.points[key[0] as usize], mesh.points[key[1] as usize]);
        let a_len = length(xa, xb);
        let m = midpoint(xa, xb);
        self.volume.push(pr.aperture * a_len);
        self.length.push(a_len);
        self.centres.push(m);
        self.neighbours.push(face.cells);
        let alpha_f = a_len * pr.permeability / (0.5 * pr.aperture);
        for (s, &cell) in face.cells.iter().enumerate() {
            // face.normal points from cells[0] to cells[1]: out of cells[0].
            let n = if s == 0 {
                face.normal
            } else {
                [-face.normal[0], -face.normal[1]]
            };
            let (t, non_gabriel, floored) = matrix_fracture_transmissibility(
                mesh,
                tpfa,
                permeability(cell),
                cell,
                key,
                m,
                n,
                a_len,
                alpha_f,
            )?;
            self.non_gabriel += usize::from(non_gabriel);
            self.floored += usize::from(floored);
            self.connections.push(DfmConnection {
                kind: ConnKind::MatrixFracture,
                a: cell,
                b: fc,
                transmissibility: t,
            });
        }
        for v in key {
            self.node_cells.entry(v).or_default().push(fc);
        }
        Ok(())
    }
}

/// The fracture–fracture connections (star–delta, appended to `connections`) at every node with
/// several fracture cells (`node_cells`), by increasing node; returns the tips and the fracture
/// boundary entries `(fracture cell, part, α)` of the nodes with one fracture cell (on the
/// boundary when `node_parts` has the node).
fn fracture_fracture_connections(
    fracture_edges: &[([NodeId; 2], u32)],
    props: &[FractureProps],
    fracture_length: &[f64],
    node_cells: &BTreeMap<NodeId, Vec<u32>>,
    node_parts: &HashMap<NodeId, BTreeSet<u32>>,
    connections: &mut Vec<DfmConnection>,
) -> (Vec<NodeId>, Vec<(u32, u32, f64)>) {
    let half_alpha = |fc: u32| {
        let (_, fracture) = fracture_edges[fc as usize];
        let pr = props[fracture as usize];
        pr.aperture * pr.permeability / (0.5 * fracture_length[fc as usize])
    };
    let mut tips = Vec::new();
    let mut fracture_boundary = Vec::new();
    for (&v, cells) in node_cells {
        if cells.len() == 1 {
            match node_parts.get(&v) {
                Some(parts) => {
                    for &part in parts {
                        fracture_boundary.push((cells[0], part, half_alpha(cells[0])));
                    }
                }
                None => tips.push(v),
            }
            continue;
        }
        let alphas: Vec<f64> = cells.iter().map(|&c| half_alpha(c)).collect();
        let sum: f64 = alphas.iter().sum();
        for i in 0..cells.len() {
            for j in i + 1..cells.len() {
                let (a, b) = if cells[i] < cells[j] {
                    (cells[i], cells[j])
                } else {
                    (cells[j], cells[i])
                };
                connections.push(DfmConnection {
                    kind: ConnKind::FractureFracture,
                    a,
                    b,
                    transmissibility: alphas[i] * alphas[j] / sum,
                });
            }
        }
    }
    (tips, fracture_boundary)
}
