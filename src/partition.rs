//! Partitioning of the (replicated) mesh over MPI ranks with METIS, and ownership of entities.
//!
//! Triangles are partitioned on their dual graph (two triangles adjacent when they share an edge).
//! A node belongs to the lowest rank among the triangles around it. Entities are then renumbered so
//! that each rank owns a contiguous range, in the original order within a rank: the numbering (and so
//! the DOF layout) depends only on the partition vector, which rank 0 computes and broadcasts.

use crate::mesh::Mesh;

/// Ownership of cells and nodes, and the rank-contiguous renumbering.
#[derive(Clone, Debug)]
pub struct Partition {
    pub num_ranks: usize,
    /// Owning rank of each cell (original cell index).
    pub cell_owner: Vec<u32>,
    /// Owning rank of each node (original node index).
    pub node_owner: Vec<u32>,
    /// New (rank-contiguous) index of each original cell / node.
    pub cell_new: Vec<u32>,
    pub node_new: Vec<u32>,
    /// First new index of each rank's cells / nodes; length num_ranks + 1.
    pub cell_start: Vec<usize>,
    pub node_start: Vec<usize>,
}

/// Dual graph of the triangles in CSR form (METIS input): neighbours across shared edges, each
/// row sorted.
pub fn dual_graph(mesh: &Mesh) -> (Vec<metis::Idx>, Vec<metis::Idx>) {
    let pairs = adjacent_cells(mesh);
    let n = mesh.triangles.len();
    let mut xadj = vec![0 as metis::Idx; n + 1];
    for &(a, b) in &pairs {
        xadj[a as usize + 1] += 1;
        xadj[b as usize + 1] += 1;
    }
    for c in 0..n {
        xadj[c + 1] += xadj[c];
    }
    let mut next: Vec<metis::Idx> = xadj[..n].to_vec();
    let mut adjncy = vec![0 as metis::Idx; xadj[n] as usize];
    for &(a, b) in &pairs {
        for (from, to) in [(a, b), (b, a)] {
            let k = &mut next[from as usize];
            adjncy[*k as usize] = to as metis::Idx;
            *k += 1;
        }
    }
    for c in 0..n {
        adjncy[xadj[c] as usize..xadj[c + 1] as usize].sort_unstable();
    }
    (xadj, adjncy)
}

/// Every pair of distinct triangles that share an edge, `(smaller, larger)` (an edge shared by
/// more than two triangles gives every pair among them).
fn adjacent_cells(mesh: &Mesh) -> Vec<(u32, u32)> {
    let edges = mesh.edge_incidences();
    let mut pairs = Vec::with_capacity(edges.len() / 2 + 1);
    for run in edges.chunk_by(|x, y| x.0 == y.0) {
        for (i, a) in run.iter().enumerate() {
            for b in &run[i + 1..] {
                if a.1 != b.1 {
                    pairs.push((a.1.min(b.1), a.1.max(b.1)));
                }
            }
        }
    }
    pairs
}

/// Partitions the cells into `num_ranks` parts with METIS (k-way); one rank gets everything.
pub fn metis_cells(mesh: &Mesh, num_ranks: usize) -> Result<Vec<u32>, String> {
    let n = mesh.triangles.len();
    if num_ranks <= 1 {
        return Ok(vec![0; n]);
    }
    if n < num_ranks {
        return Err(format!(
            "the mesh has {n} triangles, fewer than the {num_ranks} MPI ranks; refine the mesh or use fewer ranks"
        ));
    }
    let (xadj, adjncy) = dual_graph(mesh);
    let mut part = vec![0 as metis::Idx; n];
    metis::Graph::new(1, num_ranks as metis::Idx, &xadj, &adjncy)
        .map_err(|e| format!("METIS rejected the cell graph: {e:?}"))?
        .part_kway(&mut part)
        .map_err(|e| format!("METIS partitioning failed: {e:?}"))?;
    Ok(part.into_iter().map(|p| p as u32).collect())
}

