//! Partitioning of the (replicated) mesh over MPI ranks with METIS, and ownership of entities.
//!
//! Triangles are partitioned on their dual graph (two triangles adjacent when they share an edge).
//! A node belongs to the lowest rank among the triangles around it. Entities are then renumbered so
//! that each rank owns a contiguous range, in the original order within a rank: the numbering (and so
//! the DOF layout) depends only on the partition vector, which rank 0 computes and broadcasts
//! ([`distribute`], the only collective function here).

mod distribute;

pub use distribute::distribute;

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

/// Meshes of at least this many triangles are partitioned by groups of [`CHUNK`] cells.
const CHUNKS_FROM: usize = 1 << 17;

/// Cells per group ([`metis_cells`]): consecutive along a Hilbert curve of their centroids.
const CHUNK: usize = 16;

/// Partitions the cells into `num_ranks` parts with METIS (k-way); one rank gets everything.
///
/// From [`CHUNKS_FROM`] triangles on (and while every part gets at least 256 groups), METIS
/// partitions groups of [`CHUNK`] cells that follow each other along a Hilbert curve of the cell
/// centroids (compact patches), weighted by their cells and by the cell edges between them,
/// instead of the cells: a graph 16 times smaller. Rank 0 runs METIS alone while every rank
/// builds the scene; at 1M triangles this takes 0.2 to 0.5 s instead of 0.5 to 1.4 s, and the
/// edge cut grows (patch borders: 851 instead of 595 edges on 2 ranks) but stays a small part of
/// the edges.
pub fn metis_cells(mesh: &Mesh, num_ranks: usize) -> Result<Vec<u32>, String> {
    let n = mesh.triangles.len();
    let chunk = if n >= CHUNKS_FROM && n / CHUNK >= 256 * num_ranks {
        CHUNK
    } else {
        1
    };
    metis_cells_by(mesh, num_ranks, chunk)
}

/// [`metis_cells`] with groups of `chunk` cells (1: the cells themselves, on their dual graph).
fn metis_cells_by(mesh: &Mesh, num_ranks: usize, chunk: usize) -> Result<Vec<u32>, String> {
    let n = mesh.triangles.len();
    if num_ranks <= 1 {
        return Ok(vec![0; n]);
    }
    if n < num_ranks {
        return Err(format!(
            "the mesh has {n} triangles, fewer than the {num_ranks} MPI ranks; refine the mesh or use fewer ranks"
        ));
    }
    let metis_error = |e: metis::Error| format!("METIS partitioning failed: {e:?}");
    if chunk <= 1 {
        let (xadj, adjncy) = dual_graph(mesh);
        let mut part = vec![0 as metis::Idx; n];
        metis::Graph::new(1, num_ranks as metis::Idx, &xadj, &adjncy)
            .map_err(|e| format!("METIS rejected the cell graph: {e:?}"))?
            .part_kway(&mut part)
            .map_err(metis_error)?;
        return Ok(part.into_iter().map(|p| p as u32).collect());
    }
    let group = chunk_of_cells(mesh, chunk);
    let groups = n.div_ceil(chunk);
    let mut vwgt = vec![0 as metis::Idx; groups];
    for &g in &group {
        vwgt[g as usize] += 1;
    }
    // Edges between groups, each with the number of cell edges it stands for.
    let mut pairs: Vec<(u32, u32)> = adjacent_cells(mesh)
        .into_iter()
        .map(|(a, b)| (group[a as usize], group[b as usize]))
        .filter(|(a, b)| a != b)
        .flat_map(|(a, b)| [(a, b), (b, a)])
        .collect();
    pairs.sort_unstable();
    let mut xadj = vec![0 as metis::Idx; groups + 1];
    let (mut adjncy, mut adjwgt) = (Vec::new(), Vec::new());
    for run in pairs.chunk_by(|x, y| x == y) {
        let (a, b) = run[0];
        xadj[a as usize + 1] += 1;
        adjncy.push(b as metis::Idx);
        adjwgt.push(run.len() as metis::Idx);
    }
    for g in 0..groups {
        xadj[g + 1] += xadj[g];
    }
    let mut part = vec![0 as metis::Idx; groups];
    metis::Graph::new(1, num_ranks as metis::Idx, &xadj, &adjncy)
        .map_err(|e| format!("METIS rejected the graph of cell groups: {e:?}"))?
        .set_vwgt(&vwgt)
        .set_adjwgt(&adjwgt)
        .part_kway(&mut part)
        .map_err(metis_error)?;
    Ok(group.iter().map(|&g| part[g as usize] as u32).collect())
}

/// The group of each cell: cells sorted along a Hilbert curve of their centroids (ties by
/// index), `chunk` consecutive ones per group.
fn chunk_of_cells(mesh: &Mesh, chunk: usize) -> Vec<u32> {
    let (lo, hi) = mesh.bounding_box();
    let key = crate::mesh::mesher::hilbert_key(lo, hi);
    let mut order: Vec<(u64, u32)> = (0..mesh.triangles.len() as u32)
        .map(|c| (key(mesh.centroid(c)), c))
        .collect();
    order.sort_unstable();
    let mut group = vec![0u32; order.len()];
    for (k, &(_, c)) in order.iter().enumerate() {
        group[c as usize] = (k / chunk) as u32;
    }
    group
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

    /// An nx x ny grid of unit squares, each cut into two triangles, the triangles in a scrambled
    /// order (the groups of the chunked partition must not depend on the mesh's own order).
    fn scrambled_grid(nx: u32, ny: u32) -> Mesh {
        let mut m = Mesh::default();
        for j in 0..=ny {
            for i in 0..=nx {
                m.points.push([i as f64, j as f64]);
            }
        }
        let tris = crate::mesh::grid_triangles(nx, ny, |i, j| i + (nx + 1) * j);
        let n = tris.len();
        // 7919 is prime and does not divide n: a permutation.
        m.triangles = (0..n).map(|k| tris[(k * 7919) % n]).collect();
        m
    }

    #[test]
    fn cell_groups_partition_balanced_with_a_small_cut() {
        let m = scrambled_grid(120, 100);
        let n = m.triangles.len();
        let edges = adjacent_cells(&m).len();
        for parts in [2usize, 3, 4] {
            let fine = metis_cells_by(&m, parts, 1).unwrap();
            let grouped = metis_cells_by(&m, parts, CHUNK).unwrap();
            let cut = |owner: Vec<u32>| Partition::from_cell_owner(&m, parts, owner).edge_cut(&m);
            let mut count = vec![0usize; parts];
            for &o in &grouped {
                count[o as usize] += 1;
            }
            // METIS keeps every part within 3 % of the mean weight (a group's cells).
            let mean = n as f64 / parts as f64;
            for &c in &count {
                assert!((c as f64) <= 1.03 * mean + CHUNK as f64, "{count:?}");
                assert!((c as f64) >= 0.9 * mean, "{count:?}");
            }
            let (cf, cg) = (cut(fine), cut(grouped));
            assert!(
                cg <= 3 * cf,
                "{parts} parts: cut {cg} by groups against {cf} by cells"
            );
            assert!(
                cg * 100 <= edges,
                "{parts} parts: cut {cg} of {edges} edges"
            );
        }
        // Meshes below CHUNKS_FROM are partitioned cell by cell.
        assert_eq!(
            metis_cells(&m, 2).unwrap(),
            metis_cells_by(&m, 2, 1).unwrap()
        );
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
