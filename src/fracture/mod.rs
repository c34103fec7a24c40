//! Fracture topology of a discrete fracture model (DFM): fracture cells and split (double) nodes.
//!
//! The triangle mesh conforms to the fractures: every fracture is a chain of mesh edges. Each such
//! edge is one *fracture cell* (one `pf` unknown). Nodes on fractures are split by the *sector rule*
//! of `formulation.md` section 3: the triangles around a node are grouped into connected
//! components, two triangles being connected when they share an edge that is **not** a fracture
//! edge; each component (sector) gets its own *copy* of the node (its own displacement DOFs).
//!
//! Results of the rule: node not on a fracture -> 1 copy; interior node of one fracture -> 2;
//! isolated tip -> 1 (no split); T junction -> 3; X junction -> 4; node where a fracture meets the
//! outer boundary -> 2 (the open fan of triangles around a boundary node is cut in two). In general
//! an interior node with `k >= 1` incident fracture cells gets `k` copies, and a boundary node with
//! `m` open fans of triangles (`2m` boundary edges) and `k` incident fracture cells gets `m + k`.
//!
//! Conventions:
//! - **Copy numbering.** Copies are numbered `0..num_copies` node by node (all copies of node `i`
//!   come before those of node `i + 1`, so [`FractureTopology::copy_node`] is non-decreasing);
//!   the copies of one node are numbered in the order of their first corner `(cell, local vertex)`.
//!   A node used by no triangle still gets one copy (used by no corner).
//! - **Normal and sides.** For a fracture cell with nodes `[a, b]`, `n` is the unit vector of
//!   `b - a` rotated by -90 degrees, `n = (dy, -dx) / L`, i.e. pointing to the *right* of the
//!   direction a -> b. The `+` cell is the triangle that `n` points into (the one in which the edge
//!   appears as b -> a in its CCW vertex order), the `-` cell is the other one. So `n` points from
//!   the `-` side to the `+` side, and the jump is `[[u]] = u+ - u-`.
//! - **Tips.** A *tip* is a node with exactly one incident fracture cell that is not on the outer
//!   boundary. It has a single copy, so the `+` and `-` copies of a tip coincide in
//!   [`FractureTopology::face_copies`] (the opening closes at the tip). A fracture made of a single
//!   edge with both ends tips is therefore not opened at all (both triangles use the same copies).
//!   Ends of fractures on the outer boundary are listed in [`FractureTopology::boundary_ends`]
//!   instead; there the `+` and `-` copies differ.
//! - A fracture edge lying on the outer boundary is rejected ([`FractureError::OnBoundary`]).

use crate::mesh::{CellId, Mesh, NodeId};
use std::collections::HashMap;

/// One fracture cell = one mesh edge lying on a fracture.
#[derive(Clone, Debug, PartialEq)]
pub struct FractureCell {
    /// End nodes, as given in the input edge list (orientation defines the normal).
    pub nodes: [NodeId; 2],
    /// Which input fracture this edge belongs to (the `u32` of the input edge list).
    pub fracture: u32,
    /// The triangle on the `+` side (the side `normal` points to).
    pub plus_cell: CellId,
    /// The triangle on the `-` side. Always `Some` for a topology returned by [`build`] (fracture
    /// edges on the outer boundary are rejected); an `Option` so that later code may represent
    /// one-sided faces.
    pub minus_cell: Option<CellId>,
    /// Unit normal, from the `-` side to the `+` side: `(dy, -dx) / L` for `d = x[nodes[1]] - x[nodes[0]]`.
    pub normal: [f64; 2],
    /// Edge length (m).
    pub length: f64,
    /// Edge midpoint (m).
    pub midpoint: [f64; 2],
}

/// A node copy: the original node and the index of the copy among that node's copies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NodeCopy {
    pub node: NodeId,
    pub copy: u32,
}

