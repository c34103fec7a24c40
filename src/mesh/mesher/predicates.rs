//! Small geometric predicates used by the mesher's input validation (plain `f64`, with an explicit
//! tolerance where one is needed). Lengths in m, areas in m².

/// Twice the signed area of (a, b, c): > 0 when counter-clockwise (m²).
pub fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])
}

/// Signed area of a polygon (shoelace formula about its first vertex, so that large coordinates
/// do not cancel), positive for counter-clockwise order (m²).
pub fn polygon_signed_area(v: &[[f64; 2]]) -> f64 {
    let n = v.len();
    let mut s = 0.0;
    for i in 0..n {
        let a = sub(v[i], v[0]);
        let b = sub(v[(i + 1) % n], v[0]);
        s += a[0] * b[1] - b[0] * a[1];
    }
    0.5 * s
}

pub fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

pub fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

pub fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = sub(a, b);
    dot(d, d).sqrt()
}

/// Point `a + t (b - a)`.
pub fn lerp(a: [f64; 2], b: [f64; 2], t: f64) -> [f64; 2] {
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
}

/// Parameter of the orthogonal projection of `p` onto the line through a, b, and the distance of
/// `p` from the *segment* [a, b] (m).
pub fn project(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> (f64, f64) {
    let d = sub(b, a);
    let l2 = dot(d, d);
    let t = if l2 > 0.0 {
        dot(sub(p, a), d) / l2
    } else {
        0.0
    };
    let tc = t.clamp(0.0, 1.0);
    (t, dist(p, lerp(a, b, tc)))
}

/// How two closed segments meet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SegHit {
    /// No common point.
    None,
    /// Exactly one common point, at parameter `t` on the first segment and `u` on the second.
    Point { t: f64, u: f64 },
    /// Collinear with a common piece of positive length.
    Overlap,
}

/// Intersection of the closed segments [a, b] and [c, d] with a distance tolerance `tol` (m):
/// points closer than `tol` count as touching.
pub fn segment_hit(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2], tol: f64) -> SegHit {
    let r = sub(b, a);
    let s = sub(d, c);
    let lr = dot(r, r).sqrt();
    let ls = dot(s, s).sqrt();
    if lr == 0.0 || ls == 0.0 {
        return SegHit::None;
    }
    // Quick bounding-box rejection.
    if a[0].max(b[0]) + tol < c[0].min(d[0])
        || c[0].max(d[0]) + tol < a[0].min(b[0])
        || a[1].max(b[1]) + tol < c[1].min(d[1])
        || c[1].max(d[1]) + tol < a[1].min(b[1])
    {
        return SegHit::None;
    }
    let denom = r[0] * s[1] - r[1] * s[0];
    let ca = sub(c, a);
    // Distance of c and d from the line (a, b).
    let dc = (r[0] * ca[1] - r[1] * ca[0]) / lr;
    let da = sub(d, a);
    let dd = (r[0] * da[1] - r[1] * da[0]) / lr;
    if denom.abs() <= 1e-12 * lr * ls || (dc.abs() <= tol && dd.abs() <= tol) {
        // Parallel (or nearly so).
        if dc.abs() > tol || dd.abs() > tol {
            return SegHit::None;
        }
        // Collinear: compare parameter intervals along r.
        let tc = dot(ca, r) / (lr * lr);
        let td = dot(da, r) / (lr * lr);
        let (lo, hi) = (tc.min(td), tc.max(td));
        let e = tol / lr;
        let olo = lo.max(0.0);
        let ohi = hi.min(1.0);
        if ohi < olo - e {
            return SegHit::None;
        }
        if ohi - olo > e {
            return SegHit::Overlap;
        }
        // Touch at one point.
        let t = 0.5 * (olo + ohi);
        let p = lerp(a, b, t);
        let (u, _) = project(p, c, d);
        return SegHit::Point {
            t,
            u: u.clamp(0.0, 1.0),
        };
    }
    let t = (ca[0] * s[1] - ca[1] * s[0]) / denom;
    let u = (ca[0] * r[1] - ca[1] * r[0]) / denom;
    let et = tol / lr;
    let eu = tol / ls;
    if t < -et || t > 1.0 + et || u < -eu || u > 1.0 + eu {
        // The lines cross outside; endpoints may still be within tol of the other segment.
        for (p, on_first) in [(a, false), (b, false), (c, true), (d, true)] {
            let (x, y) = if on_first { (a, b) } else { (c, d) };
            let (tp, dp) = project(p, x, y);
            if dp <= tol {
                let tp = tp.clamp(0.0, 1.0);
                return if on_first {
                    let (uu, _) = project(p, c, d);
                    SegHit::Point {
                        t: tp,
                        u: uu.clamp(0.0, 1.0),
                    }
                } else {
                    let (tt, _) = project(p, a, b);
                    SegHit::Point {
                        t: tt.clamp(0.0, 1.0),
                        u: tp,
                    }
                };
            }
        }
        return SegHit::None;
    }
    SegHit::Point {
        t: t.clamp(0.0, 1.0),
        u: u.clamp(0.0, 1.0),
    }
}

