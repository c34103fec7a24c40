//! The rigid-body motions that the mechanics constraints leave free, per connected piece of the
//! displacement mesh.
//!
//! Each piece (cells joined through shared nodes; on the split mesh the two faces of a fracture
//! share no node) has three rigid motions `(a, b, w)`: `u(x) = (a - w (y - c_y) / L, b + w (x - c_x)
//! / L)` about the piece's centre `c`, `L` the size of the mesh. A rigid motion stores no strain
//! energy, so the operator is singular exactly when some combination of them satisfies every
//! constraint: a prescribed component at a node (`u_c(x) = 0`), a spring across a fracture face
//! (the jump `u+ - u-` at both ends of the face, along the normal when it is held (kn > 0 or
//! penalty contact) and along the face when it is held (ks > 0); a linear jump that vanishes at
//! both ends carries no spring energy), and a rigid plate (`u_c(x) = v` at each of its nodes, `v`
//! the plate's unknown). Pieces joined by a face held in both directions move as one (a rigid
//! motion that vanishes at two points is zero), so they are merged first; the constraints of each
//! pair of unknowns are reduced to their span as they come, and the null space of each group of
//! pieces coupled by constraints is computed densely ([`super::rowspace`]).

use super::rowspace::RowSpace;
use crate::dof::PlateSpec;
use crate::mesh::Mesh;
use std::collections::BTreeMap;

/// A fracture face between node copies: `plus[j]` and `minus[j]` are the two copies of end `j`.
#[derive(Debug, Clone, Copy)]
pub struct Face {
    pub plus: [u32; 2],
    pub minus: [u32; 2],
    /// Unit normal.
    pub normal: [f64; 2],
    /// Whether a spring (or penalty contact) holds the normal jump.
    pub normal_held: bool,
    /// Whether a spring holds the tangential jump.
    pub tangent_held: bool,
}

/// Everything that restrains the rigid motions of a displacement mesh.
#[derive(Clone, Copy)]
pub struct Restraints<'a> {
    pub mesh: &'a Mesh,
    /// Prescribed components, indexed `2 * node + component`.
    pub dirichlet: &'a [Option<f64>],
    pub plates: &'a [PlateSpec],
    pub faces: &'a [Face],
}

/// Connected pieces of a mesh (cells joined through shared edges), numbered by their lowest cell.
/// Two pieces that share a node only (a hinge) are distinct pieces, tied at that node.
#[derive(Debug, Clone)]
pub struct Pieces {
    /// Piece of each cell.
    pub of_cell: Vec<u32>,
    pub count: usize,
    /// Piece of each node: that of its lowest-numbered piece (`u32::MAX` for a node of no cell).
    pub of_node: Vec<u32>,
    /// `(node, other piece)` for every further piece at a node shared by several (hinges).
    pub hinges: Vec<(u32, u32)>,
}

fn find(parent: &mut [u32], mut i: u32) -> u32 {
    while parent[i as usize] != i {
        let g = parent[parent[i as usize] as usize];
        parent[i as usize] = g;
        i = g;
    }
    i
}

fn union(parent: &mut [u32], a: u32, b: u32) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    if ra != rb {
        parent[ra.max(rb) as usize] = ra.min(rb);
    }
}

/// Union-find classes of `n` items joined by `pairs`, numbered in the order of their first item.
pub fn classes(n: usize, pairs: impl Iterator<Item = (u32, u32)>) -> (Vec<u32>, usize) {
    let mut parent: Vec<u32> = (0..n as u32).collect();
    for (a, b) in pairs {
        union(&mut parent, a, b);
    }
    let mut id = vec![u32::MAX; n];
    let mut of = vec![0u32; n];
    let mut count = 0;
    for (i, o) in of.iter_mut().enumerate() {
        let r = find(&mut parent, i as u32) as usize;
        if id[r] == u32::MAX {
            id[r] = count as u32;
            count += 1;
        }
        *o = id[r];
    }
    (of, count)
}

