//! Independent consistency checks of a [`FractureTopology`] (used by tests and debug runs).

use super::{key, FractureCell, FractureTopology};
use crate::mesh::{CellId, Mesh, NodeId};
use std::collections::{HashMap, HashSet};

fn copy_at(mesh: &Mesh, topo: &FractureTopology, c: CellId, node: NodeId) -> Option<u32> {
    let t = mesh.triangles[c as usize];
    t.iter()
        .position(|&v| v == node)
        .map(|k| topo.corner_copy[c as usize][k])
}

/// Check `topo` against `mesh`, recomputing everything by other means. Returns the first violation:
/// - sizes; copies numbered contiguously `0..n`, node by node (`copy_node` non-decreasing and
///   consistent with `node_first_copy`); every corner's copy belongs to that corner's node; every
///   copy is used by a corner (except the single copy of a node in no triangle);
/// - the copies of each node are exactly its sectors (found by a search over the triangles around
///   the node through shared non-fracture edges), and their number follows the closed formula
///   (interior node with `k` fracture cells: `max(k, 1)`; boundary node with `2m` boundary edges:
///   `m + k`);
/// - across each interior non-fracture edge the two triangles use the same copies of both nodes;
///   across a fracture edge they do not use the same pair of copies (unless both ends are tips);
/// - each fracture cell: its nodes form a mesh edge with two triangles, which are `plus_cell` and
///   `minus_cell`; `normal` is the unit right normal of `nodes[0] -> nodes[1]` and points into the
///   `+` triangle (and away from the `-` one); `length` and `midpoint` are right;
/// - `face_copies` are the copies used by the `+`/`-` triangles; `+` and `-` copies of an end node
///   differ, except at a tip where they coincide;
/// - `tips`, `boundary_ends`, `junctions`, `node_fracture_cells` match the fracture cell counts.
pub fn check_invariants(mesh: &Mesh, topo: &FractureTopology) -> Result<(), String> {
    check_sizes(mesh, topo)?;
    check_copy_numbering(mesh, topo)?;
    check_corners(mesh, topo)?;
    let census = Census::of(mesh, topo)?;
    check_edge_copies(mesh, topo, &census)?;
    check_sectors(mesh, topo, &census)?;
    for (i, f) in topo.cells.iter().enumerate() {
        let minus = check_cell_sides(i, f, &census)?;
        check_cell_geometry(mesh, i, f, minus)?;
        check_cell_face_copies(mesh, topo, &census, i, f, minus)?;
    }
    check_node_lists(mesh, topo, &census)
}

/// The lengths of `corner_copy`, `node_first_copy` and `face_copies` against the mesh and cells.
fn check_sizes(mesh: &Mesh, topo: &FractureTopology) -> Result<(), String> {
    let n_nodes = mesh.points.len();
    let n_cells = mesh.triangles.len();
    if topo.corner_copy.len() != n_cells {
        return Err(format!(
            "corner_copy has {} entries for {n_cells} triangles",
            topo.corner_copy.len()
        ));
    }
    if topo.node_first_copy.len() != n_nodes + 1 {
        return Err(format!(
            "node_first_copy has {} entries for {n_nodes} nodes (expected n + 1)",
            topo.node_first_copy.len()
        ));
    }
    if topo.face_copies.len() != topo.cells.len() {
        return Err(format!(
            "face_copies has {} entries for {} fracture cells",
            topo.face_copies.len(),
            topo.cells.len()
        ));
    }
    Ok(())
}

/// Copies are numbered `0..num_copies` node by node: `node_first_copy` spans that range, every
/// node has at least one copy, and `copy_node` names the node each range belongs to.
fn check_copy_numbering(mesh: &Mesh, topo: &FractureTopology) -> Result<(), String> {
    let n_nodes = mesh.points.len();
    let nc = topo.copy_node.len();
    if topo.node_first_copy[0] != 0 || topo.node_first_copy[n_nodes] as usize != nc {
        return Err("node_first_copy does not span 0..num_copies".into());
    }
    for i in 0..n_nodes {
        let (s, e) = (topo.node_first_copy[i], topo.node_first_copy[i + 1]);
        if e <= s {
            return Err(format!("node {i} has no copy"));
        }
        for c in s..e {
            if topo.copy_node[c as usize] as usize != i {
                return Err(format!(
                    "copy {c} is listed for node {i} but copy_node says {}",
                    topo.copy_node[c as usize]
                ));
            }
        }
    }
    Ok(())
}

