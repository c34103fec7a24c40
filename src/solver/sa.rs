//! The aggregates and tentative prolongators of PC type `fpsa` (`src/petsc/c/sa_pc.c`): smoothed
//! aggregation multigrid for the displacement block whose aggregates follow the mesh graph of the
//! split-node displacement field instead of the matrix graph.
//!
//! Why: on a fracture with a stiff normal spring and free sliding, `kn (n . (u_a - u_b))^2`, the
//! matrix couples the two copies of a fracture node as strongly as neighbours in the rock, so AMG
//! built from the matrix (hypre BoomerAMG, PETSc GAMG) puts both faces into one coarse unknown and
//! cannot represent the sliding jump: 42 to 71 CG iterations on the mechanics of
//! `cases/four-fractures-conductive.toml` from 10k to 160k triangles, growing with the mesh. The
//! copies share no triangle, so aggregates of the mesh graph never straddle a fracture: every level
//! represents a jump, and the springs enter the coarse operators through the Galerkin products.
//! Measured in docs/performance.md ("Fracture-aware smoothed aggregation").
//!
//! Built once per run from the mesh (independent of the matrix values): level 0's points are the
//! owned node copies (two unknowns each, in the numbering of the "u" unknowns) with the rigid-body
//! modes (two translations and the rotation) as near-null space; each level is aggregated greedily
//! (the three passes of standard aggregation), and the tentative prolongator is the orthonormal basis
//! of the near-null space on each aggregate (QR), whose R factor is the next level's near-null space.
//! Aggregates stay on their rank. The PC smooths the prolongators with the matrix at set-up.

use crate::dof::DofMap;
use crate::partition::Partition;
use crate::petsc::{self, Int, Mat};
use mpi::topology::SimpleCommunicator;

/// The points of one level: the unknowns of each point (local indices of the level) with their
/// near-null-space rows, and the point graph (CSR, symmetric, no self-loops).
#[derive(Debug, Clone)]
pub struct Level {
    pub dof_ptr: Vec<usize>,
    pub dofs: Vec<usize>,
    /// One row of the near-null space per unknown, in the order of `dofs`.
    pub b: Vec<[f64; 3]>,
    pub adj_ptr: Vec<usize>,
    pub adj: Vec<u32>,
}

impl Level {
    pub fn num_points(&self) -> usize {
        self.dof_ptr.len() - 1
    }
    pub fn num_dofs(&self) -> usize {
        self.dofs.len()
    }
    fn neighbours(&self, i: usize) -> &[u32] {
        &self.adj[self.adj_ptr[i]..self.adj_ptr[i + 1]]
    }
}

