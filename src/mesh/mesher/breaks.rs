//! Break points of the constraint chains: polygon vertices, segment end points, boundary
//! touches and segment–segment junctions; merging of points closer than the tolerance.

use super::predicates::{dist, lerp, point_in_polygon, project, segment_hit, SegHit};
use super::validate::{finite, Polygon};
use super::{MeshError, MeshSpec};

/// Union-find over point ids; the smallest id of a class is its root.
pub(super) struct Classes(pub Vec<usize>);

impl Classes {
    pub fn find(&mut self, mut i: usize) -> usize {
        while self.0[i] != i {
            self.0[i] = self.0[self.0[i]];
            i = self.0[i];
        }
        i
    }
    pub fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            let (lo, hi) = (ra.min(rb), ra.max(rb));
            self.0[hi] = lo;
        }
    }
}

/// A constraint chain before pre-splitting: break points `(parameter, point id)`.
pub(super) struct Chain {
    pub breaks: Vec<(f64, usize)>,
}

impl Chain {
    /// The break points along the chain with each point replaced by its class in `cls` (points
    /// merged as one), in order of parameter, one per class.
    pub fn merged_breaks(&self, cls: &mut Classes) -> Vec<(f64, usize)> {
        let mut b: Vec<(f64, usize)> = self
            .breaks
            .iter()
            .map(|&(t, id)| (t, cls.find(id)))
            .collect();
        b.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        b.dedup_by_key(|x| x.1);
        b
    }
}

/// Break points of all constraint chains (polygon edges, then extra segments).
pub(super) struct Breaks {
    pub pts: Vec<[f64; 2]>,
    pub boundary: Vec<Chain>,
    pub segments: Vec<Chain>,
}

pub(super) fn collect_breaks(poly: &Polygon, spec: &MeshSpec) -> Result<Breaks, MeshError> {
    let n = poly.v.len();
    let tol = poly.tol;
    let mut pts: Vec<[f64; 2]> = poly.v.clone();
    let mut boundary: Vec<Chain> = (0..n)
        .map(|i| Chain {
            breaks: vec![(0.0, i), (1.0, (i + 1) % n)],
        })
        .collect();
    let segs = &spec.extra_segments;
    let mut segments: Vec<Chain> = Vec::with_capacity(segs.len());
    for (index, s) in segs.iter().enumerate() {
        let bad = |reason: String| MeshError::BadSegment {
            index,
            ax: s[0][0],
            ay: s[0][1],
            bx: s[1][0],
            by: s[1][1],
            reason,
        };
        finite(|| format!("extra segment {index}"), s[0])?;
        finite(|| format!("extra segment {index}"), s[1])?;
        if dist(s[0], s[1]) <= tol {
            return Err(bad("has zero length".into()));
        }
        let mut ids = [usize::MAX; 2];
        for (k, &p) in s.iter().enumerate() {
            // On a polygon vertex, on a polygon edge, or strictly inside?
            let mut id = None;
            for (i, &vi) in poly.v.iter().enumerate() {
                if dist(p, vi) <= tol {
                    id = Some(i);
                    break;
                }
            }
            if id.is_none() {
                for (i, chain) in boundary.iter_mut().enumerate() {
                    let (a, b) = (poly.v[i], poly.v[(i + 1) % n]);
                    let (t, d) = project(p, a, b);
                    if d <= tol {
                        let t = t.clamp(0.0, 1.0);
                        pts.push(lerp(a, b, t));
                        let pid = pts.len() - 1;
                        chain.breaks.push((t, pid));
                        id = Some(pid);
                        break;
                    }
                }
            }
            let id = match id {
                Some(id) => id,
                None => {
                    if !point_in_polygon(p, &poly.v) {
                        return Err(bad(format!(
                            "end point ({}, {}) lies outside the domain polygon; clip the segment to the domain",
                            p[0], p[1]
                        )));
                    }
                    pts.push(p);
                    pts.len() - 1
                }
            };
            ids[k] = id;
        }
        // Against the polygon edges: only the segment's end points may touch the boundary.
        let len = dist(s[0], s[1]);
        for i in 0..n {
            let (a, b) = (poly.v[i], poly.v[(i + 1) % n]);
            match segment_hit(s[0], s[1], a, b, tol) {
                SegHit::None => {}
                SegHit::Overlap => {
                    return Err(bad(format!(
                        "runs along boundary edge {i}; boundary parts are set with edge_parts, not extra segments"
                    )))
                }
                SegHit::Point { t, .. } => {
                    if t * len > tol && (1.0 - t) * len > tol {
                        let x = lerp(s[0], s[1], t);
                        return Err(bad(format!(
                            "crosses or touches boundary edge {i} at ({}, {}); clip the segment to the domain (end points may lie on the boundary)",
                            x[0], x[1]
                        )));
                    }
                }
            }
        }
        let mid = lerp(s[0], s[1], 0.5);
        if !point_in_polygon(mid, &poly.v) {
            return Err(bad("lies outside the domain polygon".into()));
        }
        segments.push(Chain {
            breaks: vec![(0.0, ids[0]), (1.0, ids[1])],
        });
    }
    add_junctions(segs, tol, &mut pts, &mut segments)?;
    Ok(Breaks {
        pts,
        boundary,
        segments,
    })
}

