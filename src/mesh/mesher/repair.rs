//! Triangles that spade's refinement leaves below the angle limit (it skips some triangles next
//! to constraint pieces meeting at a point, and circumcentres it cannot place), and their repair
//! by Ruppert's rule: insert the circumcentre, or split the constraint piece it encroaches on or
//! lies behind.

use super::angles::{Feature, InputAngle};
use super::predicates::{dist, dot, lerp, sub};
use super::{Cdt, MeshError, MeshSpec};
use spade::{Point2, PositionInTriangulation, Triangulation};

/// Which triangles may keep small angles: those with two corners on the two features of a small
/// input angle.
pub(super) struct Forced<'a> {
    spec: &'a MeshSpec,
    angles: &'a [InputAngle],
    /// Distance (m) within which a point lies on a feature.
    pub tol: f64,
}

impl<'a> Forced<'a> {
    pub fn new(spec: &'a MeshSpec, angles: &'a [InputAngle]) -> Self {
        let (mut diag2, mut scale) = (0.0f64, 0.0f64);
        let v = &spec.vertices;
        for a in v {
            scale = scale.max(a[0].abs()).max(a[1].abs());
            for b in v {
                diag2 = diag2.max(dot(sub(*a, *b), sub(*a, *b)));
            }
        }
        Forced {
            spec,
            angles,
            tol: 1e-9 * diag2.sqrt() + 1e-13 * scale,
        }
    }

    fn segment(&self, f: Feature) -> [[f64; 2]; 2] {
        let v = &self.spec.vertices;
        match f {
            Feature::Boundary(i) => [v[i], v[(i + 1) % v.len()]],
            Feature::Segment(k) => self.spec.extra_segments[k],
        }
    }

    fn on(&self, p: [f64; 2], s: [[f64; 2]; 2]) -> bool {
        super::predicates::project(p, s[0], s[1]).1 <= self.tol
    }

    /// The refinement error for trouble at `at`, naming the input feature responsible.
    pub fn error_at(&self, at: [f64; 2]) -> MeshError {
        super::diagnose::refinement_error(self.spec, self.angles, at)
    }

    /// The small input angle that explains the small angles of triangle `x`, if any.
    pub fn explains(&self, x: &[[f64; 2]; 3]) -> Option<&InputAngle> {
        self.angles.iter().find(|a| {
            let [s0, s1] = a.between.map(|f| self.segment(f));
            (0..3).any(|i| (0..3).any(|j| i != j && self.on(x[i], s0) && self.on(x[j], s1)))
        })
    }
}

/// Smallest corner angle of a triangle (degrees).
pub(super) fn min_angle_deg(x: &[[f64; 2]; 3]) -> f64 {
    let mut m = f64::INFINITY;
    for i in 0..3 {
        let (u, w) = (sub(x[(i + 1) % 3], x[i]), sub(x[(i + 2) % 3], x[i]));
        let a = (u[0] * w[1] - u[1] * w[0]).abs().atan2(dot(u, w));
        m = m.min(a.to_degrees());
    }
    m
}

/// The domain triangles below `limit_deg` that no small input angle explains.
pub(super) fn bad_triangles(
    cdt: &Cdt,
    excluded: &[bool],
    limit_deg: f64,
    forced: &Forced,
) -> Vec<[[f64; 2]; 3]> {
    let mut out = Vec::new();
    for f in cdt.inner_faces() {
        if excluded[f.fix().index()] {
            continue;
        }
        let x = f.positions().map(|p| [p.x, p.y]);
        if min_angle_deg(&x) < limit_deg * (1.0 - 1e-9) && forced.explains(&x).is_none() {
            out.push(x);
        }
    }
    out
}

fn circumcenter(x: &[[f64; 2]; 3]) -> [f64; 2] {
    let (b, c) = (sub(x[1], x[0]), sub(x[2], x[0]));
    let d = 2.0 * (b[0] * c[1] - b[1] * c[0]);
    let (b2, c2) = (dot(b, b), dot(c, c));
    [
        x[0][0] + (c[1] * b2 - b[1] * c2) / d,
        x[0][1] + (b[0] * c2 - c[0] * b2) / d,
    ]
}

