//! Validation of the polygon and the size points of a [`MeshSpec`].

use super::predicates::{dist, orient, polygon_signed_area, segment_hit, SegHit};
use super::{MeshError, MeshSpec};

pub(super) fn finite(what: impl Fn() -> String, p: [f64; 2]) -> Result<(), MeshError> {
    if p[0].is_finite() && p[1].is_finite() {
        Ok(())
    } else {
        Err(MeshError::NotFinite {
            what: what(),
            value: format!("({}, {})", p[0], p[1]),
        })
    }
}

/// Validated, CCW-oriented polygon.
pub(super) struct Polygon {
    pub v: Vec<[f64; 2]>,
    pub parts: Vec<u32>,
    /// Distance tolerance (m) for "touching": 1e-10 of the bounding-box diagonal, plus a few
    /// units in the last place of the largest coordinate.
    pub tol: f64,
    pub area: f64,
}

pub(super) fn validate_polygon(spec: &MeshSpec) -> Result<Polygon, MeshError> {
    let n = spec.vertices.len();
    if n < 3 {
        return Err(MeshError::TooFewVertices(n));
    }
    if spec.edge_parts.len() != n {
        return Err(MeshError::EdgePartsLength {
            expected: n,
            got: spec.edge_parts.len(),
        });
    }
    for (i, &p) in spec.edge_parts.iter().enumerate() {
        if p as usize >= spec.part_names.len() {
            return Err(MeshError::UnknownPart {
                edge: i,
                part: p,
                num_parts: spec.part_names.len(),
            });
        }
    }
    for (i, &p) in spec.vertices.iter().enumerate() {
        finite(|| format!("polygon vertex {i}"), p)?;
    }
    if !(spec.size.is_finite() && spec.size > 0.0) {
        return Err(MeshError::BadSize(spec.size));
    }
    if !(spec.min_angle_deg.is_finite() && (0.0..=33.0).contains(&spec.min_angle_deg)) {
        return Err(MeshError::BadAngle(spec.min_angle_deg));
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &spec.vertices {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let diag = dist(lo, hi);
    let scale = lo.iter().chain(&hi).fold(0.0f64, |s, x| s.max(x.abs()));
    let tol = 1e-10 * diag + 1e-15 * scale;
    let v = &spec.vertices;
    for i in 0..n {
        let j = (i + 1) % n;
        if dist(v[i], v[j]) <= tol {
            return Err(MeshError::RepeatedVertex {
                i,
                j,
                x: v[i][0],
                y: v[i][1],
            });
        }
    }
    // All vertices on one line (checked before self-intersection, which would also fire).
    let far = (1..n)
        .max_by(|&a, &b| dist(v[0], v[a]).total_cmp(&dist(v[0], v[b])))
        .unwrap_or(1);
    let lfar = dist(v[0], v[far]);
    if v.iter()
        .all(|&p| (orient(v[0], v[far], p) / lfar).abs() <= tol)
    {
        return Err(MeshError::ZeroArea);
    }
    // Self-intersection: every pair of edges (O(n²) with bounding-box rejection).
    let err = |e1: usize, e2: usize, how: &'static str| {
        let (a1, b1, a2, b2) = (v[e1], v[(e1 + 1) % n], v[e2], v[(e2 + 1) % n]);
        MeshError::SelfIntersecting {
            e1,
            a1x: a1[0],
            a1y: a1[1],
            b1x: b1[0],
            b1y: b1[1],
            e2,
            a2x: a2[0],
            a2y: a2[1],
            b2x: b2[0],
            b2y: b2[1],
            how,
        }
    };
    for i in 0..n {
        let (a, b) = (v[i], v[(i + 1) % n]);
        for j in (i + 1)..n {
            let (c, d) = (v[j], v[(j + 1) % n]);
            let adjacent_next = j == i + 1;
            let adjacent_prev = i == 0 && j == n - 1;
            let hit = segment_hit(a, b, c, d, tol);
            if adjacent_next || adjacent_prev {
                // They share one vertex; only a fold-back (overlap) or, for n == 3, nothing else.
                if hit == SegHit::Overlap {
                    return Err(err(i, j, "folds back onto"));
                }
                // Adjacent edges may still touch elsewhere when n == 3? No: two segments with a
                // common end point meet again only if collinear (overlap, handled above).
                continue;
            }
            match hit {
                SegHit::None => {}
                SegHit::Overlap => return Err(err(i, j, "overlaps")),
                SegHit::Point { .. } => return Err(err(i, j, "crosses or touches")),
            }
        }
    }
    let area = polygon_signed_area(v);
    if area.abs() <= 1e-14 * diag * diag {
        return Err(MeshError::ZeroArea);
    }
    let mut poly = Polygon {
        v: spec.vertices.clone(),
        parts: spec.edge_parts.clone(),
        tol,
        area: area.abs(),
    };
    if area < 0.0 {
        // Reverse to CCW: new vertex k = old n-1-k; new edge k (w_k -> w_k+1) = old edge n-2-k.
        poly.v = (0..n).map(|k| v[n - 1 - k]).collect();
        poly.parts = (0..n)
            .map(|k| spec.edge_parts[(2 * n - 2 - k) % n])
            .collect();
    }
    Ok(poly)
}

pub(super) fn validate_size_points(spec: &MeshSpec) -> Result<(), MeshError> {
    for (index, p) in spec.refine.iter().enumerate() {
        finite(|| format!("refine point {index}"), p.point)?;
        if !(p.size.is_finite() && p.size > 0.0) {
            return Err(MeshError::BadSizePoint {
                index,
                reason: format!("size must be positive and finite, got {}", p.size),
            });
        }
        if !(p.radius.is_finite() && p.radius >= 0.0) {
            return Err(MeshError::BadSizePoint {
                index,
                reason: format!("radius must be >= 0 and finite, got {}", p.radius),
            });
        }
    }
    Ok(())
}