/// Fracture cells and the node splitting (see the module documentation for the conventions).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FractureTopology {
    /// Fracture cells, in the order of the input edge list.
    pub cells: Vec<FractureCell>,
    /// For each triangle corner (cell `c`, local vertex `k`): the global index of the node copy it uses.
    pub corner_copy: Vec<[u32; 3]>,
    /// For each copy: the original node (non-decreasing).
    pub copy_node: Vec<NodeId>,
    /// For each node: its first copy; the copies of node `i` are `node_first_copy[i]..node_first_copy[i + 1]`
    /// (length `num_nodes + 1`).
    pub node_first_copy: Vec<u32>,
    /// For each fracture cell: the copies of its two end nodes on the `+` side and on the `-`
    /// side: `[[plus0, plus1], [minus0, minus1]]` (index 0/1 = `nodes[0]`/`nodes[1]`).
    pub face_copies: Vec<[[u32; 2]; 2]>,
    /// Nodes shared by >= 3 fracture cells (intersections) and the fracture cells meeting there,
    /// sorted by node.
    pub junctions: Vec<(NodeId, Vec<u32>)>,
    /// Every node with >= 2 fracture cells (including plain interior nodes of one fracture, with 2
    /// cells) and those cells, sorted by node: the fracture-fracture flow connections.
    pub node_fracture_cells: Vec<(NodeId, Vec<u32>)>,
    /// Nodes with exactly one fracture cell, not on the outer boundary (no-flow, one copy), sorted.
    pub tips: Vec<NodeId>,
    /// Nodes on the outer boundary that are an end of at least one fracture cell, sorted.
    pub boundary_ends: Vec<NodeId>,
}

impl FractureTopology {
    /// Total number of node copies (displacement "nodes" after splitting).
    pub fn num_copies(&self) -> usize {
        self.copy_node.len()
    }
    /// Number of copies of `node`.
    pub fn num_copies_of(&self, node: NodeId) -> usize {
        let i = node as usize;
        (self.node_first_copy[i + 1] - self.node_first_copy[i]) as usize
    }
    /// Copy `copy` as (node, index among that node's copies).
    pub fn node_copy(&self, copy: u32) -> NodeCopy {
        let node = self.copy_node[copy as usize];
        NodeCopy {
            node,
            copy: copy - self.node_first_copy[node as usize],
        }
    }
}

/// Errors of [`build`]: bad input edge lists or meshes. Messages name the offending edge.
#[derive(Debug, thiserror::Error)]
pub enum FractureError {
    #[error("fracture edge {index} (fracture {fracture}): node {node} does not exist (mesh has {num_nodes} nodes)")]
    NodeOutOfRange {
        index: usize,
        fracture: u32,
        node: NodeId,
        num_nodes: usize,
    },
    #[error("fracture edge {index} (fracture {fracture}) has both ends at node {node}")]
    Degenerate {
        index: usize,
        fracture: u32,
        node: NodeId,
    },
    #[error("fracture edge {index} (fracture {fracture}) (({ax},{ay})-({bx},{by})) is not an edge of the mesh; the mesh must conform to the fractures")]
    NotAMeshEdge {
        index: usize,
        fracture: u32,
        ax: f64,
        ay: f64,
        bx: f64,
        by: f64,
    },
    #[error("fracture edge {index} (fracture {fracture}) (({ax},{ay})-({bx},{by})) lies on the outer boundary; a fracture on the boundary has only one side: remove it or make it a boundary condition")]
    OnBoundary {
        index: usize,
        fracture: u32,
        ax: f64,
        ay: f64,
        bx: f64,
        by: f64,
    },
    #[error("fracture edges {first} and {second} are the same mesh edge (({ax},{ay})-({bx},{by})); fractures must not overlap")]
    Duplicate {
        first: usize,
        second: usize,
        ax: f64,
        ay: f64,
        bx: f64,
        by: f64,
    },
    #[error("invalid mesh: {0}")]
    BadMesh(String),
}

/// Undirected edge key.
fn key(a: NodeId, b: NodeId) -> (NodeId, NodeId) {
    if a < b {
        (a, b)
    } else {
        (b, a)
    }
}