impl Pieces {
    pub fn of(mesh: &Mesh) -> Pieces {
        let inc = mesh.edge_incidences();
        let pairs = inc
            .chunk_by(|a, b| a.0 == b.0)
            .flat_map(|run| run.windows(2).map(|w| (w[0].1, w[1].1)));
        let (of_cell, count) = classes(mesh.num_cells(), pairs);
        drop(inc);
        let mut of_node = vec![u32::MAX; mesh.num_nodes()];
        let mut hinges = Vec::new();
        for (t, &p) in mesh.triangles.iter().zip(&of_cell) {
            for &v in t {
                let n = &mut of_node[v as usize];
                if *n == u32::MAX || p < *n {
                    if *n != u32::MAX {
                        hinges.push((v, *n));
                    }
                    *n = p;
                } else if p != *n {
                    hinges.push((v, p));
                }
            }
        }
        hinges.sort_unstable();
        hinges.dedup();
        Pieces {
            of_cell,
            count,
            of_node,
            hinges,
        }
    }
}

/// A rigid motion left free: the pieces that move as one (joined by faces held both ways) and an
/// orthonormal basis of their free motions `(a, b, w)`.
#[derive(Debug, Clone)]
pub struct FreeMotion {
    pub pieces: Vec<u32>,
    pub modes: Vec<[f64; 3]>,
    /// `c` and `L` of the motions.
    pub centre: [f64; 2],
    pub scale: f64,
    /// Faces touching these pieces whose normal (resp. tangential) jump some free motion of the
    /// group changes while nothing holds it.
    pub opens: Vec<usize>,
    pub slides: Vec<usize>,
}

impl FreeMotion {
    /// E.g. "translation in x", "rotation about (1.0e0, 2.0e0) m", "translation in x and
    /// rotation about (...)", or all three.
    pub fn describe(&self) -> String {
        describe(&self.modes, self.centre, self.scale)
    }
}

/// The pieces, groups and unknowns of the rigid-motion problem.
struct Layout {
    pieces: Pieces,
    /// Group (pieces joined by faces held both ways) of each piece, and their number.
    group_of_piece: Vec<u32>,
    groups: usize,
    centre: Vec<[f64; 2]>,
    scale: f64,
}

impl Layout {
    fn group_of_node(&self, v: u32) -> Option<u32> {
        let p = self.pieces.of_node[v as usize];
        (p != u32::MAX).then(|| self.group_of_piece[p as usize])
    }
    /// The coefficients of `d . u(x)` in the motion `(a, b, w)` of group `g`.
    fn row(&self, g: u32, x: [f64; 2], d: [f64; 2]) -> [f64; 3] {
        let c = self.centre[g as usize];
        [
            d[0],
            d[1],
            (d[1] * (x[0] - c[0]) - d[0] * (x[1] - c[1])) / self.scale,
        ]
    }
}

fn layout(r: &Restraints) -> Layout {
    let mesh = r.mesh;
    let pieces = Pieces::of(mesh);
    let both = r.faces.iter().filter(|f| f.normal_held && f.tangent_held);
    let pairs = both
        .map(|f| {
            (
                pieces.of_node[f.plus[0] as usize],
                pieces.of_node[f.minus[0] as usize],
            )
        })
        .filter(|&(a, b)| a != u32::MAX && b != u32::MAX);
    let (group_of_piece, groups) = classes(pieces.count, pairs);
    let mut sum = vec![[0.0f64; 3]; groups];
    for (v, &p) in pieces.of_node.iter().enumerate() {
        if p != u32::MAX {
            let s = &mut sum[group_of_piece[p as usize] as usize];
            let x = mesh.points[v];
            *s = [s[0] + x[0], s[1] + x[1], s[2] + 1.0];
        }
    }
    let centre = sum.iter().map(|s| [s[0] / s[2], s[1] / s[2]]).collect();
    let (lo, hi) = mesh.bounding_box();
    let scale = (hi[0] - lo[0]).hypot(hi[1] - lo[1]);
    Layout {
        pieces,
        group_of_piece,
        groups,
        centre,
        scale: if scale > 0.0 { scale } else { 1.0 },
    }
}

/// Unknown blocks: group `g` is block `g` (3 unknowns), plate `k` block `groups + k` (1 unknown).
/// The span of the constraints on each pair of blocks, as it is built.
struct Blocks {
    groups: usize,
    spans: BTreeMap<(u32, u32), RowSpace>,
}

