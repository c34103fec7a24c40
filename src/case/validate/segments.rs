//! Plane predicates on points and segments (relative tolerances) for the polygon checks.

fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

fn norm(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt()
}

/// Sign of orient(a, b, c), zero within a relative tolerance.
fn side(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> i8 {
    let o = orient(a, b, c);
    let tol = 1e-12 * norm(a, b) * norm(a, c).max(norm(b, c));
    if o > tol {
        1
    } else if o < -tol {
        -1
    } else {
        0
    }
}

/// For p collinear with segment ab: is p within its bounding box?
fn within(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> bool {
    let tol = 1e-12 * norm(a, b);
    (0..2).all(|k| p[k] >= a[k].min(b[k]) - tol && p[k] <= a[k].max(b[k]) + tol)
}

/// Do closed segments ab and cd share any point?
pub(super) fn segments_touch(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let (d1, d2) = (side(a, b, c), side(a, b, d));
    let (d3, d4) = (side(c, d, a), side(c, d, b));
    if d1 * d2 < 0 && d3 * d4 < 0 {
        return true;
    }
    (d1 == 0 && within(c, a, b))
        || (d2 == 0 && within(d, a, b))
        || (d3 == 0 && within(a, c, d))
        || (d4 == 0 && within(b, c, d))
}

/// Two edges meeting at s, with other ends p and q: do they overlap along one line?
pub(super) fn folds_back(s: [f64; 2], p: [f64; 2], q: [f64; 2]) -> bool {
    let dot = (p[0] - s[0]) * (q[0] - s[0]) + (p[1] - s[1]) * (q[1] - s[1]);
    side(s, p, q) == 0 && dot > 0.0
}

/// The crossing point of the lines through ab and cd, when they are not parallel.
pub(super) fn crossing(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> Option<[f64; 2]> {
    let r = [b[0] - a[0], b[1] - a[1]];
    let s = [d[0] - c[0], d[1] - c[1]];
    let den = r[0] * s[1] - r[1] * s[0];
    if den.abs() <= 1e-12 * norm(a, b) * norm(c, d) {
        return None;
    }
    let t = ((c[0] - a[0]) * s[1] - (c[1] - a[1]) * s[0]) / den;
    Some([a[0] + t * r[0], a[1] + t * r[1]])
}

/// Is `p` strictly inside the polygon `v` (even-odd rule; points on an edge are outside)?
pub(super) fn inside(p: [f64; 2], v: &[[f64; 2]]) -> bool {
    let n = v.len();
    for i in 0..n {
        let (a, b) = (v[i], v[(i + 1) % n]);
        if side(a, b, p) == 0 && within(p, a, b) {
            return false;
        }
    }
    even_odd(p, v)
}

/// Whether a ray from `p` in +x crosses the edges of the polygon `v` an odd number of times (the
/// even-odd rule; `p` off the edges).
pub(crate) fn even_odd(p: [f64; 2], v: &[[f64; 2]]) -> bool {
    let n = v.len();
    let mut odd = false;
    for i in 0..n {
        let (a, b) = (v[i], v[(i + 1) % n]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
            if p[0] < x {
                odd = !odd;
            }
        }
    }
    odd
}