/// Split the constraint edge between the vertices at `a` and `b` at its midpoint, keeping both
/// halves constraints. Returns false if there is no such constraint edge.
fn split_constraint(cdt: &mut Cdt, a: Point2<f64>, b: Point2<f64>) -> Result<bool, MeshError> {
    let (Some(va), Some(vb)) = (cdt.locate_vertex(a), cdt.locate_vertex(b)) else {
        return Ok(false);
    };
    let (va, vb) = (va.fix(), vb.fix());
    let Some(e) = cdt.get_edge_from_neighbors(va, vb).map(|e| e.fix()) else {
        return Ok(false);
    };
    if !cdt.is_constraint_edge(e.as_undirected()) {
        return Ok(false);
    }
    let m = lerp([a.x, a.y], [b.x, b.y], 0.5);
    cdt.remove_constraint_edge(e.as_undirected());
    let vm = cdt
        .insert(Point2::new(m[0], m[1]))
        .map_err(|e| MeshError::Triangulation(format!("{e:?}")))?;
    let mut ok = true;
    for (p, q) in [(va, vm), (vm, vb)] {
        if p == q || !cdt.can_add_constraint(p, q) {
            ok = false;
        } else {
            cdt.add_constraint(p, q);
        }
    }
    if !ok {
        return Err(MeshError::Stuck {
            x: m[0],
            y: m[1],
            what: format!(
                "could not split the constraint piece ({}, {})-({}, {})",
                a.x, a.y, b.x, b.y
            ),
        });
    }
    Ok(true)
}

/// One Ruppert step for each triangle of `bad`; returns how many changed the triangulation.
pub(super) fn repair(cdt: &mut Cdt, bad: &[[[f64; 2]; 3]]) -> Result<usize, MeshError> {
    let mut changed = 0;
    for x in bad {
        let c = circumcenter(x);
        if !(c[0].is_finite() && c[1].is_finite()) {
            continue;
        }
        let g = [
            (x[0][0] + x[1][0] + x[2][0]) / 3.0,
            (x[0][1] + x[1][1] + x[2][1]) / 3.0,
        ];
        // A constraint piece between the triangle and its circumcentre: split it.
        let crossed = cdt
            .get_conflicting_edges_between_points(Point2::new(g[0], g[1]), Point2::new(c[0], c[1]))
            .next()
            .map(|e| e.positions());
        if let Some([a, b]) = crossed {
            changed += split_constraint(cdt, a, b)? as usize;
            continue;
        }
        // A constraint piece whose diametral circle holds the circumcentre: split it.
        let face = match cdt.locate(Point2::new(c[0], c[1])) {
            PositionInTriangulation::OnFace(f) => f,
            PositionInTriangulation::OnEdge(e) => match cdt.directed_edge(e).face().as_inner() {
                Some(f) => f.fix(),
                None => continue,
            },
            _ => continue,
        };
        let mut encroached = None;
        'search: for e in cdt.face(face).adjacent_edges() {
            for f in [Some(e), e.rev().face().as_inner().map(|_| e.rev())]
                .into_iter()
                .flatten()
            {
                let around = f.face().as_inner().map(|h| h.adjacent_edges());
                for g in around.into_iter().flatten() {
                    if g.is_constraint_edge() {
                        let [p, q] = g.positions().map(|p| [p.x, p.y]);
                        let mid = lerp(p, q, 0.5);
                        if dist(c, mid) < 0.5 * dist(p, q) {
                            encroached = Some(g.positions());
                            break 'search;
                        }
                    }
                }
            }
        }
        if let Some([a, b]) = encroached {
            changed += split_constraint(cdt, a, b)? as usize;
            continue;
        }
        let before = cdt.num_vertices();
        cdt.insert(Point2::new(c[0], c[1]))
            .map_err(|e| MeshError::Triangulation(format!("{e:?}")))?;
        changed += (cdt.num_vertices() > before) as usize;
    }
    Ok(changed)
}
