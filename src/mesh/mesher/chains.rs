//! Walking constraint chains in the triangulation and the inside/outside mask of its faces.

use super::predicates::{dot, sub};
use super::{Cdt, MeshError};
use spade::handles::{FixedFaceHandle, FixedVertexHandle, InnerTag};
use spade::Triangulation;

/// One piece of a constraint chain: `(from, to, face on the left, undirected edge index)`.
pub(super) type Piece = (usize, usize, Option<usize>, usize);

/// Mask of the faces outside the domain (indexed by face index): everything not reachable from the
/// left side of the boundary chains without crossing a boundary edge. Interior constraint
/// segments do not separate anything.
pub(super) fn outside_mask(cdt: &Cdt, poly_vid: &[usize]) -> Result<Vec<bool>, MeshError> {
    let n = poly_vid.len();
    let mut is_boundary = vec![false; cdt.num_undirected_edges()];
    let mut inside = vec![false; cdt.num_all_faces()];
    let mut stack = Vec::new();
    for i in 0..n {
        for (_, _, face, ue) in walk(cdt, poly_vid[i], poly_vid[(i + 1) % n])? {
            is_boundary[ue] = true;
            if let Some(f) = face {
                if !inside[f] {
                    inside[f] = true;
                    stack.push(f);
                }
            }
        }
    }
    let mut handles: Vec<Option<FixedFaceHandle<InnerTag>>> = vec![None; cdt.num_all_faces()];
    for f in cdt.fixed_inner_faces() {
        handles[f.index()] = Some(f);
    }
    while let Some(f) = stack.pop() {
        let fh = cdt.face(
            handles[f]
                .ok_or_else(|| MeshError::Internal("outer face on the domain side".into()))?,
        );
        for e in fh.adjacent_edges() {
            if is_boundary[e.fix().as_undirected().index()] {
                continue;
            }
            match e.rev().face().as_inner() {
                Some(g) => {
                    let g = g.fix().index();
                    if !inside[g] {
                        inside[g] = true;
                        stack.push(g);
                    }
                }
                None => {
                    let p = e.from().position();
                    return Err(MeshError::Stuck {
                        x: p.x,
                        y: p.y,
                        what: "the domain leaks to the outside: boundary chain not closed".into(),
                    });
                }
            }
        }
    }
    Ok(inside.into_iter().map(|x| !x).collect())
}

pub(super) fn vpos(cdt: &Cdt, i: usize) -> [f64; 2] {
    let p = cdt.vertex(FixedVertexHandle::from_index(i)).position();
    [p.x, p.y]
}

/// Walk the chain of constraint edges from vertex `from` to vertex `to` along a straight line.
/// Returns `(a, b, face on the left of a->b, undirected edge index)` per piece, in order.
pub(super) fn walk(cdt: &Cdt, from: usize, to: usize) -> Result<Vec<Piece>, MeshError> {
    let (start, target) = (vpos(cdt, from), vpos(cdt, to));
    let line = sub(target, start);
    let line_len = dot(line, line).sqrt();
    // A vertex within `line_tol` of the line is on it: rounding of split points, not a turn.
    let scale = start[0]
        .abs()
        .max(start[1].abs())
        .max(target[0].abs())
        .max(target[1].abs());
    let line_tol = 1e-9 * line_len + 1e-13 * scale;
    let mut cur = from;
    let mut out = Vec::new();
    for _ in 0..=cdt.num_vertices() {
        if cur == to {
            return Ok(out);
        }
        let cp = vpos(cdt, cur);
        let dv = sub(target, cp);
        let dl = dot(dv, dv).sqrt();
        let t_cur = dot(sub(cp, start), line);
        // (on the line and ahead, cosine towards the target, next vertex, face, edge)
        let mut best: Option<(bool, f64, usize, Option<usize>, usize)> = None;
        for e in cdt.vertex(FixedVertexHandle::from_index(cur)).out_edges() {
            if !e.is_constraint_edge() {
                continue;
            }
            let q = e.to().position();
            let q = [q.x, q.y];
            let u = sub(q, cp);
            let c = dot(u, dv) / (dot(u, u).sqrt() * dl);
            let rel = sub(q, start);
            let off = (rel[0] * line[1] - rel[1] * line[0]).abs() / line_len;
            let on = off <= line_tol && dot(rel, line) > t_cur;
            if best.map_or(true, |b| (on, c) > (b.0, b.1)) {
                let face = e.face().as_inner().map(|f| f.fix().index());
                best = Some((
                    on,
                    c,
                    e.to().fix().index(),
                    face,
                    e.fix().as_undirected().index(),
                ));
            }
        }
        match best {
            Some((on, c, next, face, ue)) if on || c > 1.0 - 1e-8 => {
                out.push((cur, next, face, ue));
                cur = next;
            }
            _ => {
                return Err(MeshError::Stuck {
                    x: cp[0],
                    y: cp[1],
                    what: format!(
                        "constraint chain from ({}, {}) to ({}, {}) is broken",
                        start[0], start[1], target[0], target[1]
                    ),
                })
            }
        }
    }
    Err(MeshError::Internal(
        "constraint chain walk did not end".into(),
    ))
}