/// A symmetric CSR graph of `n` points from undirected edges (duplicates and loops dropped).
pub fn graph_from_edges(n: usize, edges: Vec<(u32, u32)>) -> (Vec<usize>, Vec<u32>) {
    // Bucket both directions by their first point (counting sort), then sort and deduplicate each
    // point's short list: linear in the edges, where one global sort of 12M pairs at 1M triangles
    // took most of the set-up.
    let mut start = vec![0usize; n + 1];
    for &(a, b) in &edges {
        if a != b {
            start[a as usize + 1] += 1;
            start[b as usize + 1] += 1;
        }
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut raw = vec![0u32; start[n]];
    for &(a, b) in &edges {
        if a != b {
            raw[fill[a as usize]] = b;
            fill[a as usize] += 1;
            raw[fill[b as usize]] = a;
            fill[b as usize] += 1;
        }
    }
    drop(edges);
    let mut ptr = vec![0usize; n + 1];
    let mut adj = Vec::with_capacity(raw.len() / 2 + 1);
    for i in 0..n {
        let list = &mut raw[start[i]..start[i + 1]];
        list.sort_unstable();
        let mut last = u32::MAX;
        for &j in list.iter() {
            if j != last {
                adj.push(j);
                last = j;
            }
        }
        ptr[i + 1] = adj.len();
    }
    (ptr, adj)
}

/// Greedy aggregation of a graph (the three passes of standard aggregation): (1) a point whose
/// neighbours are all free starts an aggregate with them; (2) a free point joins the aggregate of a
/// neighbour from pass 1; (3) a point still free starts an aggregate with its free neighbours.
/// Returns the aggregate of every point and the number of aggregates.
pub fn aggregate(adj_ptr: &[usize], adj: &[u32]) -> (Vec<u32>, usize) {
    const FREE: u32 = u32::MAX;
    let n = adj_ptr.len() - 1;
    let nb = |i: usize| &adj[adj_ptr[i]..adj_ptr[i + 1]];
    let mut agg = vec![FREE; n];
    let mut count = 0u32;
    for i in 0..n {
        if agg[i] != FREE || nb(i).is_empty() || nb(i).iter().any(|&j| agg[j as usize] != FREE) {
            continue;
        }
        agg[i] = count;
        for &j in nb(i) {
            agg[j as usize] = count;
        }
        count += 1;
    }
    let pass1 = agg.clone();
    for (i, a) in agg.iter_mut().enumerate() {
        if *a == FREE {
            if let Some(&j) = nb(i).iter().find(|&&j| pass1[j as usize] != FREE) {
                *a = pass1[j as usize];
            }
        }
    }
    for i in 0..n {
        if agg[i] != FREE {
            continue;
        }
        agg[i] = count;
        for &j in nb(i) {
            if agg[j as usize] == FREE {
                agg[j as usize] = count;
            }
        }
        count += 1;
    }
    (agg, count as usize)
}

/// The tentative prolongator of `level` for aggregation `agg` (`n_agg` aggregates): per aggregate,
/// an orthonormal basis Q of its near-null-space rows (modified Gram-Schmidt, twice; columns that
/// are dependent to 1e-10 are dropped) and R = Q^T B. Returns the rows of T, one per local unknown
/// of the level (its first local coarse column and its values in consecutive columns from there:
/// the columns of its aggregate), and the coarse level (points = aggregates, whose unknowns are
/// the columns, `coarse.dof_ptr[a]..coarse.dof_ptr[a + 1]`; near-null space = R; graph from the
/// level's graph).
pub fn tentative(level: &Level, agg: &[u32], n_agg: usize) -> (Vec<(usize, Vec<f64>)>, Level) {
    // Unknowns of each aggregate, in point order.
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); n_agg];
    for p in 0..level.num_points() {
        members[agg[p] as usize].push(p);
    }
    let mut rows: Vec<(usize, Vec<f64>)> = vec![(0, Vec::new()); level.num_dofs()];
    let mut dof_ptr = vec![0usize];
    let mut b_coarse: Vec<[f64; 3]> = Vec::new();
    for pts in &members {
        let slots: Vec<usize> = pts
            .iter()
            .flat_map(|&p| level.dof_ptr[p]..level.dof_ptr[p + 1])
            .collect();
        let m = slots.len();
        let mut q: Vec<Vec<f64>> = Vec::new();
        for j in 0..3 {
            let orig: Vec<f64> = slots.iter().map(|&s| level.b[s][j]).collect();
            let onorm = orig.iter().map(|x| x * x).sum::<f64>().sqrt();
            let mut v = orig;
            for _ in 0..2 {
                for qk in &q {
                    let d: f64 = qk.iter().zip(&v).map(|(x, y)| x * y).sum();
                    v.iter_mut().zip(qk).for_each(|(x, y)| *x -= d * y);
                }
            }
            let nrm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            if onorm > 0.0 && nrm > 1e-10 * onorm {
                v.iter_mut().for_each(|x| *x /= nrm);
                q.push(v);
            }
        }
        let first = dof_ptr.last().copied().unwrap_or(0);
        for (i, &s) in slots.iter().enumerate() {
            rows[level.dofs[s]] = (first, q.iter().map(|qk| qk[i]).collect());
        }
        for qk in &q {
            let mut row = [0.0; 3];
            for (j, rj) in row.iter_mut().enumerate() {
                *rj = (0..m).map(|i| qk[i] * level.b[slots[i]][j]).sum();
            }
            b_coarse.push(row);
        }
        dof_ptr.push(first + q.len());
    }
    let mut edges = Vec::new();
    for p in 0..level.num_points() {
        for &q in level.neighbours(p) {
            let (a, b) = (agg[p], agg[q as usize]);
            if a < b {
                edges.push((a, b));
            }
        }
    }
    let (adj_ptr, adj) = graph_from_edges(n_agg, edges);
    let nc = dof_ptr.last().copied().unwrap_or(0);
    let coarse = Level {
        dof_ptr,
        dofs: (0..nc).collect(),
        b: b_coarse,
        adj_ptr,
        adj,
    };
    (rows, coarse)
}