/// Union-find with path halving; the smaller index becomes the root.
struct Dsu(Vec<u32>);
impl Dsu {
    fn new(n: usize) -> Self {
        Dsu((0..n as u32).collect())
    }
    fn find(&mut self, mut x: u32) -> u32 {
        while self.0[x as usize] != x {
            let p = self.0[self.0[x as usize] as usize];
            self.0[x as usize] = p;
            x = p;
        }
        x
    }
    fn union(&mut self, a: u32, b: u32) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
            self.0[hi as usize] = lo;
        }
    }
}

/// An edge (sorted node pair), a triangle on it and the edge's local index there.
type Incidence = ([NodeId; 2], CellId, u8);

/// The edges of a mesh: every incidence `(edge, cell, local edge j)` (edge `j` runs from vertex
/// `j` to vertex `j + 1 mod 3`) sorted by edge, then cell ([`Mesh::edge_incidences`]), and where
/// each edge's run of incidences starts. One sort instead of a hash map of vectors (1.5 million
/// small allocations at 1M triangles).
pub(crate) struct EdgeIndex {
    inc: Vec<Incidence>,
    /// Start of each edge's run in `inc`, then `inc.len()`.
    runs: Vec<u32>,
}

impl EdgeIndex {
    pub(crate) fn of(mesh: &Mesh) -> EdgeIndex {
        let inc = mesh.edge_incidences();
        let mut runs: Vec<u32> = Vec::with_capacity(inc.len() / 2 + 2);
        for (k, e) in inc.iter().enumerate() {
            if k == 0 || inc[k - 1].0 != e.0 {
                runs.push(k as u32);
            }
        }
        runs.push(inc.len() as u32);
        EdgeIndex { inc, runs }
    }

    /// Every edge: its sorted node pair and its incidences `(cell, local edge)` in cell order.
    fn edges(&self) -> impl Iterator<Item = ((NodeId, NodeId), &[Incidence])> {
        self.runs.windows(2).map(|w| {
            let run = &self.inc[w[0] as usize..w[1] as usize];
            ((run[0].0[0], run[0].0[1]), run)
        })
    }

    /// The incidences of edge `k` (a sorted pair), if it is an edge of the mesh.
    fn get(&self, k: (NodeId, NodeId)) -> Option<&[Incidence]> {
        let key = [k.0, k.1];
        let starts = &self.runs[..self.runs.len() - 1];
        let i = starts.partition_point(|&r| self.inc[r as usize].0 < key);
        let run = &self.inc[*self.runs.get(i)? as usize..*self.runs.get(i + 1)? as usize];
        (run.first()?.0 == key).then_some(run)
    }
}

fn validate_mesh(mesh: &Mesh, index: &EdgeIndex) -> Result<(), FractureError> {
    let n = mesh.points.len();
    for (c, t) in mesh.triangles.iter().enumerate() {
        for &v in t {
            if v as usize >= n {
                return Err(FractureError::BadMesh(format!(
                    "triangle {c} uses node {v} but the mesh has {n} nodes"
                )));
            }
        }
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
            return Err(FractureError::BadMesh(format!(
                "triangle {c} has a repeated node: {t:?}"
            )));
        }
    }
    for (k, run) in index.edges() {
        if run.len() > 2 {
            return Err(FractureError::BadMesh(format!(
                "edge {k:?} is shared by {} triangles",
                run.len()
            )));
        }
    }
    Ok(())
}

/// Nodes on the outer boundary (ends of edges with one triangle).
fn boundary_nodes(mesh: &Mesh, index: &EdgeIndex) -> Vec<bool> {
    let mut on = vec![false; mesh.points.len()];
    for (k, run) in index.edges() {
        if run.len() == 1 {
            on[k.0 as usize] = true;
            on[k.1 as usize] = true;
        }
    }
    on
}

