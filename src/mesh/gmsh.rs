//! Gmsh MSH 4.1 import (ASCII or binary, parsed with `mshio`).
//!
//! - 3-node triangles (type 2) become cells, oriented counter-clockwise;
//! - 2-node lines (type 1) in a physical curve group tag mesh edges: a line on the boundary (edge
//!   of one triangle) gives the part of that boundary edge, an interior line (edge of two
//!   triangles) goes to [`Mesh::interior_lines`];
//! - `part_names` are the names of all physical groups of dimension 1, ordered by physical tag
//!   (an unnamed group is called by its tag number, as Gmsh does);
//! - point elements (type 15) are ignored; other element types are an error;
//! - every boundary edge of the triangulation must be covered by a tagged line.
//!
//! Coordinates are taken as metres; the z coordinate must be 0 (2D meshes only). Nodes not used by
//! any triangle are dropped; the remaining nodes keep the file order, and so do the triangles.
//! With dense node tags, `mshio` does not keep the tags, so the nodes are assumed to be numbered
//! consecutively in file order (as Gmsh writes them).

use super::mesher::MeshError;
use super::{BoundaryEdge, Mesh, NodeId};
use mshio::mshfile::ElementType;
use std::collections::{BTreeMap, HashMap};
use std::panic::AssertUnwindSafe;
use std::path::Path;

