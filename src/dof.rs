//! Degrees of freedom: rank-contiguous global numbering `[u (x, y interleaved) | p matrix | p fracture]`
//! on each rank, and the index sets of each field.
//!
//! A scene only gets the fields it names: a mechanics-only scene has no pressure DOFs, a flow-only
//! scene no displacement DOFs.

use crate::partition::Partition;

/// The fields present in a scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Fields {
    pub displacement: bool,
    pub pressure: bool,
}

/// Global DOF numbering.
#[derive(Clone, Debug)]
pub struct DofMap {
    pub fields: Fields,
    /// First global DOF of each rank; length ranks + 1.
    pub rank_offset: Vec<usize>,
    /// Global index of each node's (ux, uy); empty without displacement. A component tied to a rigid
    /// plate points at the plate's DOF.
    u_index: Vec<[i32; 2]>,
    /// Rigid plates: (global DOF of the plate's x and y, the component it moves along).
    plates: Vec<([i32; 2], usize)>,
    /// DOFs left unused because their component is tied to a plate: (owner rank, global DOF).
    orphans: Vec<(usize, i32)>,
    /// Global index of each cell's pressure DOF; empty without pressure.
    p_index: Vec<i32>,
    /// Per rank: (number of u DOFs, number of p DOFs) owned.
    counts: Vec<(usize, usize)>,
    /// Global index of each fracture cell's pressure; empty without fractures.
    pf_index: Vec<i32>,
    /// Fracture cells owned by each rank.
    nf_rank: Vec<usize>,
}

/// A rigid plate: the `comp` displacement of all `nodes` is one unknown (owned by rank 0).
#[derive(Clone, Debug)]
pub struct PlateSpec {
    pub nodes: Vec<u32>,
    pub comp: usize,
}

impl DofMap {
    pub fn new(part: &Partition, fields: Fields) -> DofMap {
        Self::with_plates(part, fields, &[])
    }

    /// A DOF map in which each plate adds a virtual node (2 DOFs, on rank 0, after its own nodes): the
    /// plate component carries the common displacement, the other is fixed to 0 (see `extra_diagonal`).
    pub fn with_plates(part: &Partition, fields: Fields, plates: &[PlateSpec]) -> DofMap {
        Self::with_fractures(part, fields, plates, &[])
    }

    /// The full layout: plates as in [`DofMap::with_plates`], and one fracture pressure per fracture
    /// cell, owned by `fracture_owner[f]`, numbered after the rank's matrix pressures.
    pub fn with_fractures(
        part: &Partition,
        fields: Fields,
        plates: &[PlateSpec],
        fracture_owner: &[u32],
    ) -> DofMap {
        let r = part.num_ranks;
        let mut nf_rank = vec![0usize; r];
        for &o in fracture_owner {
            nf_rank[o as usize] += 1;
        }
        let mut counts = Vec::with_capacity(r);
        let mut rank_offset = vec![0usize; r + 1];
        for k in 0..r {
            let extra = if k == 0 { 2 * plates.len() } else { 0 };
            let nu = if fields.displacement {
                2 * part.num_owned_nodes(k) + extra
            } else {
                0
            };
            let np = if fields.pressure {
                part.num_owned_cells(k)
            } else {
                0
            };
            counts.push((nu, np));
            rank_offset[k + 1] = rank_offset[k] + nu + np + nf_rank[k];
        }
        let mut u_index: Vec<[i32; 2]> = if fields.displacement {
            (0..part.node_owner.len())
                .map(|v| {
                    let o = part.node_owner[v] as usize;
                    let b = (rank_offset[o] + 2 * (part.node_new[v] as usize - part.node_start[o]))
                        as i32;
                    [b, b + 1]
                })
                .collect()
        } else {
            Vec::new()
        };
        let mut plate_dofs = Vec::new();
        let mut orphans = Vec::new();
        if fields.displacement {
            let first = (rank_offset[0] + 2 * part.num_owned_nodes(0)) as i32;
            for (k, pl) in plates.iter().enumerate() {
                let g = [first + 2 * k as i32, first + 2 * k as i32 + 1];
                for &v in &pl.nodes {
                    orphans.push((
                        part.node_owner[v as usize] as usize,
                        u_index[v as usize][pl.comp],
                    ));
                    u_index[v as usize][pl.comp] = g[pl.comp];
                }
                plate_dofs.push((g, pl.comp));
            }
        }
        let p_index = if fields.pressure {
            (0..part.cell_owner.len())
                .map(|c| {
                    let o = part.cell_owner[c] as usize;
                    (rank_offset[o]
                        + counts[o].0
                        + (part.cell_new[c] as usize - part.cell_start[o]))
                        as i32
                })
                .collect()
        } else {
            Vec::new()
        };
        let mut next = vec![0usize; r];
        let pf_index: Vec<i32> = fracture_owner
            .iter()
            .map(|&o| {
                let o = o as usize;
                let g = rank_offset[o] + counts[o].0 + counts[o].1 + next[o];
                next[o] += 1;
                g as i32
            })
            .collect();
        DofMap {
            fields,
            rank_offset,
            pf_index,
            nf_rank,
            u_index,
            plates: plate_dofs,
            orphans,
            p_index,
            counts,
        }
    }

    /// Global index of displacement component `comp` (0 = x, 1 = y) at `node`.
    #[inline]
    pub fn u(&self, node: u32, comp: usize) -> i32 {
        self.u_index[node as usize][comp]
    }

    /// Global DOF of plate `k`'s moving component.
    pub fn plate_dof(&self, k: usize) -> i32 {
        let (g, comp) = self.plates[k];
        g[comp]
    }

    pub fn num_plates(&self) -> usize {
        self.plates.len()
    }