impl Blocks {
    fn size(&self, b: u32) -> usize {
        if (b as usize) < self.groups {
            3
        } else {
            1
        }
    }
    /// Adds a constraint on blocks `a` (coefficients `ca`) and `b` (`cb`; `b` = `a` for one block).
    fn add(&mut self, a: u32, ca: &[f64], b: u32, cb: &[f64]) {
        let (na, nb) = (self.size(a), self.size(b));
        let span = self
            .spans
            .entry((a, b))
            .or_insert_with(|| RowSpace::new(if a == b { na } else { na + nb }));
        if span.full() {
            return;
        }
        let mut row: Vec<(usize, f64)> = ca.iter().copied().enumerate().collect();
        if a != b {
            row.extend(cb.iter().enumerate().map(|(j, &v)| (na + j, v)));
        }
        span.add(&row);
    }
}

fn constraints(r: &Restraints, lay: &Layout) -> Blocks {
    let mesh = r.mesh;
    let mut blocks = Blocks {
        groups: lay.groups,
        spans: BTreeMap::new(),
    };
    for (k, v) in r.dirichlet.iter().enumerate() {
        let node = (k / 2) as u32;
        if let (Some(_), Some(g)) = (v, lay.group_of_node(node)) {
            let mut d = [0.0; 2];
            d[k % 2] = 1.0;
            let row = lay.row(g, mesh.points[node as usize], d);
            blocks.add(g, &row, g, &[]);
        }
    }
    for f in r.faces {
        let t = [-f.normal[1], f.normal[0]];
        let dirs = [(f.normal_held, f.normal), (f.tangent_held, t)];
        for j in 0..2 {
            let (Some(gp), Some(gm)) =
                (lay.group_of_node(f.plus[j]), lay.group_of_node(f.minus[j]))
            else {
                continue;
            };
            if gp == gm {
                continue;
            }
            let x = mesh.points[f.plus[j] as usize];
            for &(held, d) in &dirs {
                if held {
                    let (rp, rm) = (lay.row(gp, x, d), lay.row(gm, x, d));
                    let rm = rm.map(|v| -v);
                    // The same pair of blocks whichever side is listed first.
                    if gp < gm {
                        blocks.add(gp, &rp, gm, &rm);
                    } else {
                        blocks.add(gm, &rm, gp, &rp);
                    }
                }
            }
        }
    }
    // A node shared by pieces moves with each of them.
    for &(v, p) in &lay.pieces.hinges {
        let (g, h) = (lay.group_of_node(v), lay.group_of_piece[p as usize]);
        let Some(g) = g.filter(|&g| g != h) else {
            continue;
        };
        let x = mesh.points[v as usize];
        for d in [[1.0, 0.0], [0.0, 1.0]] {
            let (rg, rh) = (lay.row(g, x, d), lay.row(h, x, d).map(|c| -c));
            if g < h {
                blocks.add(g, &rg, h, &rh);
            } else {
                blocks.add(h, &rh, g, &rg);
            }
        }
    }
    for (k, pl) in r.plates.iter().enumerate() {
        let b = (lay.groups + k) as u32;
        let mut d = [0.0; 2];
        d[pl.comp] = 1.0;
        for &v in &pl.nodes {
            if let Some(g) = lay.group_of_node(v) {
                let row = lay.row(g, mesh.points[v as usize], d);
                blocks.add(g, &row, b, &[-1.0]);
            }
        }
    }
    blocks
}