/// Read a Gmsh MSH 4.1 file (ASCII or binary) into a [`Mesh`].
pub fn read_msh(path: &Path) -> Result<Mesh, MeshError> {
    let bytes = std::fs::read(path).map_err(|source| MeshError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_msh(&bytes, path)
}

/// Parse the contents of a MSH 4.1 file; `path` is used in error messages only.
pub fn parse_msh(bytes: &[u8], path: &Path) -> Result<Mesh, MeshError> {
    let msh_err = |msg: String| MeshError::Msh {
        path: path.to_path_buf(),
        msg,
    };
    let names = physical_names(bytes).map_err(|m| MeshError::MshParse {
        path: path.to_path_buf(),
        msg: m,
    })?;
    let parsed = std::panic::catch_unwind(AssertUnwindSafe(|| {
        mshio::parse_msh_bytes(bytes).map_err(|e| e.to_string())
    }))
    .unwrap_or_else(|_| Err("the MSH parser failed (unsupported data sizes?)".into()));
    let msh = parsed.map_err(|msg| MeshError::MshParse {
        path: path.to_path_buf(),
        msg,
    })?;
    let groups = PhysicalCurves::of(&msh, &names);
    let (node_xy, node_of_tag) = read_nodes(&msh, &msh_err)?;
    let (tris, lines) = read_elements(&msh, &groups, &node_of_tag, &msh_err)?;
    let (points, triangles, new_id) = used_triangles(&node_xy, &tris, &msh_err)?;
    let edge_cells = edge_cells(&points, &triangles, &msh_err)?;
    let (line_group, interior_lines) =
        tagged_lines(&lines, &new_id, &edge_cells, &groups.index, &msh_err)?;
    let boundary_edges = boundary_edges(&points, &triangles, &edge_cells, &line_group, &msh_err)?;
    Ok(Mesh {
        points,
        triangles,
        boundary_edges,
        part_names: groups.part_names,
        interior_lines,
        constraint_edges: Vec::new(),
    })
}

/// The error of a MSH file's content.
type MshErr<'a> = dyn Fn(String) -> MeshError + 'a;
/// A triangle (node indices in file order) and its element tag.
type FileTriangle = ([usize; 3], u64);
/// A tagged line: (nodes, group tag, element tag, curve tag).
type FileLine = ([usize; 2], i32, u64, i32);
/// Node coordinates in file order, and the index of each node tag.
type FileNodes = (Vec<[f64; 2]>, HashMap<u64, usize>);
/// Mesh points, triangles, and the mesh node of each file node.
type UsedTriangles = (Vec<[f64; 2]>, Vec<[NodeId; 3]>, Vec<NodeId>);
/// Edge (lower node, higher node) -> (adjacent triangles, the first of them).
type EdgeCells = HashMap<(NodeId, NodeId), (u32, u32)>;

/// The key of an edge: its nodes in increasing order.
fn key(a: NodeId, b: NodeId) -> (NodeId, NodeId) {
    (a.min(b), a.max(b))
}

/// The physical groups of dimension 1 (curves): the parts of the mesh.
struct PhysicalCurves {
    /// Physical groups of each curve entity.
    curve_groups: HashMap<i32, Vec<i32>>,
    /// Group tag -> part index.
    index: HashMap<i32, u32>,
    part_names: Vec<String>,
}

impl PhysicalCurves {
    fn of(msh: &mshio::MshFile<u64, i32, f64>, names: &BTreeMap<(i32, i32), String>) -> Self {
        // Physical groups of each curve entity.
        let mut curve_groups: HashMap<i32, Vec<i32>> = HashMap::new();
        if let Some(ent) = &msh.data.entities {
            for c in &ent.curves {
                curve_groups.insert(c.tag, c.physical_tags.iter().map(|t| t.abs()).collect());
            }
        }
        // Part names: all dimension-1 physical groups, by tag.
        let mut groups: BTreeMap<i32, String> = names
            .iter()
            .filter(|((d, _), _)| *d == 1)
            .map(|((_, t), n)| (*t, n.clone()))
            .collect();
        for tags in curve_groups.values() {
            for &t in tags {
                groups.entry(t).or_insert_with(|| t.to_string());
            }
        }
        let group_index: HashMap<i32, u32> = groups
            .keys()
            .enumerate()
            .map(|(i, &t)| (t, i as u32))
            .collect();
        let part_names: Vec<String> = groups.values().cloned().collect();
        PhysicalCurves {
            curve_groups,
            index: group_index,
            part_names,
        }
    }
}

/// Nodes: their coordinates in file order and the index of each tag.
fn read_nodes(
    msh: &mshio::MshFile<u64, i32, f64>,
    msh_err: &MshErr,
) -> Result<FileNodes, MeshError> {
    // Nodes: tag -> (x, y).
    let nodes = msh
        .data
        .nodes
        .as_ref()
        .ok_or_else(|| msh_err("no $Nodes section".into()))?;
    let mut node_xy: Vec<[f64; 2]> = Vec::new();
    let mut node_of_tag: HashMap<u64, usize> = HashMap::new();
    let mut running = nodes.min_node_tag;
    for block in &nodes.node_blocks {
        let tags: Vec<u64> = match &block.node_tags {
            Some(map) => {
                let mut t = vec![0u64; block.nodes.len()];
                for (&tag, &i) in map {
                    if let Some(slot) = t.get_mut(i) {
                        *slot = tag;
                    }
                }
                t
            }
            None => {
                let t = (running..running + block.nodes.len() as u64).collect();
                running += block.nodes.len() as u64;
                t
            }
        };
        for (node, &tag) in block.nodes.iter().zip(&tags) {
            if node.z.abs() > 0.0 && node.z.abs() > 1e-12 * (node.x.abs() + node.y.abs()) {
                return Err(msh_err(format!(
                    "node {tag} has z = {}; only 2D meshes in the plane z = 0 are supported",
                    node.z
                )));
            }
            if node_of_tag.insert(tag, node_xy.len()).is_some() {
                return Err(msh_err(format!("node tag {tag} appears twice")));
            }
            node_xy.push([node.x, node.y]);
        }
    }
    Ok((node_xy, node_of_tag))
}

/// Triangles and tagged lines, with the indices of their nodes.
fn read_elements(
    msh: &mshio::MshFile<u64, i32, f64>,
    groups: &PhysicalCurves,
    node_of_tag: &HashMap<u64, usize>,
    msh_err: &MshErr,
) -> Result<(Vec<FileTriangle>, Vec<FileLine>), MeshError> {
    let curve_groups = &groups.curve_groups;
    let node = |tag: u64, what: &dyn Fn() -> String| {
        node_of_tag
            .get(&tag)
            .copied()
            .ok_or_else(|| msh_err(format!("{} refers to unknown node {tag}", what())))
    };
    // Elements.
    let elements = msh
        .data
        .elements
        .as_ref()
        .ok_or_else(|| msh_err("no $Elements section".into()))?;
    let mut tris: Vec<([usize; 3], u64)> = Vec::new();
    // (nodes, group tag, element tag, curve tag)
    let mut lines: Vec<([usize; 2], i32, u64, i32)> = Vec::new();
    for block in &elements.element_blocks {
        match block.element_type {
            ElementType::Pnt => {}
            ElementType::Tri3 => {
                for e in &block.elements {
                    let what = || format!("triangle {}", e.element_tag);
                    if e.nodes.len() != 3 {
                        return Err(msh_err(format!("{} does not have 3 nodes", what())));
                    }
                    tris.push((
                        [
                            node(e.nodes[0], &what)?,
                            node(e.nodes[1], &what)?,
                            node(e.nodes[2], &what)?,
                        ],
                        e.element_tag,
                    ));
                }
            }
            ElementType::Lin2 => {
                let groups = curve_groups
                    .get(&block.entity_tag)
                    .cloned()
                    .unwrap_or_default();
                // A line in no physical group tags nothing (Gmsh only saves such lines with
                // Mesh.SaveAll); a line in several groups takes the first one.
                let Some(&g) = groups.first() else { continue };
                for e in &block.elements {
                    let what = || format!("line {} of curve {}", e.element_tag, block.entity_tag);
                    if e.nodes.len() != 2 {
                        return Err(msh_err(format!("{} does not have 2 nodes", what())));
                    }
                    lines.push((
                        [node(e.nodes[0], &what)?, node(e.nodes[1], &what)?],
                        g,
                        e.element_tag,
                        block.entity_tag,
                    ));
                }
            }
            other => {
                return Err(msh_err(format!(
                    "element type {other:?} (entity of dimension {}, tag {}) is not supported; mesh with first-order triangles only (Mesh.ElementOrder = 1, no Recombine)",
                    block.entity_dim, block.entity_tag
                )))
            }
        }
    }
    if tris.is_empty() {
        return Err(msh_err(
            "no 3-node triangles; is this a 2D mesh (gmsh -2)?".into(),
        ));
    }
    Ok((tris, lines))
}

/// The nodes used by triangles (in file order) and the triangles on them, counter-clockwise;
/// `new_id` maps file nodes to mesh nodes (`NodeId::MAX` for unused ones).
fn used_triangles(
    node_xy: &[[f64; 2]],
    tris: &[FileTriangle],
    msh_err: &MshErr,
) -> Result<UsedTriangles, MeshError> {
    // Keep the nodes used by triangles, in file order.
    let mut new_id = vec![NodeId::MAX; node_xy.len()];
    for (t, _) in tris {
        for &v in t {
            new_id[v] = 0;
        }
    }
    let mut points = Vec::new();
    for (i, id) in new_id.iter_mut().enumerate() {
        if *id == 0 {
            *id = points.len() as NodeId;
            points.push(node_xy[i]);
        }
    }
    let mut triangles = Vec::with_capacity(tris.len());
    for (t, tag) in tris {
        let mut t = t.map(|v| new_id[v]);
        let x = t.map(|v| points[v as usize]);
        let a = crate::geometry::signed_area(x[0], x[1], x[2]);
        if a < 0.0 {
            t.swap(1, 2);
        } else if a == 0.0 || !a.is_finite() {
            return Err(msh_err(format!(
                "triangle {tag} has zero area (nodes at ({}, {}), ({}, {}), ({}, {}))",
                x[0][0], x[0][1], x[1][0], x[1][1], x[2][0], x[2][1]
            )));
        }
        triangles.push(t);
    }
    Ok((points, triangles, new_id))
}

/// The triangles of each edge (at most two).
fn edge_cells(
    points: &[[f64; 2]],
    triangles: &[[NodeId; 3]],
    msh_err: &MshErr,
) -> Result<EdgeCells, MeshError> {
    // Edge -> adjacent triangles.
    let mut edge_cells: EdgeCells = HashMap::new();
    for (c, t) in triangles.iter().enumerate() {
        for k in 0..3 {
            let e = edge_cells
                .entry(key(t[k], t[(k + 1) % 3]))
                .or_insert((0, c as u32));
            e.0 += 1;
            if e.0 > 2 {
                let (p, q) = (points[t[k] as usize], points[t[(k + 1) % 3] as usize]);
                return Err(msh_err(format!(
                    "edge ({}, {})-({}, {}) is shared by more than two triangles (overlapping surfaces?)",
                    p[0], p[1], q[0], q[1]
                )));
            }
        }
    }
    Ok(edge_cells)
}

/// The part of each tagged edge, and the tagged interior edges (fracture candidates).
#[allow(clippy::type_complexity)]
fn tagged_lines(
    lines: &[FileLine],
    new_id: &[NodeId],
    edge_cells: &EdgeCells,
    group_index: &HashMap<i32, u32>,
    msh_err: &MshErr,
) -> Result<(HashMap<(NodeId, NodeId), u32>, Vec<([NodeId; 2], u32)>), MeshError> {
    // Tagged lines.
    let mut line_group: HashMap<(NodeId, NodeId), u32> = HashMap::new();
    let mut interior_lines = Vec::new();
    for (l, g, tag, curve) in lines {
        let (a, b) = (new_id[l[0]], new_id[l[1]]);
        if a == NodeId::MAX || b == NodeId::MAX {
            return Err(msh_err(format!(
                "line {tag} of curve {curve} uses a node of no triangle"
            )));
        }
        let k = key(a, b);
        let count = edge_cells.get(&k).map(|e| e.0).ok_or_else(|| {
            msh_err(format!(
                "line {tag} of curve {curve} is not an edge of any triangle (surface mesh not conforming to the curve?)"
            ))
        })?;
        let gi = group_index[g];
        if line_group.insert(k, gi).is_some() {
            continue; // same edge tagged twice: the first group wins
        }
        if count == 2 {
            interior_lines.push(([a, b], gi));
        }
    }
    Ok((line_group, interior_lines))
}

/// Boundary edges, in triangle order, each oriented CCW within its cell, with their parts.
fn boundary_edges(
    points: &[[f64; 2]],
    triangles: &[[NodeId; 3]],
    edge_cells: &EdgeCells,
    line_group: &HashMap<(NodeId, NodeId), u32>,
    msh_err: &MshErr,
) -> Result<Vec<BoundaryEdge>, MeshError> {
    let mut boundary_edges = Vec::new();
    for (c, t) in triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if edge_cells[&key(a, b)].0 != 1 {
                continue;
            }
            let part = *line_group.get(&key(a, b)).ok_or_else(|| {
                let (p, q) = (points[a as usize], points[b as usize]);
                msh_err(format!(
                    "boundary edge ({}, {})-({}, {}) is not in any physical group; add the curve it lies on to a Physical Curve (e.g. Physical Curve(\"name\") = {{curve tags}};)",
                    p[0], p[1], q[0], q[1]
                ))
            })?;
            boundary_edges.push(BoundaryEdge {
                nodes: [a, b],
                part,
                cell: c as u32,
            });
        }
    }
    Ok(boundary_edges)
}