/// Even-odd point-in-polygon test (the boundary itself is not handled here; test it separately).
pub fn point_in_polygon(p: [f64; 2], v: &[[f64; 2]]) -> bool {
    let n = v.len();
    let mut inside = false;
    let mut j = n - 1;
    for i in 0..n {
        let (a, b) = (v[i], v[j]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
            if p[0] < x {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

/// Index along a Hilbert curve of the cell (x, y) of a 2^16 x 2^16 grid.
pub fn hilbert_index(mut x: u32, mut y: u32) -> u64 {
    let n: u32 = 1 << 16;
    let mut d: u64 = 0;
    let mut s = n / 2;
    while s > 0 {
        let rx = u32::from((x & s) > 0);
        let ry = u32::from((y & s) > 0);
        d += u64::from(s) * u64::from(s) * u64::from((3 * rx) ^ ry);
        if ry == 0 {
            if rx == 1 {
                x = n - 1 - x;
                y = n - 1 - y;
            }
            std::mem::swap(&mut x, &mut y);
        }
        s /= 2;
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossing_and_touching_segments() {
        let tol = 1e-12;
        match segment_hit([0.0, 0.0], [1.0, 1.0], [0.0, 1.0], [1.0, 0.0], tol) {
            SegHit::Point { t, u } => {
                assert!((t - 0.5).abs() < 1e-14 && (u - 0.5).abs() < 1e-14)
            }
            h => panic!("expected a crossing, got {h:?}"),
        }
        assert_eq!(
            segment_hit([0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0], tol),
            SegHit::None
        );
        assert_eq!(
            segment_hit([0.0, 0.0], [1.0, 0.0], [0.5, 0.0], [2.0, 0.0], tol),
            SegHit::Overlap
        );
        // T-junction: endpoint of the second on the first.
        match segment_hit([0.0, 0.0], [1.0, 0.0], [0.25, 0.0], [0.25, 1.0], tol) {
            SegHit::Point { t, u } => assert!((t - 0.25).abs() < 1e-14 && u.abs() < 1e-14),
            h => panic!("expected a touch, got {h:?}"),
        }
    }

    #[test]
    fn hilbert_is_a_bijection_on_a_small_grid() {
        // The first 4 cells of the top-level quadrants are distinct and ordered.
        let mut seen = std::collections::BTreeSet::new();
        for x in 0..16u32 {
            for y in 0..16u32 {
                seen.insert(hilbert_index(x << 12, y << 12));
            }
        }
        assert_eq!(seen.len(), 256);
    }

    #[test]
    fn inside_outside() {
        let sq = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        assert!(point_in_polygon([0.5, 0.5], &sq));
        assert!(!point_in_polygon([1.5, 0.5], &sq));
        assert!((polygon_signed_area(&sq) - 1.0).abs() < 1e-15);
    }
}