impl Partition {
    /// Builds ownership and numbering from a cell partition vector.
    pub fn from_cell_owner(mesh: &Mesh, num_ranks: usize, cell_owner: Vec<u32>) -> Partition {
        let mut node_owner = vec![u32::MAX; mesh.num_nodes()];
        for (c, t) in mesh.triangles.iter().enumerate() {
            for &v in t {
                let o = &mut node_owner[v as usize];
                *o = (*o).min(cell_owner[c]);
            }
        }
        // Isolated nodes (none in a valid mesh) go to rank 0.
        for o in node_owner.iter_mut() {
            if *o == u32::MAX {
                *o = 0;
            }
        }
        let (cell_new, cell_start) = renumber(&cell_owner, num_ranks);
        let (node_new, node_start) = renumber(&node_owner, num_ranks);
        Partition {
            num_ranks,
            cell_owner,
            node_owner,
            cell_new,
            node_new,
            cell_start,
            node_start,
        }
    }

    /// Number of cell-dual-graph edges of `mesh` cut by the partition (computed on demand: the run
    /// itself does not need it).
    pub fn edge_cut(&self, mesh: &Mesh) -> usize {
        adjacent_cells(mesh)
            .iter()
            .filter(|&&(a, b)| self.cell_owner[a as usize] != self.cell_owner[b as usize])
            .count()
    }

    /// Original cell indices owned by `rank`, in increasing order.
    pub fn owned_cells(&self, rank: usize) -> Vec<u32> {
        (0..self.cell_owner.len() as u32)
            .filter(|&c| self.cell_owner[c as usize] == rank as u32)
            .collect()
    }

    /// Original node indices owned by `rank`, in increasing order.
    pub fn owned_nodes(&self, rank: usize) -> Vec<u32> {
        (0..self.node_owner.len() as u32)
            .filter(|&v| self.node_owner[v as usize] == rank as u32)
            .collect()
    }

    pub fn num_owned_nodes(&self, rank: usize) -> usize {
        self.node_start[rank + 1] - self.node_start[rank]
    }

    pub fn num_owned_cells(&self, rank: usize) -> usize {
        self.cell_start[rank + 1] - self.cell_start[rank]
    }
}

/// New index = position in the order (owner, original index).
fn renumber(owner: &[u32], num_ranks: usize) -> (Vec<u32>, Vec<usize>) {
    let mut count = vec![0usize; num_ranks + 1];
    for &o in owner {
        count[o as usize + 1] += 1;
    }
    for r in 0..num_ranks {
        count[r + 1] += count[r];
    }
    let start = count.clone();
    let mut next = count;
    let mut new = vec![0u32; owner.len()];
    for (i, &o) in owner.iter().enumerate() {
        new[i] = next[o as usize] as u32;
        next[o as usize] += 1;
    }
    (new, start)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn strip(n: usize) -> Mesh {
        // n squares in a row, each split into two triangles.
        let mut m = Mesh::default();
        for i in 0..=n {
            m.points.push([i as f64, 0.0]);
            m.points.push([i as f64, 1.0]);
        }
        for i in 0..n as u32 {
            let (a, b, c, d) = (2 * i, 2 * i + 2, 2 * i + 3, 2 * i + 1);
            m.triangles.push([a, b, c]);
            m.triangles.push([a, c, d]);
        }
        m
    }

    #[test]
    fn dual_graph_of_strip() {
        let m = strip(3);
        let (xadj, adjncy) = dual_graph(&m);
        assert_eq!(xadj.len(), 7);
        // interior triangles have 2 neighbours, the two end ones 1 each: 2*(6-1) directed edges
        assert_eq!(adjncy.len(), 10);
    }

    #[test]
    fn ownership_is_contiguous_and_complete() {
        let m = strip(8);
        let owner = metis_cells(&m, 2).unwrap();
        let p = Partition::from_cell_owner(&m, 2, owner);
        assert_eq!(p.cell_start, vec![0, p.num_owned_cells(0), 16]);
        assert_eq!(*p.node_start.last().unwrap(), m.num_nodes());
        let mut seen = vec![false; m.num_nodes()];
        for &n in &p.node_new {
            assert!(!seen[n as usize]);
            seen[n as usize] = true;
        }
        // every node is owned by a rank that has a cell touching it
        for (c, t) in m.triangles.iter().enumerate() {
            for &v in t {
                assert!(p.node_owner[v as usize] <= p.cell_owner[c]);
            }
        }
        assert!(p.edge_cut(&m) >= 1);
    }
}