/// Every corner uses an existing copy of its own node, and every copy is used by a corner (except
/// the single copy of a node in no triangle).
fn check_corners(mesh: &Mesh, topo: &FractureTopology) -> Result<(), String> {
    let n_nodes = mesh.points.len();
    let nc = topo.copy_node.len();
    let mut used = vec![false; nc];
    let mut node_used = vec![false; n_nodes];
    for (c, t) in mesh.triangles.iter().enumerate() {
        for k in 0..3 {
            let cp = topo.corner_copy[c][k] as usize;
            if cp >= nc {
                return Err(format!("corner ({c}, {k}) uses copy {cp} >= {nc}"));
            }
            if topo.copy_node[cp] != t[k] {
                return Err(format!(
                    "corner ({c}, {k}) is node {} but uses copy {cp} of node {}",
                    t[k], topo.copy_node[cp]
                ));
            }
            used[cp] = true;
            node_used[t[k] as usize] = true;
        }
    }
    for (cp, &u) in used.iter().enumerate() {
        let node = topo.copy_node[cp] as usize;
        if !u && (node_used[node] || topo.num_copies_of(node as NodeId) != 1) {
            return Err(format!("copy {cp} of node {node} is used by no corner"));
        }
    }
    Ok(())
}

/// What the checks recompute from the mesh and the fracture cells' nodes alone.
struct Census {
    /// The triangles on each mesh edge (sorted node pair).
    edges: HashMap<(NodeId, NodeId), Vec<CellId>>,
    /// The mesh edges of the fracture cells.
    frac: HashSet<(NodeId, NodeId)>,
    /// Per node: the number of fracture cells ending there.
    frac_count: Vec<usize>,
    /// Per node: the number of boundary edges (edges with one triangle) ending there.
    bdry_count: Vec<usize>,
}

impl Census {
    /// The census of `mesh` and the cells of `topo`; errors when two fracture cells are one edge
    /// or a fracture cell names a node out of range.
    fn of(mesh: &Mesh, topo: &FractureTopology) -> Result<Census, String> {
        let n_nodes = mesh.points.len();
        let mut edges: HashMap<(NodeId, NodeId), Vec<CellId>> = HashMap::new();
        for (c, t) in mesh.triangles.iter().enumerate() {
            for j in 0..3 {
                edges
                    .entry(key(t[j], t[(j + 1) % 3]))
                    .or_default()
                    .push(c as CellId);
            }
        }
        let frac: HashSet<(NodeId, NodeId)> = topo
            .cells
            .iter()
            .map(|f| key(f.nodes[0], f.nodes[1]))
            .collect();
        if frac.len() != topo.cells.len() {
            return Err("two fracture cells are the same mesh edge".into());
        }
        let mut frac_count = vec![0usize; n_nodes];
        for f in &topo.cells {
            for &v in &f.nodes {
                if v as usize >= n_nodes {
                    return Err(format!("fracture cell node {v} out of range"));
                }
                frac_count[v as usize] += 1;
            }
        }
        let mut bdry_count = vec![0usize; n_nodes];
        for (k, v) in &edges {
            if v.len() == 1 {
                bdry_count[k.0 as usize] += 1;
                bdry_count[k.1 as usize] += 1;
            }
        }
        Ok(Census {
            edges,
            frac,
            frac_count,
            bdry_count,
        })
    }

    /// A tip: one fracture cell and no boundary edge at node `v`.
    fn is_tip(&self, v: NodeId) -> bool {
        self.frac_count[v as usize] == 1 && self.bdry_count[v as usize] == 0
    }
}

