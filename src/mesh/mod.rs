//! Unstructured triangle meshes: nodes, triangles, boundary edges with named parts.
//!
//! The mesh is *replicated*: every MPI rank builds (or reads) the same mesh deterministically, then
//! the partitioner decides which rank owns which triangle. Topology here knows no PETSc and no MPI.

pub mod from_case;
pub mod gmsh;
pub mod locate;
pub mod mesher;

/// Index of a mesh node (vertex).
pub type NodeId = u32;
/// Index of a triangle (matrix cell).
pub type CellId = u32;

/// One boundary edge of the mesh, oriented so that the domain lies on its left
/// (i.e. along a counter-clockwise traversal of the outer boundary).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BoundaryEdge {
    pub nodes: [NodeId; 2],
    /// Index into [`Mesh::part_names`].
    pub part: u32,
    /// The triangle this edge belongs to.
    pub cell: CellId,
}

/// A conforming triangle mesh of a polygonal domain.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    /// Node coordinates (m).
    pub points: Vec<[f64; 2]>,
    /// Triangles as node triples, counter-clockwise (positive area).
    pub triangles: Vec<[NodeId; 3]>,
    /// Every boundary edge exactly once, each tagged with a boundary part.
    pub boundary_edges: Vec<BoundaryEdge>,
    /// Names of the boundary parts (index = part id). For meshes read from Gmsh this is the list of
    /// all physical groups of dimension 1 (curves), whether they lie on the boundary or inside.
    pub part_names: Vec<String>,
    /// Interior mesh edges (two adjacent triangles) that a Gmsh file puts in a physical curve group,
    /// as `(nodes, group)` with `group` an index into [`Mesh::part_names`]. Intended for fracture
    /// import. Empty for meshes made by [`mesher::mesh_polygon`].
    pub interior_lines: Vec<([NodeId; 2], u32)>,
    /// Pieces of the internal constraint segments of a [`mesher::MeshSpec`] (`extra_segments`), as
    /// `(nodes, segment)` with `segment` the index into `extra_segments`. The pieces of one segment
    /// are listed consecutively, ordered and oriented from its first point to its second, so that
    /// they form a chain of mesh edges. Empty for meshes read from Gmsh.
    pub constraint_edges: Vec<([NodeId; 2], u32)>,
}

/// Errors of mesh generation and mesh import.
pub use from_case::build_mesh;
pub use locate::CellLocator;
pub use mesher::MeshError;

impl Mesh {
    pub fn num_nodes(&self) -> usize {
        self.points.len()
    }
    pub fn num_cells(&self) -> usize {
        self.triangles.len()
    }
    /// The smallest box `(lo, hi)` holding every point.
    pub fn bounding_box(&self) -> ([f64; 2], [f64; 2]) {
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for p in &self.points {
            for d in 0..2 {
                lo[d] = lo[d].min(p[d]);
                hi[d] = hi[d].max(p[d]);
            }
        }
        (lo, hi)
    }
    /// The centroid of triangle `c`.
    pub fn centroid(&self, c: CellId) -> [f64; 2] {
        crate::geometry::centroid(&self.cell_coords(c))
    }
    /// Coordinates of the three corners of triangle `c`.
    pub fn cell_coords(&self, c: CellId) -> [[f64; 2]; 3] {
        let t = self.triangles[c as usize];
        [
            self.points[t[0] as usize],
            self.points[t[1] as usize],
            self.points[t[2] as usize],
        ]
    }
    /// Every incidence `(edge, cell, local edge)` of the triangles, the edge as its sorted node
    /// pair and local edge `e` running from corner `e` to corner `e + 1`, sorted by edge, then
    /// cell: the incidences of each edge are one contiguous run (`chunk_by` on the edge).
    ///
    /// A counting sort on the edge's first node, then a sort of each node's few incidences (about
    /// six) by second node and cell: at a million triangles about a third of the time of one
    /// comparison sort of the three million incidences (which it replaces, with the same result).
    pub fn edge_incidences(&self) -> Vec<([NodeId; 2], CellId, u8)> {
        let edge = |t: &[NodeId; 3], e: usize| {
            let (a, b) = (t[e], t[(e + 1) % 3]);
            [a.min(b), a.max(b)]
        };
        let nodes = (self
            .triangles
            .iter()
            .flatten()
            .max()
            .map_or(0, |&v| v as usize + 1))
        .max(self.points.len());
        let mut start = vec![0usize; nodes + 1];
        for t in &self.triangles {
            for e in 0..3 {
                start[edge(t, e)[0] as usize + 1] += 1;
            }
        }
        for v in 0..nodes {
            start[v + 1] += start[v];
        }
        let mut next = start.clone();
        let mut inc = vec![([0, 0], 0, 0); 3 * self.triangles.len()];
        for (c, t) in self.triangles.iter().enumerate() {
            for e in 0..3 {
                let ab = edge(t, e);
                let k = &mut next[ab[0] as usize];
                inc[*k] = (ab, c as CellId, e as u8);
                *k += 1;
            }
        }
        for w in start.windows(2) {
            inc[w[0]..w[1]].sort_unstable_by_key(|&(ab, c, e)| (ab[1], c, e));
        }
        inc
    }
    /// Part id of a boundary part by name.
    pub fn part_id(&self, name: &str) -> Option<u32> {
        self.part_names
            .iter()
            .position(|n| n == name)
            .map(|i| i as u32)
    }
}

/// The triangles of an `nx` x `ny` grid of squares, each cut along its diagonal from its lower
/// left corner into two, with the nodes numbered by `id(i, j)` (test meshes).
#[cfg(test)]
pub(crate) fn grid_triangles(
    nx: u32,
    ny: u32,
    id: impl Fn(u32, u32) -> NodeId,
) -> Vec<[NodeId; 3]> {
    let mut triangles = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    triangles
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edge_incidences_are_those_of_a_full_sort() {
        // A 7 x 5 grid of squares cut into triangles, nodes numbered in a scrambled order, and one
        // degenerate triangle (a repeated node: two incidences of one edge in one cell).
        let (nx, ny) = (7u32, 5u32);
        let id = |i: u32, j: u32| ((i + (nx + 1) * j) * 37) % ((nx + 1) * (ny + 1));
        let mut triangles = grid_triangles(nx, ny, id);
        triangles.push([3, 9, 3]);
        let mesh = Mesh {
            points: vec![[0.0, 0.0]; ((nx + 1) * (ny + 1)) as usize],
            triangles,
            boundary_edges: Vec::new(),
            part_names: Vec::new(),
            interior_lines: Vec::new(),
            constraint_edges: Vec::new(),
        };
        let mut reference = Vec::new();
        for (c, t) in mesh.triangles.iter().enumerate() {
            for e in 0..3 {
                let (a, b) = (t[e], t[(e + 1) % 3]);
                reference.push(([a.min(b), a.max(b)], c as CellId, e as u8));
            }
        }
        reference.sort_unstable();
        assert_eq!(mesh.edge_incidences(), reference);
    }
}