/// Local index of `node` in triangle `t`.
fn local(t: &[NodeId; 3], node: NodeId) -> usize {
    t.iter().position(|&v| v == node).expect("node of triangle")
}

/// Build the fracture topology of `mesh` for the fracture edges `fracture_edges`
/// (`(nodes, fracture id)`, e.g. from [`fracture_edges_from_mesh`]).
///
/// Errors: nodes out of range, degenerate or duplicate edges, edges that are not mesh edges,
/// edges on the outer boundary, and non-conforming meshes (an edge in more than two triangles,
/// inconsistent triangle orientation).
pub fn build(
    mesh: &Mesh,
    fracture_edges: &[([NodeId; 2], u32)],
) -> Result<FractureTopology, FractureError> {
    build_indexed(mesh, &EdgeIndex::of(mesh), fracture_edges)
}

/// [`build`] with the mesh's [`EdgeIndex`].
pub(crate) fn build_indexed(
    mesh: &Mesh,
    index: &EdgeIndex,
    fracture_edges: &[([NodeId; 2], u32)],
) -> Result<FractureTopology, FractureError> {
    validate_mesh(mesh, index)?;
    let on_boundary = boundary_nodes(mesh, index);
    let frac_index = validate_fracture_edges(mesh, index, fracture_edges)?;
    let mut dsu = sector_corners(mesh, index, &frac_index);
    let copies = number_copies(mesh, &mut dsu);
    let sides = fracture_sides(mesh, index, fracture_edges, &copies.corner_copy)?;
    let lists = node_lists(sides.per_node, &on_boundary);
    Ok(FractureTopology {
        cells: sides.cells,
        corner_copy: copies.corner_copy,
        copy_node: copies.copy_node,
        node_first_copy: copies.node_first_copy,
        face_copies: sides.face_copies,
        junctions: lists.junctions,
        node_fracture_cells: lists.node_fracture_cells,
        tips: lists.tips,
        boundary_ends: lists.boundary_ends,
    })
}

/// Checks the fracture edges (nodes in range, two distinct nodes, an interior mesh edge, listed
/// once) and returns the index of each one's mesh edge (sorted node pair) in `fracture_edges`.
fn validate_fracture_edges(
    mesh: &Mesh,
    index: &EdgeIndex,
    fracture_edges: &[([NodeId; 2], u32)],
) -> Result<HashMap<(NodeId, NodeId), usize>, FractureError> {
    let n_nodes = mesh.points.len();
    let pt = |v: NodeId| mesh.points[v as usize];
    let mut frac_index: HashMap<(NodeId, NodeId), usize> = HashMap::new();
    for (i, &([a, b], f)) in fracture_edges.iter().enumerate() {
        for v in [a, b] {
            if v as usize >= n_nodes {
                return Err(FractureError::NodeOutOfRange {
                    index: i,
                    fracture: f,
                    node: v,
                    num_nodes: n_nodes,
                });
            }
        }
        if a == b {
            return Err(FractureError::Degenerate {
                index: i,
                fracture: f,
                node: a,
            });
        }
        let (pa, pb) = (pt(a), pt(b));
        let (ax, ay, bx, by) = (pa[0], pa[1], pb[0], pb[1]);
        match index.get(key(a, b)).map(|v| v.len()) {
            None => {
                return Err(FractureError::NotAMeshEdge {
                    index: i,
                    fracture: f,
                    ax,
                    ay,
                    bx,
                    by,
                })
            }
            Some(1) => {
                return Err(FractureError::OnBoundary {
                    index: i,
                    fracture: f,
                    ax,
                    ay,
                    bx,
                    by,
                })
            }
            _ => {}
        }
        if let Some(&first) = frac_index.get(&key(a, b)) {
            return Err(FractureError::Duplicate {
                first,
                second: i,
                ax,
                ay,
                bx,
                by,
            });
        }
        frac_index.insert(key(a, b), i);
    }
    Ok(frac_index)
}