/// Across each interior non-fracture edge the two triangles use the same copies of both nodes;
/// across a fracture edge not the same pair (unless both ends are tips).
fn check_edge_copies(mesh: &Mesh, topo: &FractureTopology, census: &Census) -> Result<(), String> {
    for (k, v) in &census.edges {
        if v.len() != 2 {
            continue;
        }
        let (c1, c2) = (v[0], v[1]);
        let pair = |c| {
            (
                copy_at(mesh, topo, c, k.0).unwrap(),
                copy_at(mesh, topo, c, k.1).unwrap(),
            )
        };
        let (p1, p2) = (pair(c1), pair(c2));
        if census.frac.contains(k) {
            if p1 == p2 && !(census.is_tip(k.0) && census.is_tip(k.1)) {
                return Err(format!(
                    "triangles {c1} and {c2} use the same copies {p1:?} across fracture edge {k:?}: connected across the fracture"
                ));
            }
        } else if p1 != p2 {
            return Err(format!(
                "triangles {c1} and {c2} use different copies ({p1:?} vs {p2:?}) across the non-fracture edge {k:?}"
            ));
        }
    }
    Ok(())
}

/// The sectors around `node`: for each triangle of `around` (the triangles at `node`) the index of
/// its sector, found by a search through shared non-fracture edges; and the number of sectors.
fn node_sectors(
    mesh: &Mesh,
    census: &Census,
    node: usize,
    around: &[CellId],
) -> (Vec<usize>, usize) {
    let mut comp = vec![usize::MAX; around.len()];
    let mut n_comp = 0;
    for s in 0..around.len() {
        if comp[s] != usize::MAX {
            continue;
        }
        comp[s] = n_comp;
        let mut stack = vec![s];
        while let Some(i) = stack.pop() {
            let t = mesh.triangles[around[i] as usize];
            for &w in &t {
                if w as usize == node {
                    continue;
                }
                let e = key(node as NodeId, w);
                if census.frac.contains(&e) {
                    continue;
                }
                for &nb in &census.edges[&e] {
                    let j = around.iter().position(|&x| x == nb).unwrap();
                    if comp[j] == usize::MAX {
                        comp[j] = n_comp;
                        stack.push(j);
                    }
                }
            }
        }
        n_comp += 1;
    }
    (comp, n_comp)
}

/// The copies of each node are exactly its sectors: as many copies as sectors (and as the closed
/// formula says), one copy per sector, and no copy in two sectors.
fn check_sectors(mesh: &Mesh, topo: &FractureTopology, census: &Census) -> Result<(), String> {
    let n_nodes = mesh.points.len();
    let mut node_cells: Vec<Vec<CellId>> = vec![Vec::new(); n_nodes];
    for (c, t) in mesh.triangles.iter().enumerate() {
        for &v in t {
            node_cells[v as usize].push(c as CellId);
        }
    }
    for (node, around) in node_cells.iter().enumerate() {
        if around.is_empty() {
            continue;
        }
        let (comp, n_comp) = node_sectors(mesh, census, node, around);
        let copies = topo.num_copies_of(node as NodeId);
        if copies != n_comp {
            return Err(format!(
                "node {node} at {:?} has {copies} copies but {n_comp} sectors",
                mesh.points[node]
            ));
        }
        let k = census.frac_count[node];
        let b = census.bdry_count[node];
        let expected = if b == 0 { k.max(1) } else { b / 2 + k };
        if b % 2 == 0 && copies != expected {
            return Err(format!(
                "node {node} at {:?} ({k} fracture cells, {b} boundary edges) has {copies} copies; expected {expected}",
                mesh.points[node]
            ));
        }
        // Same sector <=> same copy.
        let mut copy_of_comp: Vec<Option<u32>> = vec![None; n_comp];
        let mut seen = HashSet::new();
        for (i, &c) in around.iter().enumerate() {
            let cp = copy_at(mesh, topo, c, node as NodeId).unwrap();
            match copy_of_comp[comp[i]] {
                None => {
                    if !seen.insert(cp) {
                        return Err(format!("node {node}: two sectors share copy {cp}"));
                    }
                    copy_of_comp[comp[i]] = Some(cp);
                }
                Some(x) if x != cp => {
                    return Err(format!(
                        "node {node}: one sector uses two copies ({x}, {cp})"
                    ));
                }
                _ => {}
            }
        }
    }
    Ok(())
}