/// Merge points closer than `tol` (m); returns the class map.
pub(super) fn merge_close(pts: &[[f64; 2]], tol: f64) -> Classes {
    let mut cls = Classes((0..pts.len()).collect());
    let mut order: Vec<usize> = (0..pts.len()).collect();
    order.sort_by(|&a, &b| pts[a][0].total_cmp(&pts[b][0]).then(a.cmp(&b)));
    for (ii, &i) in order.iter().enumerate() {
        for &j in &order[ii + 1..] {
            if pts[j][0] - pts[i][0] > tol {
                break;
            }
            if dist(pts[i], pts[j]) <= tol {
                cls.union(i, j);
            }
        }
    }
    cls
}

/// Segment–segment intersections: X junctions get a new shared point, T junctions reuse the
/// touching end point; each is a break point of both segments.
fn add_junctions(
    segs: &[[[f64; 2]; 2]],
    tol: f64,
    pts: &mut Vec<[f64; 2]>,
    segments: &mut [Chain],
) -> Result<(), MeshError> {
    for j in 0..segs.len() {
        for k in (j + 1)..segs.len() {
            let (a, b, c, d) = (segs[j][0], segs[j][1], segs[k][0], segs[k][1]);
            match segment_hit(a, b, c, d, tol) {
                SegHit::None => {}
                SegHit::Overlap => {
                    return Err(MeshError::BadSegment {
                        index: k,
                        ax: c[0],
                        ay: c[1],
                        bx: d[0],
                        by: d[1],
                        reason: format!(
                        "overlaps extra segment {j}; merge collinear overlapping segments into one"
                    ),
                    })
                }
                SegHit::Point { t, u } => {
                    let (lj, lk) = (dist(a, b), dist(c, d));
                    let end_j = if t * lj <= tol {
                        Some(0)
                    } else if (1.0 - t) * lj <= tol {
                        Some(1)
                    } else {
                        None
                    };
                    let end_k = if u * lk <= tol {
                        Some(0)
                    } else if (1.0 - u) * lk <= tol {
                        Some(1)
                    } else {
                        None
                    };
                    let id = match (end_j, end_k) {
                        (Some(e), _) => segments[j].breaks[e].1,
                        (None, Some(e)) => segments[k].breaks[e].1,
                        (None, None) => {
                            pts.push(lerp(a, b, t));
                            pts.len() - 1
                        }
                    };
                    segments[j].breaks.push((t, id));
                    segments[k].breaks.push((u, id));
                }
            }
        }
    }
    Ok(())
}