/// The sector rule: the corners (`3 * cell + local vertex`) of the same node united across every
/// interior edge that is not a fracture edge (a key of `frac_index`).
fn sector_corners(
    mesh: &Mesh,
    index: &EdgeIndex,
    frac_index: &HashMap<(NodeId, NodeId), usize>,
) -> Dsu {
    let mut dsu = Dsu::new(3 * mesh.triangles.len());
    for (k, v) in index.edges() {
        if v.len() != 2 || frac_index.contains_key(&k) {
            continue;
        }
        let (c1, c2) = (v[0].1 as usize, v[1].1 as usize);
        let (t1, t2) = (&mesh.triangles[c1], &mesh.triangles[c2]);
        for node in [k.0, k.1] {
            dsu.union(
                (3 * c1 + local(t1, node)) as u32,
                (3 * c2 + local(t2, node)) as u32,
            );
        }
    }
    dsu
}

/// The corners (`3 * cell + local vertex`) of each node in (cell, local vertex) order, as CSR:
/// `(start, corners)`, the corners of node `i` being `corners[start[i]..start[i + 1]]`.
fn corners_by_node(mesh: &Mesh) -> (Vec<u32>, Vec<u32>) {
    let n_nodes = mesh.points.len();
    let mut start = vec![0u32; n_nodes + 1];
    for t in &mesh.triangles {
        for &v in t {
            start[v as usize + 1] += 1;
        }
    }
    for i in 0..n_nodes {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut corners = vec![0u32; 3 * mesh.triangles.len()];
    for (c, t) in mesh.triangles.iter().enumerate() {
        for (k, &v) in t.iter().enumerate() {
            corners[fill[v as usize] as usize] = (3 * c + k) as u32;
            fill[v as usize] += 1;
        }
    }
    (start, corners)
}

/// The copy numbering of [`FractureTopology`]: the fields of that name.
struct Copies {
    corner_copy: Vec<[u32; 3]>,
    copy_node: Vec<NodeId>,
    node_first_copy: Vec<u32>,
}

/// Numbers the copies node by node, one per sector (a root of `dsu`) in the order of the sector's
/// first corner; a node in no triangle gets one copy, used by no corner.
fn number_copies(mesh: &Mesh, dsu: &mut Dsu) -> Copies {
    let n_nodes = mesh.points.len();
    let (start, corners) = corners_by_node(mesh);
    let mut corner_copy = vec![[0u32; 3]; mesh.triangles.len()];
    let mut copy_node: Vec<NodeId> = Vec::with_capacity(n_nodes);
    let mut node_first_copy = Vec::with_capacity(n_nodes + 1);
    let mut roots: Vec<(u32, u32)> = Vec::new(); // (root, copy) for the current node
    for node in 0..n_nodes {
        node_first_copy.push(copy_node.len() as u32);
        roots.clear();
        let range = start[node] as usize..start[node + 1] as usize;
        if range.is_empty() {
            copy_node.push(node as NodeId); // unused node: one copy, used by no corner
            continue;
        }
        for &corner in &corners[range] {
            let r = dsu.find(corner);
            let copy = match roots.iter().find(|(rr, _)| *rr == r) {
                Some(&(_, c)) => c,
                None => {
                    let c = copy_node.len() as u32;
                    copy_node.push(node as NodeId);
                    roots.push((r, c));
                    c
                }
            };
            corner_copy[corner as usize / 3][corner as usize % 3] = copy;
        }
    }
    node_first_copy.push(copy_node.len() as u32);
    Copies {
        corner_copy,
        copy_node,
        node_first_copy,
    }
}

/// The fracture cells with their sides, their face copies, and the fracture cells at each node.
struct Sides {
    cells: Vec<FractureCell>,
    face_copies: Vec<[[u32; 2]; 2]>,
    /// Per node: the fracture cells ending there, in cell order.
    per_node: Vec<Vec<u32>>,
}

/// The fracture cell of each (validated) fracture edge: its `+` and `-` triangles (from the
/// orientation of the edge in each), normal, length and midpoint, and the face copies that
/// `corner_copy` gives its ends on each side. Errors when both triangles are on one side.
fn fracture_sides(
    mesh: &Mesh,
    index: &EdgeIndex,
    fracture_edges: &[([NodeId; 2], u32)],
    corner_copy: &[[u32; 3]],
) -> Result<Sides, FractureError> {
    let pt = |v: NodeId| mesh.points[v as usize];
    let mut cells = Vec::with_capacity(fracture_edges.len());
    let mut face_copies = Vec::with_capacity(fracture_edges.len());
    let mut per_node: Vec<Vec<u32>> = vec![Vec::new(); mesh.points.len()];
    for (i, &([a, b], f)) in fracture_edges.iter().enumerate() {
        let inc = index.get(key(a, b)).unwrap_or_default();
        let mut plus = None;
        let mut minus = None;
        for &(_, c, j) in inc {
            let t = &mesh.triangles[c as usize];
            // Edge j of a CCW triangle runs t[j] -> t[j+1] with the triangle on its left.
            if t[j as usize] == a {
                minus = Some(c); // a -> b with the triangle on the left: the - side
            } else {
                plus = Some(c);
            }
        }
        let (Some(plus), Some(minus)) = (plus, minus) else {
            let (pa, pb) = (pt(a), pt(b));
            return Err(FractureError::BadMesh(format!(
                "the two triangles at fracture edge {i} (({},{})-({},{})) are not consistently oriented (both on one side)",
                pa[0], pa[1], pb[0], pb[1]
            )));
        };
        let (pa, pb) = (pt(a), pt(b));
        let d = [pb[0] - pa[0], pb[1] - pa[1]];
        let length = d[0].hypot(d[1]);
        let tp = &mesh.triangles[plus as usize];
        let tm = &mesh.triangles[minus as usize];
        let cp = corner_copy[plus as usize];
        let cm = corner_copy[minus as usize];
        face_copies.push([
            [cp[local(tp, a)], cp[local(tp, b)]],
            [cm[local(tm, a)], cm[local(tm, b)]],
        ]);
        cells.push(FractureCell {
            nodes: [a, b],
            fracture: f,
            plus_cell: plus,
            minus_cell: Some(minus),
            normal: [d[1] / length, -d[0] / length],
            length,
            midpoint: [0.5 * (pa[0] + pb[0]), 0.5 * (pa[1] + pb[1])],
        });
        per_node[a as usize].push(i as u32);
        per_node[b as usize].push(i as u32);
    }
    Ok(Sides {
        cells,
        face_copies,
        per_node,
    })
}

/// The node lists of [`FractureTopology`]: the fields of that name.
struct NodeLists {
    junctions: Vec<(NodeId, Vec<u32>)>,
    node_fracture_cells: Vec<(NodeId, Vec<u32>)>,
    tips: Vec<NodeId>,
    boundary_ends: Vec<NodeId>,
}

/// Junctions, nodes with several fracture cells, tips and boundary ends from the fracture cells
/// at each node (`per_node`) and the outer boundary's nodes.
fn node_lists(per_node: Vec<Vec<u32>>, on_boundary: &[bool]) -> NodeLists {
    let mut junctions = Vec::new();
    let mut node_fracture_cells = Vec::new();
    let mut tips = Vec::new();
    let mut boundary_ends = Vec::new();
    for (node, fc) in per_node.into_iter().enumerate() {
        let node = node as NodeId;
        if fc.is_empty() {
            continue;
        }
        if on_boundary[node as usize] {
            boundary_ends.push(node);
        } else if fc.len() == 1 {
            tips.push(node);
        }
        if fc.len() >= 3 {
            junctions.push((node, fc.clone()));
        }
        if fc.len() >= 2 {
            node_fracture_cells.push((node, fc));
        }
    }
    NodeLists {
        junctions,
        node_fracture_cells,
        tips,
        boundary_ends,
    }
}

/// The fracture edge list of a mesh: the pieces of the mesher's `extra_segments`
/// ([`Mesh::constraint_edges`], fracture id = index into `MeshSpec::extra_segments`) if there are
/// any, otherwise the interior Gmsh physical curves ([`Mesh::interior_lines`], fracture id = the
/// physical group index into [`Mesh::part_names`]). Note that *every* interior physical curve of a
/// Gmsh file is taken; filter by group if some of them are not fractures.
pub fn fracture_edges_from_mesh(mesh: &Mesh) -> Vec<([NodeId; 2], u32)> {
    if !mesh.constraint_edges.is_empty() {
        mesh.constraint_edges.clone()
    } else {
        mesh.interior_lines.clone()
    }
}

/// Connected pieces of the body: components of the triangle graph whose edges are the shared
/// non-fracture edges. Each piece is a sorted list of cells; pieces are ordered by their smallest
/// cell. More than one piece means the fractures cut the body through (rigid-body modes possible
/// when the fractures carry no stiffness).
pub fn cut_pieces(mesh: &Mesh, topo: &FractureTopology) -> Vec<Vec<CellId>> {
    cut_pieces_indexed(mesh, &EdgeIndex::of(mesh), topo)
}

/// [`cut_pieces`] with the mesh's [`EdgeIndex`].
pub(crate) fn cut_pieces_indexed(
    mesh: &Mesh,
    index: &EdgeIndex,
    topo: &FractureTopology,
) -> Vec<Vec<CellId>> {
    let n_cells = mesh.triangles.len();
    let mut frac: Vec<(NodeId, NodeId)> = topo
        .cells
        .iter()
        .map(|c| key(c.nodes[0], c.nodes[1]))
        .collect();
    frac.sort_unstable();
    let mut dsu = Dsu::new(n_cells);
    for (k, run) in index.edges() {
        if run.len() < 2 || frac.binary_search(&k).is_ok() {
            continue;
        }
        for w in run.windows(2) {
            dsu.union(w[0].1, w[1].1);
        }
    }
    let mut piece_of_root = vec![usize::MAX; n_cells];
    let mut pieces: Vec<Vec<CellId>> = Vec::new();
    for c in 0..n_cells as u32 {
        let r = dsu.find(c) as usize;
        if piece_of_root[r] == usize::MAX {
            piece_of_root[r] = pieces.len();
            pieces.push(Vec::new());
        }
        pieces[piece_of_root[r]].push(c);
    }
    pieces
}

mod check;
pub mod mechanics;
pub use check::{check_invariants, check_on_segments};

/// The mesh of the split displacement field: one point per node copy (at the node's position),
/// triangles on copies ([`FractureTopology::corner_copy`]), boundary edges on the copies of the
/// triangle they belong to. Part names are kept; interior lines and constraint edges are dropped
/// (the fracture cells live in the topology). Triangle indices are unchanged, so cell-centred data
/// (pressures, partitions) carry over; node-based data must be mapped with
/// [`FractureTopology::copy_node`].
pub fn split_mesh(mesh: &Mesh, topo: &FractureTopology) -> Mesh {
    let points = topo
        .copy_node
        .iter()
        .map(|&v| mesh.points[v as usize])
        .collect();
    let triangles = topo.corner_copy.clone();
    let boundary_edges = mesh
        .boundary_edges
        .iter()
        .map(|e| {
            let t = &mesh.triangles[e.cell as usize];
            let cc = &topo.corner_copy[e.cell as usize];
            let copy = |v: NodeId| cc[local(t, v)];
            crate::mesh::BoundaryEdge {
                nodes: [copy(e.nodes[0]), copy(e.nodes[1])],
                part: e.part,
                cell: e.cell,
            }
        })
        .collect();
    Mesh {
        points,
        triangles,
        boundary_edges,
        part_names: mesh.part_names.clone(),
        interior_lines: Vec::new(),
        constraint_edges: Vec::new(),
    }
}