/// Fracture cell `i` is a mesh edge with two triangles, which are its `+` and `-` cells. Returns
/// the `-` cell.
fn check_cell_sides(i: usize, f: &FractureCell, census: &Census) -> Result<CellId, String> {
    let [a, b] = f.nodes;
    let Some(inc) = census.edges.get(&key(a, b)) else {
        return Err(format!(
            "fracture cell {i} {:?} is not a mesh edge",
            f.nodes
        ));
    };
    let Some(minus) = f.minus_cell else {
        return Err(format!("fracture cell {i} has no - cell"));
    };
    if inc.len() != 2
        || !inc.contains(&f.plus_cell)
        || !inc.contains(&minus)
        || f.plus_cell == minus
    {
        return Err(format!(
            "fracture cell {i}: + cell {} and - cell {minus} are not the two triangles {inc:?} of its edge",
            f.plus_cell
        ));
    }
    Ok(minus)
}

/// Fracture cell `i` (`-` cell `minus`): its length and midpoint, and its normal is the unit right
/// normal of `nodes[0] -> nodes[1]`, pointing from the `-` cell into the `+` cell.
fn check_cell_geometry(
    mesh: &Mesh,
    i: usize,
    f: &FractureCell,
    minus: CellId,
) -> Result<(), String> {
    let [a, b] = f.nodes;
    let (pa, pb) = (mesh.points[a as usize], mesh.points[b as usize]);
    let d = [pb[0] - pa[0], pb[1] - pa[1]];
    let len = d[0].hypot(d[1]);
    let tol = 1e-12 * len.max(f64::MIN_POSITIVE);
    if (f.length - len).abs() > tol {
        return Err(format!("fracture cell {i}: length {} != {len}", f.length));
    }
    let mid = [0.5 * (pa[0] + pb[0]), 0.5 * (pa[1] + pb[1])];
    if (f.midpoint[0] - mid[0]).hypot(f.midpoint[1] - mid[1]) > tol {
        return Err(format!(
            "fracture cell {i}: midpoint {:?} != {mid:?}",
            f.midpoint
        ));
    }
    let n = f.normal;
    if (n[0].hypot(n[1]) - 1.0).abs() > 1e-12
        || (n[0] - d[1] / len).abs() > 1e-12
        || (n[1] + d[0] / len).abs() > 1e-12
    {
        return Err(format!(
            "fracture cell {i}: normal {n:?} is not the unit right normal of {d:?}"
        ));
    }
    let side = |c| {
        let g = mesh.centroid(c);
        (g[0] - mid[0]) * n[0] + (g[1] - mid[1]) * n[1]
    };
    if side(f.plus_cell) <= 0.0 || side(minus) >= 0.0 {
        return Err(format!(
            "fracture cell {i}: normal does not point from the - cell {minus} to the + cell {}",
            f.plus_cell
        ));
    }
    Ok(())
}