/// The free motions of the lowest-numbered piece that has one, or `None` when every rigid motion
/// of every piece is held.
pub fn free_motion(r: &Restraints) -> Option<FreeMotion> {
    let lay = layout(r);
    let blocks = constraints(r, &lay);
    let nblocks = lay.groups + r.plates.len();
    // Groups of blocks coupled by constraints: each is an independent null-space problem.
    let pairs = blocks.spans.keys().map(|&(a, b)| (a, b));
    let (comp_of, ncomp) = classes(nblocks, pairs);
    let mut members: Vec<Vec<u32>> = vec![Vec::new(); ncomp];
    for (b, &c) in comp_of.iter().enumerate() {
        members[c as usize].push(b as u32);
    }
    let mut spans_of: Vec<Vec<(&(u32, u32), &RowSpace)>> = vec![Vec::new(); ncomp];
    for (key, span) in &blocks.spans {
        spans_of[comp_of[key.0 as usize] as usize].push((key, span));
    }
    for (c, blist) in members.iter().enumerate() {
        // Local numbering of the component's unknowns.
        let mut offset = BTreeMap::new();
        let mut n = 0;
        for &b in blist {
            offset.insert(b, n);
            n += blocks.size(b);
        }
        let mut space = RowSpace::new(n);
        for (&(a, b), span) in &spans_of[c] {
            let na = blocks.size(a);
            for v in span.basis() {
                let row: Vec<(usize, f64)> = v
                    .iter()
                    .enumerate()
                    .map(|(j, &x)| {
                        if j < na || a == b {
                            (offset[&a] + j, x)
                        } else {
                            (offset[&b] + j - na, x)
                        }
                    })
                    .collect();
                space.add(&row);
            }
        }
        let null = space.complement();
        if null.is_empty() {
            continue;
        }
        for &g in blist.iter().filter(|&&b| (b as usize) < lay.groups) {
            let o = offset[&g];
            let mut modes = RowSpace::new(3);
            for v in &null {
                modes.add_above(&[(0, v[o]), (1, v[o + 1]), (2, v[o + 2])], 1e-8);
            }
            if modes.rank() == 0 {
                continue;
            }
            let motion = |v: &[f64], h: u32| -> [f64; 3] {
                let o = offset[&h];
                [v[o], v[o + 1], v[o + 2]]
            };
            let (opens, slides) = moving_faces(r, &lay, g, &null, &offset, &motion);
            return Some(FreeMotion {
                pieces: (0..lay.pieces.count as u32)
                    .filter(|&p| lay.group_of_piece[p as usize] == g)
                    .collect(),
                modes: modes.basis().iter().map(|b| [b[0], b[1], b[2]]).collect(),
                centre: lay.centre[g as usize],
                scale: lay.scale,
                opens,
                slides,
            });
        }
    }
    None
}

/// The faces touching group `g` whose normal or tangential jump some null vector changes while
/// nothing holds it (the springs that would remove a free motion).
fn moving_faces(
    r: &Restraints,
    lay: &Layout,
    g: u32,
    null: &[Vec<f64>],
    offset: &BTreeMap<u32, usize>,
    motion: &dyn Fn(&[f64], u32) -> [f64; 3],
) -> (Vec<usize>, Vec<usize>) {
    let (mut opens, mut slides) = (Vec::new(), Vec::new());
    for (k, f) in r.faces.iter().enumerate() {
        let t = [-f.normal[1], f.normal[0]];
        let mut jump = [false; 2];
        for j in 0..2 {
            let (Some(gp), Some(gm)) =
                (lay.group_of_node(f.plus[j]), lay.group_of_node(f.minus[j]))
            else {
                continue;
            };
            if gp == gm || (gp != g && gm != g) {
                continue;
            }
            let x = r.mesh.points[f.plus[j] as usize];
            for v in null {
                let at = |h: u32, d: [f64; 2]| -> f64 {
                    if !offset.contains_key(&h) {
                        return 0.0;
                    }
                    let m = motion(v, h);
                    let row = lay.row(h, x, d);
                    row.iter().zip(m).map(|(a, b)| a * b).sum()
                };
                for (i, d) in [f.normal, t].into_iter().enumerate() {
                    jump[i] |= (at(gp, d) - at(gm, d)).abs() > 1e-8;
                }
            }
        }
        if jump[0] && !f.normal_held {
            opens.push(k);
        }
        if jump[1] && !f.tangent_held {
            slides.push(k);
        }
    }
    (opens, slides)
}