/// Level 0: the owned node copies of the split `mesh` whose two unknowns are owned u unknowns,
/// with the rigid-body modes about `center`; any other local u unknown (a plate's) is a point of
/// its own with a translation row. Edges: node pairs of a triangle.
pub fn finest_level(
    mesh: &crate::mesh::Mesh,
    dofs: &DofMap,
    part: &Partition,
    rank: usize,
    center: [f64; 2],
) -> Level {
    let (u_first, u_count) = dofs.u_range(rank);
    let mut point_of = vec![u32::MAX; mesh.num_nodes()];
    let mut covered = vec![false; u_count];
    let mut dof_ptr = vec![0usize];
    let mut list = Vec::new();
    let mut b = Vec::new();
    for v in part.owned_nodes(rank) {
        let (gx, gy) = (dofs.u(v, 0), dofs.u(v, 1));
        if gx < 0 || gy != gx + 1 || (gx as usize) < u_first || gy as usize >= u_first + u_count {
            continue;
        }
        let l = gx as usize - u_first;
        point_of[v as usize] = (dof_ptr.len() - 1) as u32;
        let [x, y] = mesh.points[v as usize];
        let (x, y) = (x - center[0], y - center[1]);
        list.extend([l, l + 1]);
        b.push([1.0, 0.0, -y]);
        b.push([0.0, 1.0, x]);
        covered[l] = true;
        covered[l + 1] = true;
        dof_ptr.push(list.len());
    }
    let mut edges = Vec::new();
    for t in &mesh.triangles {
        for i in 0..3 {
            let (a, c) = (point_of[t[i] as usize], point_of[t[(i + 1) % 3] as usize]);
            if a != u32::MAX && c != u32::MAX {
                edges.push((a, c));
            }
        }
    }
    for (l, _) in covered.iter().enumerate().filter(|(_, c)| !**c) {
        list.push(l);
        b.push(if l % 2 == 0 {
            [1.0, 0.0, 0.0]
        } else {
            [0.0, 1.0, 0.0]
        });
        dof_ptr.push(list.len());
    }
    let n = dof_ptr.len() - 1;
    let (adj_ptr, adj) = graph_from_edges(n, edges);
    Level {
        dof_ptr,
        dofs: list,
        b,
        adj_ptr,
        adj,
    }
}

/// `-fp_fracture_sa` (default 1): whether scenes with split-node fractures and mechanics take the
/// fpsa recipes (`mechanics-sa`, `poro-fieldsplit-sa`) as their default; 0 keeps BoomerAMG
/// (`mechanics-amg`, `poro-fieldsplit`).
pub fn enabled() -> Result<bool, String> {
    const KEY: &str = "-fp_fracture_sa";
    let hint = format!(
        "{KEY} 0 (BoomerAMG on the displacements) or {KEY} 1 (fracture-aware smoothed aggregation, the default for scenes with fractures)"
    );
    super::option_switch(KEY, true, &hint)
}

/// `-fp_sa_max_coarse N` (default 400): stop coarsening when the level has at most N unknowns in
/// all; `-fp_sa_max_levels L` (default 12).
pub fn limits() -> Result<(usize, usize), String> {
    Ok((
        super::option_usize("-fp_sa_max_coarse", 400, 1)?,
        super::option_usize("-fp_sa_max_levels", 12, 2)?,
    ))
}