/// The face copies of fracture cell `i` (`-` cell `minus`) are the copies its `+` and `-` cells
/// use, and the `+` and `-` copies of an end node coincide exactly at a tip.
fn check_cell_face_copies(
    mesh: &Mesh,
    topo: &FractureTopology,
    census: &Census,
    i: usize,
    f: &FractureCell,
    minus: CellId,
) -> Result<(), String> {
    let fc = topo.face_copies[i];
    for (s, c) in [(0, f.plus_cell), (1, minus)] {
        for (e, &v) in f.nodes.iter().enumerate() {
            if copy_at(mesh, topo, c, v) != Some(fc[s][e]) {
                return Err(format!(
                    "fracture cell {i}: face copy [{s}][{e}] = {} is not the copy of node {v} in cell {c}",
                    fc[s][e]
                ));
            }
        }
    }
    for (e, &v) in f.nodes.iter().enumerate() {
        let same = fc[0][e] == fc[1][e];
        if census.is_tip(v) != same {
            return Err(format!(
                "fracture cell {i}: node {v} ({}) has + copy {} and - copy {}",
                if census.is_tip(v) {
                    "a tip"
                } else {
                    "not a tip"
                },
                fc[0][e],
                fc[1][e]
            ));
        }
    }
    Ok(())
}

/// `tips`, `boundary_ends`, `junctions` and `node_fracture_cells` match the fracture cells at
/// each node.
fn check_node_lists(mesh: &Mesh, topo: &FractureTopology, census: &Census) -> Result<(), String> {
    let n_nodes = mesh.points.len();
    let mut cells_at: Vec<Vec<u32>> = vec![Vec::new(); n_nodes];
    for (i, f) in topo.cells.iter().enumerate() {
        for &v in &f.nodes {
            cells_at[v as usize].push(i as u32);
        }
    }
    let tips: Vec<NodeId> = (0..n_nodes as NodeId)
        .filter(|&v| census.is_tip(v))
        .collect();
    if tips != topo.tips {
        return Err(format!("tips {:?} != expected {tips:?}", topo.tips));
    }
    let ends: Vec<NodeId> = (0..n_nodes as NodeId)
        .filter(|&v| census.frac_count[v as usize] > 0 && census.bdry_count[v as usize] > 0)
        .collect();
    if ends != topo.boundary_ends {
        return Err(format!(
            "boundary_ends {:?} != expected {ends:?}",
            topo.boundary_ends
        ));
    }
    let list = |min: usize| -> Vec<(NodeId, Vec<u32>)> {
        cells_at
            .iter()
            .enumerate()
            .filter(|(_, c)| c.len() >= min)
            .map(|(v, c)| (v as NodeId, c.clone()))
            .collect()
    };
    if list(3) != topo.junctions {
        return Err("junctions do not match the fracture cells at nodes".into());
    }
    if list(2) != topo.node_fracture_cells {
        return Err("node_fracture_cells do not match the fracture cells at nodes".into());
    }
    Ok(())
}

/// Check that every fracture cell of fracture `k` lies on `segments[k]`: both end points within
/// `1e-12 * L` of the segment's line (`|cross| <= 1e-12 L²`) and between its end points; so
/// consecutive pieces of one fracture are collinear. For straight fractures only (the mesher's
/// `extra_segments`); Gmsh physical curves may be polylines.
pub fn check_on_segments(
    mesh: &Mesh,
    topo: &FractureTopology,
    segments: &[[[f64; 2]; 2]],
) -> Result<(), String> {
    for (i, f) in topo.cells.iter().enumerate() {
        let Some(seg) = segments.get(f.fracture as usize) else {
            return Err(format!(
                "fracture cell {i}: fracture {} but only {} segments",
                f.fracture,
                segments.len()
            ));
        };
        let d = [seg[1][0] - seg[0][0], seg[1][1] - seg[0][1]];
        let l2 = d[0] * d[0] + d[1] * d[1];
        for &v in &f.nodes {
            let p = mesh.points[v as usize];
            let r = [p[0] - seg[0][0], p[1] - seg[0][1]];
            let cross = d[0] * r[1] - d[1] * r[0];
            let t = (d[0] * r[0] + d[1] * r[1]) / l2;
            if cross.abs() > 1e-12 * l2 || !(-1e-12..=1.0 + 1e-12).contains(&t) {
                return Err(format!(
                    "fracture cell {i}: node {v} at {p:?} is not on segment {} {seg:?} (cross {cross:e}, t {t})",
                    f.fracture
                ));
            }
        }
    }
    Ok(())
}