    /// Rows owned by `rank` that no element touches and that get a unit diagonal (and stay 0): the
    /// unused component of each plate's virtual node, and the node DOFs replaced by a plate DOF.
    pub fn extra_diagonal(&self, rank: usize) -> Vec<i32> {
        let mut out: Vec<i32> = self
            .orphans
            .iter()
            .filter(|(r, _)| *r == rank)
            .map(|(_, g)| *g)
            .collect();
        if rank == 0 {
            out.extend(self.plates.iter().map(|(g, comp)| g[1 - comp]));
        }
        out
    }

    /// Global index of the pressure of `cell`.
    #[inline]
    pub fn p(&self, cell: u32) -> i32 {
        self.p_index[cell as usize]
    }

    pub fn global_size(&self) -> usize {
        *self.rank_offset.last().unwrap_or(&0)
    }

    pub fn local_size(&self, rank: usize) -> usize {
        self.rank_offset[rank + 1] - self.rank_offset[rank]
    }

    /// Owned global range of `rank`.
    pub fn range(&self, rank: usize) -> (usize, usize) {
        (self.rank_offset[rank], self.rank_offset[rank + 1])
    }

    /// Index of the pressure of `cell` within the "p" split (rank-contiguous numbering of p only).
    pub fn p_split(&self, cell: u32) -> i32 {
        self.p_split_of_global(self.p_index[cell as usize])
    }

    /// The "p"-split index of a global pressure DOF (matrix or fracture: the split holds both, in
    /// the order `[p | pf]` of each rank), or -1 for any other DOF.
    pub fn p_split_of_global(&self, g: i32) -> i32 {
        if g < 0 || !self.fields.pressure {
            return -1;
        }
        let g = g as usize;
        let r = self.rank_offset.partition_point(|&o| o <= g) - 1;
        if g < self.rank_offset[r] + self.counts[r].0 || g >= self.rank_offset[r + 1] {
            return -1;
        }
        let before = self.p_split_first(r);
        (before + g - self.rank_offset[r] - self.counts[r].0) as i32
    }

    /// The first "p"-split index of `rank` (matrix and fracture pressures of the ranks before it).
    pub fn p_split_first(&self, rank: usize) -> usize {
        (0..rank).map(|k| self.counts[k].1 + self.nf_rank[k]).sum()
    }

    /// Global index of the pressure of fracture cell `f`.
    #[inline]
    pub fn pf(&self, f: u32) -> i32 {
        self.pf_index[f as usize]
    }

    /// Number of fracture pressures (global).
    pub fn num_fracture_dofs(&self) -> usize {
        self.pf_index.len()
    }

    /// The owned fracture-pressure range `[first, first + n)` of `rank`.
    pub fn pf_range(&self, rank: usize) -> (usize, usize) {
        (
            self.rank_offset[rank] + self.counts[rank].0 + self.counts[rank].1,
            self.nf_rank[rank],
        )
    }

    /// The owned p range `(first, count)` of the rank whose owned range is `range`.
    pub fn p_range_of(&self, range: (usize, usize)) -> (usize, usize) {
        self.p_range(self.rank_of_range(range))
    }

    /// The owned fracture-pressure range `(first, count)` of the rank whose owned range is `range`.
    pub fn pf_range_of(&self, range: (usize, usize)) -> (usize, usize) {
        self.pf_range(self.rank_of_range(range))
    }

    fn rank_of_range(&self, range: (usize, usize)) -> usize {
        self.rank_offset
            .iter()
            .position(|&o| o == range.0)
            .unwrap_or(0)
            .min(self.rank_offset.len() - 2)
    }

    /// Global counts per field.
    pub fn field_counts(&self) -> (usize, usize) {
        self.counts
            .iter()
            .fold((0, 0), |a, c| (a.0 + c.0, a.1 + c.1))
    }

    /// The owned u range `[first, first + n)` of `rank` (contiguous, x/y interleaved).
    pub fn u_range(&self, rank: usize) -> (usize, usize) {
        (self.rank_offset[rank], self.counts[rank].0)
    }

    /// The owned p range `[first, first + n)` of `rank`.
    pub fn p_range(&self, rank: usize) -> (usize, usize) {
        (
            self.rank_offset[rank] + self.counts[rank].0,
            self.counts[rank].1,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Mesh;

    #[test]
    fn numbering_is_a_permutation_with_rank_blocks() {
        let mut m = Mesh::default();
        for i in 0..=4 {
            m.points.push([i as f64, 0.0]);
            m.points.push([i as f64, 1.0]);
        }
        for i in 0..4u32 {
            m.triangles.push([2 * i, 2 * i + 2, 2 * i + 3]);
            m.triangles.push([2 * i, 2 * i + 3, 2 * i + 1]);
        }
        let owner = vec![0, 0, 0, 0, 1, 1, 1, 1];
        let part = Partition::from_cell_owner(&m, 2, owner);
        let d = DofMap::new(
            &part,
            Fields {
                displacement: true,
                pressure: true,
            },
        );
        assert_eq!(d.global_size(), 2 * 10 + 8);
        let mut seen = vec![false; d.global_size()];
        for v in 0..10 {
            for c in 0..2 {
                let g = d.u(v, c) as usize;
                let o = part.node_owner[v as usize] as usize;
                assert!(g >= d.range(o).0 && g < d.range(o).1);
                assert!(!seen[g]);
                seen[g] = true;
            }
        }
        for c in 0..8 {
            let g = d.p(c) as usize;
            assert!(!seen[g]);
            seen[g] = true;
        }
        assert!(seen.iter().all(|&s| s));
        let d2 = DofMap::new(
            &part,
            Fields {
                displacement: true,
                pressure: false,
            },
        );
        assert_eq!(d2.global_size(), 20);
        assert_eq!(d2.field_counts(), (20, 0));
    }
}