/// Builds, within the limits of [`limits`], the tentative prolongators of the owned u unknowns
/// (numbering of the "u" split: each rank's owned u unknowns, contiguous, in rank order) and hands
/// them to the `fpsa` PC type. Returns the global number of unknowns per level, finest first.
pub fn install(
    world: &SimpleCommunicator,
    mesh: &crate::mesh::Mesh,
    dofs: &DofMap,
    part: &Partition,
    (max_coarse, max_levels): (usize, usize),
) -> Result<Vec<usize>, String> {
    use mpi::collective::CommunicatorCollectives;
    use mpi::topology::Communicator;
    let pe = |e: petsc::PetscError| e.to_string();
    let rank = world.rank() as usize;
    let size = world.size() as usize;
    let (lo, hi) = mesh.bounding_box();
    let center = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
    let mut level = finest_level(mesh, dofs, part, rank, center);
    let gather = |n: usize| -> Vec<usize> {
        let mut all = vec![0u64; size];
        world.all_gather_into(&(n as u64), &mut all[..]);
        all.into_iter().map(|x| x as usize).collect()
    };
    let mut counts = gather(level.num_dofs());
    let mut sizes = vec![counts.iter().sum::<usize>()];
    let mut mats = Vec::new();
    while sizes.last().copied().unwrap_or(0) > max_coarse && sizes.len() < max_levels {
        let (agg, n_agg) = aggregate(&level.adj_ptr, &level.adj);
        let points_before: usize = gather(level.num_points()).iter().sum();
        let points_after: usize = gather(n_agg).iter().sum();
        if points_after == points_before {
            break;
        }
        let (rows, coarse) = tentative(&level, &agg, n_agg);
        let ccounts = gather(coarse.num_dofs());
        let row0: usize = counts[..rank].iter().sum();
        let col0: usize = ccounts[..rank].iter().sum();
        let d_nnz: Vec<Int> = rows.iter().map(|(_, v)| v.len() as Int).collect();
        let o_nnz = vec![0 as Int; rows.len()];
        let mut t = Mat::new_rect(world, level.num_dofs(), coarse.num_dofs(), &d_nnz, &o_nnz)
            .map_err(pe)?;
        for (i, (first, vals)) in rows.iter().enumerate() {
            if vals.is_empty() {
                continue;
            }
            let cols: Vec<Int> = (0..vals.len()).map(|k| (col0 + first + k) as Int).collect();
            t.add_values(&[(row0 + i) as Int], &cols, vals)
                .map_err(pe)?;
        }
        t.assemble().map_err(pe)?;
        mats.push(t);
        level = coarse;
        counts = ccounts;
        sizes.push(counts.iter().sum());
    }
    if mats.is_empty() {
        direct_instead(sizes[0], max_coarse)?;
        return Ok(sizes);
    }
    petsc::set_sa_tentative(&mats).map_err(pe)?;
    Ok(sizes)
}

/// The option keys through which the recipes choose PC type fpsa (mechanics-only scenes: the whole
/// operator; coupled scenes: the "u" split).
const FPSA_KEYS: [&str; 2] = ["-pc_type", "-fieldsplit_u_pc_type"];

/// What [`direct_instead`] did in this run, for `summary.solver.recipes` ([`direct_note`]).
static DIRECT_NOTE: std::sync::Mutex<Option<String>> = std::sync::Mutex::new(None);

/// A displacement field of `n` unknowns, at most `max_coarse`, has no level to coarsen: every
/// key of [`FPSA_KEYS`] that chooses fpsa chooses a direct solve instead (LU by MUMPS, as
/// `mechanics-direct.opts`; the solver type is a default the user's options override), and
/// [`direct_note`] says so. Fails only when fpsa is chosen through some other key.
fn direct_instead(n: usize, max_coarse: usize) -> Result<(), String> {
    let pe = |e: petsc::PetscError| e.to_string();
    let mut replaced = Vec::new();
    for key in FPSA_KEYS {
        if petsc::Options::get_string(key).map_err(pe)?.as_deref() == Some("fpsa") {
            petsc::Options::set(key, "lu").map_err(pe)?;
            let prefix = key.trim_end_matches("pc_type");
            petsc::Options::set_default(&format!("{prefix}pc_factor_mat_solver_type"), "mumps")
                .map_err(pe)?;
            replaced.push(key);
        }
    }
    if petsc::Options::names_pc_type("fpsa").map_err(pe)? {
        return Err(format!(
            "PC type fpsa: the displacement field has {n} unknowns, at most -fp_sa_max_coarse {max_coarse}: there is nothing to coarsen; use a direct solve (-options_file petsc-options/mechanics-direct.opts) or a smaller -fp_sa_max_coarse"
        ));
    }
    let note = format!(
        "direct (LU, MUMPS) instead of fpsa ({}): {n} displacement unknowns, at most -fp_sa_max_coarse {max_coarse}, leave nothing to coarsen",
        replaced.join(", ")
    );
    *DIRECT_NOTE.lock().unwrap_or_else(|e| e.into_inner()) = Some(note);
    Ok(())
}