/// Words for the span of the orthonormal motions `modes` (1 to 3 of them) about `centre`, `scale`.
pub fn describe(modes: &[[f64; 3]], centre: [f64; 2], scale: f64) -> String {
    let translation = |a: f64, b: f64| -> String {
        let n = a.hypot(b);
        let (a, b) = (a / n, b / n);
        if b.abs() < 1e-8 {
            "translation in x".to_string()
        } else if a.abs() < 1e-8 {
            "translation in y".to_string()
        } else {
            format!("translation along ({a:.4}, {b:.4})")
        }
    };
    // u = 0 where a - w (y - c_y) / L = 0 and b + w (x - c_x) / L = 0.
    let rotation = |m: [f64; 3]| -> String {
        let px = centre[0] - m[1] / m[2] * scale;
        let py = centre[1] + m[0] / m[2] * scale;
        format!("rotation about ({px:.4}, {py:.4})")
    };
    match modes.len() {
        1 => {
            let m = modes[0];
            if m[2].abs() < 1e-8 {
                translation(m[0], m[1])
            } else {
                rotation(m)
            }
        }
        2 => {
            // The plane of motions meets w = 0 in the translation t = (m0 x m1) x e_w.
            let (p, q) = (modes[0], modes[1]);
            let m = [
                p[1] * q[2] - p[2] * q[1],
                p[2] * q[0] - p[0] * q[2],
                p[0] * q[1] - p[1] * q[0],
            ];
            let t = [m[1], -m[0]];
            let tn = t[0].hypot(t[1]);
            if tn < 1e-8 {
                return "translation in x and translation in y".to_string();
            }
            let t = [t[0] / tn, t[1] / tn];
            // The motion of the plane orthogonal to t is a rotation.
            let pick = |v: [f64; 3]| {
                let d = v[0] * t[0] + v[1] * t[1];
                [v[0] - d * t[0], v[1] - d * t[1], v[2]]
            };
            let (rp, rq) = (pick(p), pick(q));
            let r = if rp[2].abs() > rq[2].abs() { rp } else { rq };
            format!("{} and {}", translation(t[0], t[1]), rotation(r))
        }
        _ => "translation in x, translation in y and rotation".to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::BoundaryEdge;

    /// Two unit squares stacked, each of two triangles, cut apart at y = 1 by one fracture face:
    /// nodes 0-3 are the lower square (0,0), (1,0), (1,1), (0,1); nodes 4-7 the upper square (0,1),
    /// (1,1), (1,2), (0,2), so 3/4 and 2/5 are the copies of the face's ends.
    fn stacked() -> Mesh {
        let p = |x: f64, y: f64| [x, y];
        Mesh {
            points: vec![
                p(0.0, 0.0),
                p(1.0, 0.0),
                p(1.0, 1.0),
                p(0.0, 1.0),
                p(0.0, 1.0),
                p(1.0, 1.0),
                p(1.0, 2.0),
                p(0.0, 2.0),
            ],
            triangles: vec![[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]],
            boundary_edges: vec![BoundaryEdge {
                nodes: [0, 1],
                part: 0,
                cell: 0,
            }],
            part_names: vec!["bottom".into()],
            interior_lines: Vec::new(),
            constraint_edges: Vec::new(),
        }
    }

    fn face(normal_held: bool, tangent_held: bool) -> Face {
        Face {
            plus: [3, 2],
            minus: [4, 5],
            normal: [0.0, 1.0],
            normal_held,
            tangent_held,
        }
    }

    /// Both components prescribed at the nodes `fixed`.
    fn dirichlet(n: usize, fixed: &[u32]) -> Vec<Option<f64>> {
        let mut d = vec![None; 2 * n];
        for &v in fixed {
            d[2 * v as usize] = Some(0.0);
            d[2 * v as usize + 1] = Some(0.0);
        }
        d
    }

    fn free(
        mesh: &Mesh,
        dir: &[Option<f64>],
        plates: &[PlateSpec],
        faces: &[Face],
    ) -> Option<FreeMotion> {
        free_motion(&Restraints {
            mesh,
            dirichlet: dir,
            plates,
            faces,
        })
    }

    #[test]
    fn pieces_are_numbered_by_their_lowest_cell() {
        let p = Pieces::of(&stacked());
        assert_eq!(p.count, 2);
        assert_eq!(p.of_cell, vec![0, 0, 1, 1]);
        assert_eq!(p.of_node, vec![0, 0, 0, 0, 1, 1, 1, 1]);
    }

    #[test]
    fn a_piece_without_springs_moves_in_every_way() {
        let m = stacked();
        let d = dirichlet(8, &[0, 1]);
        let f = free(&m, &d, &[], &[face(false, false)]).expect("free");
        assert_eq!(f.pieces, vec![1]);
        assert_eq!(f.modes.len(), 3);
        assert_eq!(f.opens, vec![0]);
        assert_eq!(f.slides, vec![0]);
    }

    #[test]
    fn a_normal_spring_on_a_straight_face_leaves_the_sliding_free() {
        let m = stacked();
        let d = dirichlet(8, &[0, 1]);
        let f = free(&m, &d, &[], &[face(true, false)]).expect("sliding");
        assert_eq!(f.pieces, vec![1]);
        assert_eq!(f.describe(), "translation in x");
        assert!(f.opens.is_empty());
        assert_eq!(f.slides, vec![0]);
        // A shear spring alone leaves the opening free, and the turn about a point of the face.
        let f = free(&m, &d, &[], &[face(false, true)]).expect("opening");
        assert_eq!(f.pieces, vec![1]);
        assert_eq!(
            f.describe(),
            "translation in y and rotation about (0.5000, 1.0000)"
        );
        assert_eq!(f.opens, vec![0]);
        // Both hold it; so does a roller on the upper piece with the normal spring.
        assert!(free(&m, &d, &[], &[face(true, true)]).is_none());
        let mut d2 = d.clone();
        d2[2 * 7] = Some(0.0);
        assert!(free(&m, &d2, &[], &[face(true, false)]).is_none());
    }

    #[test]
    fn a_piece_held_at_one_point_rotates_about_it() {
        let m = stacked();
        let d = dirichlet(8, &[0]);
        let f = free(&m, &d, &[], &[face(true, true)]).expect("rotation");
        // Both pieces turn together, as one body, about (0, 0).
        assert_eq!(f.pieces, vec![0, 1]);
        assert_eq!(f.describe(), "rotation about (0.0000, 0.0000)");
        // A roller in x at (1, 0)... still turns: ux at a point of the axis y = 0 stays zero.
        let mut d2 = d.clone();
        d2[2] = Some(0.0);
        assert!(free(&m, &d2, &[], &[face(true, true)]).is_some());
        // A roller in y there holds it.
        let mut d3 = d.clone();
        d3[3] = Some(0.0);
        assert!(free(&m, &d3, &[], &[face(true, true)]).is_none());
    }

    #[test]
    fn a_plate_ties_the_pieces_it_touches() {
        let m = stacked();
        let d = dirichlet(8, &[0, 1]);
        // A plate in x on nodes of both pieces: the upper piece's x motion equals the lower's
        // (zero) at (0, 0)... and (0, 2), with the normal spring: held.
        let plate = PlateSpec {
            nodes: vec![0, 7],
            comp: 0,
        };
        assert!(free(&m, &d, std::slice::from_ref(&plate), &[face(true, false)]).is_none());
        // On the upper piece only, the plate moves with it: still free.
        let plate = PlateSpec {
            nodes: vec![6, 7],
            comp: 0,
        };
        let f = free(&m, &d, &[plate], &[face(true, false)]).expect("free with its plate");
        assert_eq!(f.describe(), "translation in x");
    }

    /// Two unit squares that share the corner (1, 1) only: nodes 0-3 the lower left one, 2 and
    /// 4-6 the upper right one.
    fn bow_tie() -> Mesh {
        let mut m = stacked();
        m.points = vec![
            [0.0, 0.0],
            [1.0, 0.0],
            [1.0, 1.0],
            [0.0, 1.0],
            [2.0, 1.0],
            [2.0, 2.0],
            [1.0, 2.0],
        ];
        m.triangles = vec![[0, 1, 2], [0, 2, 3], [2, 4, 5], [2, 5, 6]];
        m
    }

    #[test]
    fn a_piece_held_at_one_shared_node_turns_about_it() {
        let m = bow_tie();
        let p = Pieces::of(&m);
        assert_eq!((p.count, p.of_cell.clone()), (2, vec![0, 0, 1, 1]));
        assert_eq!(p.hinges, vec![(2, 1)]);
        let d = dirichlet(7, &[0, 1]);
        let f = free(&m, &d, &[], &[]).expect("hinge");
        assert_eq!(f.pieces, vec![1]);
        assert_eq!(f.describe(), "rotation about (1.0000, 1.0000)");
        // A roller in x at (2, 2) holds it.
        let mut d2 = d.clone();
        d2[2 * 5] = Some(0.0);
        assert!(free(&m, &d2, &[], &[]).is_none());
    }

    #[test]
    fn no_constraint_leaves_the_three_motions_of_the_first_piece() {
        let m = stacked();
        let d = vec![None; 16];
        let f = free(&m, &d, &[], &[face(true, true)]).expect("free");
        assert_eq!(f.pieces, vec![0, 1]);
        assert_eq!(
            f.describe(),
            "translation in x, translation in y and rotation"
        );
    }
}