/// The `$PhysicalNames` section (ASCII in both ASCII and binary files): (dim, tag) -> name.
fn physical_names(bytes: &[u8]) -> Result<BTreeMap<(i32, i32), String>, String> {
    let mut out = BTreeMap::new();
    let start_tag = b"$PhysicalNames";
    let Some(start) = find(bytes, start_tag) else {
        return Ok(out);
    };
    let rest = &bytes[start + start_tag.len()..];
    let end = find(rest, b"$EndPhysicalNames")
        .ok_or("$PhysicalNames section without $EndPhysicalNames")?;
    let text = std::str::from_utf8(&rest[..end]).map_err(|_| "$PhysicalNames is not UTF-8")?;
    let mut lines = text.lines().map(str::trim).filter(|l| !l.is_empty());
    let count: usize = lines
        .next()
        .and_then(|l| l.parse().ok())
        .ok_or("$PhysicalNames: missing count")?;
    for _ in 0..count {
        let l = lines
            .next()
            .ok_or("$PhysicalNames: fewer names than announced")?;
        let mut it = l.splitn(3, char::is_whitespace);
        let bad = || format!("$PhysicalNames: cannot read line {l:?} (expected: dim tag \"name\")");
        let dim: i32 = it.next().and_then(|s| s.parse().ok()).ok_or_else(bad)?;
        let tag: i32 = it.next().and_then(|s| s.parse().ok()).ok_or_else(bad)?;
        let name = it
            .next()
            .ok_or_else(bad)?
            .trim()
            .trim_matches('"')
            .to_string();
        out.insert((dim, tag), name);
    }
    Ok(out)
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

/// Makes the interior physical curves of a Gmsh mesh its fractures: fills
/// [`Mesh::constraint_edges`] from [`Mesh::interior_lines`], with fracture id `k` for the curve
/// called `names[k]` (grouped by fracture, in file order within one). Every interior physical curve
/// must be named by a fracture, and every name must be a physical curve with interior edges.
/// Errors are one line, naming the fracture (`fracture.K`) or the curve and the fix.
pub fn fractures_from_curves(mesh: &mut Mesh, names: &[&str]) -> Result<(), String> {
    let curves = || {
        let mut c: Vec<&str> = mesh
            .interior_lines
            .iter()
            .map(|&(_, g)| mesh.part_names[g as usize].as_str())
            .collect();
        c.sort_unstable();
        c.dedup();
        format!("{c:?}")
    };
    let mut edges: Vec<([NodeId; 2], u32)> = Vec::with_capacity(mesh.interior_lines.len());
    for &(nodes, g) in &mesh.interior_lines {
        let name = &mesh.part_names[g as usize];
        let Some(k) = names.iter().position(|n| n == name) else {
            let (p, q) = (
                mesh.points[nodes[0] as usize],
                mesh.points[nodes[1] as usize],
            );
            return Err(format!(
                "the physical curve `{name}` has interior edges (e.g. ({}, {})-({}, {})) but no [[fracture]] names it; add a [[fracture]] with name = \"{name}\" and its aperture, or remove the curve from the file's physical groups",
                p[0], p[1], q[0], q[1]
            ));
        };
        edges.push((nodes, k as u32));
    }
    for (k, name) in names.iter().enumerate() {
        if !edges.iter().any(|e| e.1 == k as u32) {
            let why = if mesh.part_id(name).is_some() {
                "is a physical curve of the mesh file, but it has no interior edges (it lies on the boundary)"
            } else {
                "is not a physical curve of the mesh file"
            };
            return Err(format!(
                "fracture.{k} (`{name}`): `{name}` {why}; interior physical curves are {}; set `name` to one of them, or add the fracture to the mesh as a Physical Curve embedded in the surface",
                curves()
            ));
        }
    }
    edges.sort_by_key(|e| e.1);
    mesh.constraint_edges = edges;
    Ok(())
}
