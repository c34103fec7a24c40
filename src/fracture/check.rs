//! Independent consistency checks of a [`FractureTopology`] (used by tests and debug runs).

use super::{key, FractureTopology};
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
    let n_nodes = mesh.points.len();
    let n_cells = mesh.triangles.len();
    let nc = topo.copy_node.len();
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

    // Corners.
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

    // Edges of the mesh.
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
    let is_tip = |v: NodeId| frac_count[v as usize] == 1 && bdry_count[v as usize] == 0;
    for (k, v) in &edges {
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
        if frac.contains(k) {
            if p1 == p2 && !(is_tip(k.0) && is_tip(k.1)) {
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

    // Sectors around each node, by a search over the node's triangles.
    let mut node_cells: Vec<Vec<CellId>> = vec![Vec::new(); n_nodes];
    for (c, t) in mesh.triangles.iter().enumerate() {
        for &v in t {
            node_cells[v as usize].push(c as CellId);
        }
    }
    for node in 0..n_nodes {
        let around = &node_cells[node];
        if around.is_empty() {
            continue;
        }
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
                    if frac.contains(&e) {
                        continue;
                    }
                    for &nb in &edges[&e] {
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
        let copies = topo.num_copies_of(node as NodeId);
        if copies != n_comp {
            return Err(format!(
                "node {node} at {:?} has {copies} copies but {n_comp} sectors",
                mesh.points[node]
            ));
        }
        let k = frac_count[node];
        let b = bdry_count[node];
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

    // Fracture cells.
    for (i, f) in topo.cells.iter().enumerate() {
        let [a, b] = f.nodes;
        let Some(inc) = edges.get(&key(a, b)) else {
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
            if is_tip(v) != same {
                return Err(format!(
                    "fracture cell {i}: node {v} ({}) has + copy {} and - copy {}",
                    if is_tip(v) { "a tip" } else { "not a tip" },
                    fc[0][e],
                    fc[1][e]
                ));
            }
        }
    }

    // Node lists.
    let mut cells_at: Vec<Vec<u32>> = vec![Vec::new(); n_nodes];
    for (i, f) in topo.cells.iter().enumerate() {
        for &v in &f.nodes {
            cells_at[v as usize].push(i as u32);
        }
    }
    let tips: Vec<NodeId> = (0..n_nodes as NodeId).filter(|&v| is_tip(v)).collect();
    if tips != topo.tips {
        return Err(format!("tips {:?} != expected {tips:?}", topo.tips));
    }
    let ends: Vec<NodeId> = (0..n_nodes as NodeId)
        .filter(|&v| frac_count[v as usize] > 0 && bdry_count[v as usize] > 0)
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