/// When this run's displacement field was too small for fpsa and solved directly instead, the
/// one-line explanation (for `summary.solver.recipes`, key `fpsa`); else `None`.
pub fn direct_note() -> Option<String> {
    DIRECT_NOTE
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .clone()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A path graph 0 - 1 - ... - (n-1).
    fn path(n: usize) -> (Vec<usize>, Vec<u32>) {
        graph_from_edges(n, (1..n as u32).map(|i| (i - 1, i)).collect())
    }

    #[test]
    fn graph_is_symmetric_without_loops_or_duplicates() {
        let (ptr, adj) = graph_from_edges(3, vec![(0, 1), (1, 0), (1, 1), (2, 1), (0, 1)]);
        assert_eq!(ptr, vec![0, 1, 3, 4]);
        assert_eq!(adj, vec![1, 0, 2, 1]);
    }

    #[test]
    fn aggregation_covers_every_point_with_connected_aggregates() {
        for n in [1, 2, 5, 9, 10, 31] {
            let (ptr, adj) = path(n);
            let (agg, na) = aggregate(&ptr, &adj);
            assert!(agg.iter().all(|&a| (a as usize) < na), "n = {n}");
            // Every aggregate used, and on a path each aggregate is a run of consecutive points.
            for a in 0..na as u32 {
                let pts: Vec<usize> = (0..n).filter(|&i| agg[i] == a).collect();
                assert!(!pts.is_empty());
                assert_eq!(
                    pts.last().unwrap() - pts[0] + 1,
                    pts.len(),
                    "n = {n}: {agg:?}"
                );
            }
            if n >= 9 {
                assert!(na <= n / 2, "n = {n}: {na} aggregates");
            }
        }
        // An isolated point is an aggregate of its own.
        let (ptr, adj) = graph_from_edges(3, vec![(0, 1)]);
        let (agg, na) = aggregate(&ptr, &adj);
        assert_eq!(na, 2);
        assert_ne!(agg[2], agg[0]);
    }

    /// A level of `n` points on a line (x = point index), two unknowns each, rigid-body rows.
    fn line_level(n: usize) -> Level {
        let (adj_ptr, adj) = path(n);
        let mut b = Vec::new();
        for i in 0..n {
            b.push([1.0, 0.0, 0.0]);
            b.push([0.0, 1.0, i as f64]);
        }
        Level {
            dof_ptr: (0..=n).map(|i| 2 * i).collect(),
            dofs: (0..2 * n).collect(),
            b,
            adj_ptr,
            adj,
        }
    }

    #[test]
    fn tentative_prolongator_is_orthonormal_and_reproduces_the_near_null_space() {
        let level = line_level(10);
        let (agg, na) = aggregate(&level.adj_ptr, &level.adj);
        let (rows, coarse) = tentative(&level, &agg, na);
        let nc = coarse.num_dofs();
        // Dense T from the rows; each unknown's columns are those of its aggregate.
        let mut t = vec![vec![0.0; nc]; level.num_dofs()];
        for (p, &a) in agg.iter().enumerate() {
            let cols = coarse.dof_ptr[a as usize]..coarse.dof_ptr[a as usize + 1];
            for s in level.dof_ptr[p]..level.dof_ptr[p + 1] {
                let d = level.dofs[s];
                let (first, vals) = &rows[d];
                assert_eq!(*first..first + vals.len(), cols, "unknown {d}");
                for (k, v) in vals.iter().enumerate() {
                    t[d][first + k] = *v;
                }
            }
        }
        // T^T T = I.
        for i in 0..nc {
            for j in 0..nc {
                let s: f64 = t.iter().map(|r| r[i] * r[j]).sum();
                let e = if i == j { 1.0 } else { 0.0 };
                assert!((s - e).abs() < 1e-12, "({i},{j}): {s}");
            }
        }
        // T B_coarse = B: the near-null space is reproduced exactly.
        for (d, td) in t.iter().enumerate() {
            for j in 0..3 {
                let s: f64 = (0..nc).map(|c| td[c] * coarse.b[c][j]).sum();
                assert!((s - level.b[d][j]).abs() < 1e-12, "dof {d} col {j}");
            }
        }
        // On a line the three modes span 3 columns per aggregate of two or more points.
        for a in 0..na {
            let pts = agg.iter().filter(|&&x| x as usize == a).count();
            let cols = coarse.dof_ptr[a + 1] - coarse.dof_ptr[a];
            assert_eq!(cols, if pts >= 2 { 3 } else { 2 });
        }
        // The coarse graph joins neighbouring aggregates only.
        assert_eq!(coarse.num_points(), na);
        for p in 0..na {
            for &q in coarse.neighbours(p) {
                assert_ne!(q as usize, p);
            }
        }
    }
}
