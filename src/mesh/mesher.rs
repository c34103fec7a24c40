//! Constrained Delaunay mesher of a simple polygon (with optional internal constraint segments).
//!
//! Pipeline (all steps deterministic: same input, bit-identical output):
//! 1. validate the input (polygon simple, sizes positive, segments inside) and orient it CCW;
//! 2. collect the break points of every constraint chain: polygon vertices, segment end points,
//!    points where segments touch the boundary, segment–segment intersections (X and T junctions);
//! 3. pre-split every chain piece at spacing <= local size h(x), so boundary parts conform;
//! 4. bulk-load a constrained Delaunay triangulation (`spade`) and refine it (Ruppert/Chew) with the
//!    angle limit and the global area limit `sqrt(3)/4 size²`; local grading (size points) is done
//!    by inserting centroids of too large triangles and refining again, until no triangle exceeds
//!    its local area limit `sqrt(3)/4 h(centroid)²`;
//! 5. drop the triangles outside the polygon, renumber nodes and cells along a Hilbert curve, and
//!    recover boundary edges and segment pieces by walking the constraint chains.

mod predicates;

use super::{BoundaryEdge, Mesh, NodeId};
use predicates::{
    dist, dot, hilbert_index, lerp, orient, point_in_polygon, polygon_signed_area, project,
    segment_hit, sub, SegHit,
};
use spade::handles::{FixedFaceHandle, FixedVertexHandle, InnerTag};
use spade::{
    AngleLimit, ConstrainedDelaunayTriangulation, Point2, RefinementParameters, Triangulation,
};
use std::panic::AssertUnwindSafe;
use std::path::PathBuf;

type Cdt = ConstrainedDelaunayTriangulation<Point2<f64>>;

/// A local mesh-size request: target edge length `size` (m) within distance `radius` (m) of
/// `point` (m), grading linearly to the global size between `radius` and `2 * radius`.
#[derive(Clone, Debug, PartialEq)]
pub struct SizePoint {
    /// Centre of the refined region (m).
    pub point: [f64; 2],
    /// Target edge length near the point (m); must be positive.
    pub size: f64,
    /// Radius of the fully refined disc, and width of the grading ring (m); must be >= 0.
    pub radius: f64,
}

/// Input of [`mesh_polygon`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshSpec {
    /// Domain polygon (m), clockwise or counter-clockwise, without repeating the first vertex.
    pub vertices: Vec<[f64; 2]>,
    /// Part id of polygon edge `i` (from vertex `i` to vertex `i+1 mod n`); `len == vertices.len()`.
    pub edge_parts: Vec<u32>,
    /// Names of the boundary parts (index = part id).
    pub part_names: Vec<String>,
    /// Global target edge length (m).
    pub size: f64,
    /// Minimum angle requested from the refinement (degrees), e.g. 28; at most 33.
    pub min_angle_deg: f64,
    /// Optional local size requests.
    pub refine: Vec<SizePoint>,
    /// Internal constraint segments (m), e.g. future fractures. Each becomes a chain of mesh edges
    /// (see [`Mesh::constraint_edges`]). They must lie inside the domain; end points may lie on the
    /// boundary; segments may cross or touch each other (X and T junctions), but not overlap.
    pub extra_segments: Vec<[[f64; 2]; 2]>,
}

/// Errors of mesh generation and mesh import. Messages say what is wrong and how to fix it.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    #[error("domain polygon has {0} vertices; at least 3 are needed")]
    TooFewVertices(usize),
    #[error("edge_parts has {got} entries but the polygon has {expected} edges (one part id per edge i: vertex i -> vertex i+1)")]
    EdgePartsLength { expected: usize, got: usize },
    #[error("polygon edge {edge} has part id {part} but only {num_parts} part names are given")]
    UnknownPart {
        edge: usize,
        part: u32,
        num_parts: usize,
    },
    #[error("{what} is not finite: {value}")]
    NotFinite { what: String, value: String },
    #[error("polygon vertices {i} and {j} coincide at ({x}, {y}); remove the repeated vertex")]
    RepeatedVertex { i: usize, j: usize, x: f64, y: f64 },
    #[error("domain polygon has zero area (all vertices on one line?)")]
    ZeroArea,
    #[error("domain polygon is self-intersecting: edge {e1} (({a1x},{a1y})-({b1x},{b1y})) {how} edge {e2} (({a2x},{a2y})-({b2x},{b2y})); list the vertices in order around the boundary")]
    SelfIntersecting {
        e1: usize,
        a1x: f64,
        a1y: f64,
        b1x: f64,
        b1y: f64,
        e2: usize,
        a2x: f64,
        a2y: f64,
        b2x: f64,
        b2y: f64,
        how: &'static str,
    },
    #[error("mesh size must be positive and finite, got {0}")]
    BadSize(f64),
    #[error("min_angle_deg must be in [0, 33] degrees (above about 30 the refinement may not terminate), got {0}")]
    BadAngle(f64),
    #[error("refine point {index}: {reason}")]
    BadSizePoint { index: usize, reason: String },
    #[error("extra segment {index} (({ax},{ay})-({bx},{by})): {reason}")]
    BadSegment {
        index: usize,
        ax: f64,
        ay: f64,
        bx: f64,
        by: f64,
        reason: String,
    },
    #[error("the requested sizes would create about {estimate:.3e} triangles (limit {limit:.1e}); increase `size` or the refine sizes")]
    TooManyCells { estimate: f64, limit: f64 },
    #[error("triangulation failed: {0}")]
    Triangulation(String),
    #[error("mesh refinement did not complete within {budget} additional vertices; lower min_angle_deg (e.g. to 25-28) or check for tiny input features (very short edges, near-touching segments)")]
    RefinementIncomplete { budget: usize },
    #[error("internal mesher error: {0}")]
    Internal(String),
    #[error("{path}: cannot read file: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: not a valid Gmsh MSH 4.1 file: {msg}")]
    MshParse { path: PathBuf, msg: String },
    #[error("{path}: {msg}")]
    Msh { path: PathBuf, msg: String },
}

/// Quality figures of a triangle mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshQuality {
    /// Smallest interior angle over all triangles (degrees).
    pub min_angle_deg: f64,
    /// Largest interior angle over all triangles (degrees).
    pub max_angle_deg: f64,
    /// Smallest triangle area (m²).
    pub min_area: f64,
    /// Longest edge (m).
    pub max_edge: f64,
    /// Number of triangles.
    pub num_cells: usize,
}

/// Angle, area and edge-length statistics of `mesh`.
pub fn quality(mesh: &Mesh) -> MeshQuality {
    let mut q = MeshQuality {
        min_angle_deg: f64::INFINITY,
        max_angle_deg: 0.0,
        min_area: f64::INFINITY,
        max_edge: 0.0,
        num_cells: mesh.num_cells(),
    };
    for c in 0..mesh.num_cells() {
        let x = mesh.cell_coords(c as u32);
        for a in crate::geometry::angles(&x) {
            q.min_angle_deg = q.min_angle_deg.min(a.to_degrees());
            q.max_angle_deg = q.max_angle_deg.max(a.to_degrees());
        }
        q.min_area = q
            .min_area
            .min(crate::geometry::signed_area(x[0], x[1], x[2]));
        for i in 0..3 {
            q.max_edge = q.max_edge.max(dist(x[i], x[(i + 1) % 3]));
        }
    }
    q
}

/// Local target edge length h(x) (m).
struct SizeField<'a> {
    global: f64,
    points: &'a [SizePoint],
}

impl SizeField<'_> {
    fn at(&self, x: [f64; 2]) -> f64 {
        let mut h = self.global;
        for p in self.points {
            if p.size >= h {
                continue;
            }
            let d = dist(x, p.point);
            let hp = if d <= p.radius {
                p.size
            } else if d < 2.0 * p.radius {
                p.size + (self.global - p.size) * (d - p.radius) / p.radius
            } else {
                continue;
            };
            h = h.min(hp);
        }
        h
    }
}

const SQRT3_4: f64 = 0.433_012_701_892_219_3; // sqrt(3)/4
/// Upper limit on the estimated number of triangles.
const MAX_CELLS: f64 = 2.0e8;

fn finite(what: impl Fn() -> String, p: [f64; 2]) -> Result<(), MeshError> {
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
struct Polygon {
    v: Vec<[f64; 2]>,
    parts: Vec<u32>,
    /// Distance tolerance (m) for "touching": 1e-10 of the bounding-box diagonal.
    tol: f64,
    area: f64,
}

fn validate_polygon(spec: &MeshSpec) -> Result<Polygon, MeshError> {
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
    let tol = 1e-10 * diag;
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

fn validate_size_points(spec: &MeshSpec) -> Result<(), MeshError> {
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

/// Union-find over point ids; the smallest id of a class is its root.
struct Classes(Vec<usize>);

impl Classes {
    fn find(&mut self, mut i: usize) -> usize {
        while self.0[i] != i {
            self.0[i] = self.0[self.0[i]];
            i = self.0[i];
        }
        i
    }
    fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            let (lo, hi) = (ra.min(rb), ra.max(rb));
            self.0[hi] = lo;
        }
    }
}

/// A constraint chain before pre-splitting: break points `(parameter, point id)`.
struct Chain {
    breaks: Vec<(f64, usize)>,
}

/// Break points of all constraint chains (polygon edges, then extra segments).
struct Breaks {
    pts: Vec<[f64; 2]>,
    boundary: Vec<Chain>,
    segments: Vec<Chain>,
}

fn collect_breaks(poly: &Polygon, spec: &MeshSpec) -> Result<Breaks, MeshError> {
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
    // Segment-segment intersections: X junctions get a new shared point, T junctions reuse the
    // touching end point.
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
    Ok(Breaks {
        pts,
        boundary,
        segments,
    })
}

/// Merge points closer than `tol` (m); returns the class map.
fn merge_close(pts: &[[f64; 2]], tol: f64) -> Classes {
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

/// Interior points splitting [a, b] into pieces no longer than the local size.
fn presplit(a: [f64; 2], b: [f64; 2], h: &SizeField, out: &mut Vec<[f64; 2]>) {
    let len = dist(a, b);
    const SAMPLES: usize = 8;
    let (mut hmin, mut hmax) = (f64::INFINITY, 0.0f64);
    for s in 0..=SAMPLES {
        let hs = h.at(lerp(a, b, s as f64 / SAMPLES as f64));
        hmin = hmin.min(hs);
        hmax = hmax.max(hs);
    }
    if len <= hmin * (1.0 + 1e-9) {
        return;
    }
    if hmax <= 1.5 * hmin || len <= 2.0 * hmin {
        let m = (len / hmin).ceil() as usize;
        for k in 1..m {
            out.push(lerp(a, b, k as f64 / m as f64));
        }
    } else {
        let mid = lerp(a, b, 0.5);
        presplit(a, mid, h, out);
        out.push(mid);
        presplit(mid, b, h, out);
    }
}

fn tri_err(e: spade::InsertionError) -> MeshError {
    MeshError::Triangulation(format!(
        "{e:?} (coordinates must be finite and of moderate magnitude)"
    ))
}

/// One piece of a constraint chain: `(from, to, face on the left, undirected edge index)`.
type Piece = (usize, usize, Option<usize>, usize);

/// Mask of the faces outside the domain (indexed by face index): everything not reachable from the
/// left side of the boundary chains without crossing a boundary edge. Interior constraint
/// segments do not separate anything.
fn outside_mask(cdt: &Cdt, poly_vid: &[usize]) -> Result<Vec<bool>, MeshError> {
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
                    return Err(MeshError::Internal(
                        "the domain leaks to the outside: boundary chain not closed".into(),
                    ))
                }
            }
        }
    }
    Ok(inside.into_iter().map(|x| !x).collect())
}

fn vpos(cdt: &Cdt, i: usize) -> [f64; 2] {
    let p = cdt.vertex(FixedVertexHandle::from_index(i)).position();
    [p.x, p.y]
}

/// Walk the chain of constraint edges from vertex `from` to vertex `to` along a straight line.
/// Returns `(a, b, face on the left of a->b, undirected edge index)` per piece, in order.
fn walk(cdt: &Cdt, from: usize, to: usize) -> Result<Vec<Piece>, MeshError> {
    let target = vpos(cdt, to);
    let mut cur = from;
    let mut out = Vec::new();
    for _ in 0..=cdt.num_vertices() {
        if cur == to {
            return Ok(out);
        }
        let cp = vpos(cdt, cur);
        let dv = sub(target, cp);
        let dl = dot(dv, dv).sqrt();
        let mut best: Option<(f64, usize, Option<usize>, usize)> = None;
        for e in cdt.vertex(FixedVertexHandle::from_index(cur)).out_edges() {
            if !e.is_constraint_edge() {
                continue;
            }
            let q = e.to().position();
            let u = sub([q.x, q.y], cp);
            let c = dot(u, dv) / (dot(u, u).sqrt() * dl);
            if best.map_or(true, |b| c > b.0) {
                let face = e.face().as_inner().map(|f| f.fix().index());
                best = Some((
                    c,
                    e.to().fix().index(),
                    face,
                    e.fix().as_undirected().index(),
                ));
            }
        }
        match best {
            Some((c, next, face, ue)) if c > 1.0 - 1e-8 => {
                out.push((cur, next, face, ue));
                cur = next;
            }
            _ => {
                return Err(MeshError::Internal(format!(
                    "constraint chain from ({}, {}) to ({}, {}) is broken at ({}, {})",
                    vpos(cdt, from)[0],
                    vpos(cdt, from)[1],
                    target[0],
                    target[1],
                    cp[0],
                    cp[1]
                )))
            }
        }
    }
    Err(MeshError::Internal(
        "constraint chain walk did not end".into(),
    ))
}

/// Mesh the polygon of `spec` (see the module documentation for the algorithm).
///
/// The result has CCW triangles, every boundary edge exactly once (domain on its left, tagged with
/// the part of the polygon edge it lies on, listed polygon edge by polygon edge), and the pieces
/// of `extra_segments` in [`Mesh::constraint_edges`]. The minimum angle reaches `min_angle_deg`
/// except next to small input angles (between boundary edges and/or segments), which are kept.
pub fn mesh_polygon(spec: &MeshSpec) -> Result<Mesh, MeshError> {
    let poly = validate_polygon(spec)?;
    validate_size_points(spec)?;
    let hfield = SizeField {
        global: spec.size,
        points: &spec.refine,
    };
    // Estimated number of triangles (upper bound), to refuse absurd requests early.
    let mut estimate = poly.area / (SQRT3_4 * spec.size * spec.size);
    for p in &spec.refine {
        if p.size < spec.size {
            let disc = (std::f64::consts::PI * 4.0 * p.radius * p.radius).min(poly.area);
            estimate += disc / (SQRT3_4 * p.size * p.size);
        }
    }
    if !estimate.is_finite() || estimate > MAX_CELLS {
        return Err(MeshError::TooManyCells {
            estimate,
            limit: MAX_CELLS,
        });
    }

    let br = collect_breaks(&poly, spec)?;
    let mut cls = merge_close(&br.pts, poly.tol);
    let mut pts = br.pts.clone();
    let mut edges: Vec<[usize; 2]> = Vec::new();
    // Pre-split each chain; returns its first and last point ids.
    let do_chain = |chain: &Chain,
                    pts: &mut Vec<[f64; 2]>,
                    cls: &mut Classes,
                    edges: &mut Vec<[usize; 2]>|
     -> Option<(usize, usize)> {
        let mut b: Vec<(f64, usize)> = chain
            .breaks
            .iter()
            .map(|&(t, id)| (t, cls.find(id)))
            .collect();
        b.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        b.dedup_by_key(|x| x.1);
        if b.len() < 2 {
            return None;
        }
        let mut buf = Vec::new();
        for w in b.windows(2) {
            let (p, q) = (w[0].1, w[1].1);
            buf.clear();
            presplit(pts[p], pts[q], &hfield, &mut buf);
            let mut prev = p;
            for &x in &buf {
                pts.push(x);
                cls.0.push(pts.len() - 1);
                let id = pts.len() - 1;
                edges.push([prev, id]);
                prev = id;
            }
            edges.push([prev, q]);
        }
        Some((b[0].1, b[b.len() - 1].1))
    };
    for chain in &br.boundary {
        do_chain(chain, &mut pts, &mut cls, &mut edges)
            .ok_or_else(|| MeshError::Internal("a polygon edge collapsed".into()))?;
    }
    let mut seg_ends = Vec::with_capacity(br.segments.len());
    for (index, chain) in br.segments.iter().enumerate() {
        let ends = do_chain(chain, &mut pts, &mut cls, &mut edges).ok_or_else(|| {
            MeshError::Internal(format!("extra segment {index} collapsed to a point"))
        })?;
        seg_ends.push(ends);
    }
    // Compact to class roots (all pre-split points are their own roots).
    let mut load_index = vec![usize::MAX; pts.len()];
    let mut vertices: Vec<Point2<f64>> = Vec::new();
    for i in 0..pts.len() {
        if cls.find(i) == i {
            load_index[i] = vertices.len();
            vertices.push(Point2::new(pts[i][0], pts[i][1]));
        }
    }
    let li = |i: usize, cls: &mut Classes| load_index[cls.find(i)];
    let edges: Vec<[usize; 2]> = edges
        .iter()
        .map(|e| [li(e[0], &mut cls), li(e[1], &mut cls)])
        .filter(|e| e[0] != e[1])
        .collect();
    let poly_vid: Vec<usize> = (0..poly.v.len()).map(|i| li(i, &mut cls)).collect();
    let seg_vid: Vec<(usize, usize)> = seg_ends
        .iter()
        .map(|&(a, b)| (li(a, &mut cls), li(b, &mut cls)))
        .collect();
    let num_loaded = vertices.len();
    // Incremental insertion, not spade's bulk loader: the bulk loader re-inserts the vertices and
    // edges it skipped in the iteration order of a std HashSet (randomly seeded), so the same input
    // gave different meshes from run to run, and on different ranks.
    let mut conflicts: Vec<[usize; 2]> = Vec::new();
    let mut cdt = std::panic::catch_unwind(AssertUnwindSafe(
        || -> Result<Cdt, spade::InsertionError> {
            let mut cdt = Cdt::new();
            let mut handles = Vec::with_capacity(vertices.len());
            for v in vertices {
                handles.push(cdt.insert(v)?);
            }
            for e in &edges {
                let (a, b) = (handles[e[0]], handles[e[1]]);
                if a == b {
                    continue;
                }
                if cdt.can_add_constraint(a, b) {
                    cdt.add_constraint(a, b);
                } else {
                    conflicts.push(*e);
                }
            }
            Ok(cdt)
        },
    ))
    .map_err(|_| MeshError::Triangulation("spade panicked while loading the constraints".into()))?
    .map_err(tri_err)?;
    if cdt.num_vertices() != num_loaded {
        return Err(MeshError::Internal(
            "duplicate points in the constraint set".into(),
        ));
    }
    if let Some(e) = conflicts.first() {
        let (a, b) = (vpos(&cdt, e[0]), vpos(&cdt, e[1]));
        return Err(MeshError::Triangulation(format!(
            "constraint piece ({}, {})-({}, {}) crosses another constraint (nearly touching or crossing segments?)",
            a[0], a[1], b[0], b[1]
        )));
    }

    // Refinement: global limits, then local grading by centroid insertion.
    let budget = (4.0 * estimate) as usize + 10 * num_loaded + 10_000;
    let area_max = SQRT3_4 * spec.size * spec.size;
    let mut last = None;
    for _round in 0..200 {
        let used = cdt.num_vertices() - num_loaded;
        if used >= budget {
            return Err(MeshError::RefinementIncomplete { budget });
        }
        let params = RefinementParameters::<f64>::new()
            .with_angle_limit(AngleLimit::from_deg(spec.min_angle_deg))
            .with_max_allowed_area(area_max)
            // spade's outer-face detection counts constraint crossings (even-odd), which interior
            // segments would confuse: exclude outer faces only without them.
            .exclude_outer_faces(spec.extra_segments.is_empty())
            .with_max_additional_vertices(budget - used);
        let res = std::panic::catch_unwind(AssertUnwindSafe(|| cdt.refine(params)))
            .map_err(|_| {
                MeshError::Triangulation(
                    "spade panicked during refinement (loss of floating-point precision: sizes far below the domain scale?)"
                        .into(),
                )
            })?;
        if !res.refinement_complete {
            return Err(MeshError::RefinementIncomplete { budget });
        }
        let excluded = outside_mask(&cdt, &poly_vid)?;
        let mut inserts = Vec::new();
        if !spec.refine.is_empty() {
            for f in cdt.inner_faces() {
                if excluded[f.fix().index()] {
                    continue;
                }
                let p = f.positions();
                let c = [
                    (p[0].x + p[1].x + p[2].x) / 3.0,
                    (p[0].y + p[1].y + p[2].y) / 3.0,
                ];
                let h = hfield.at(c);
                if f.area() > SQRT3_4 * h * h {
                    inserts.push(c);
                }
            }
        }
        last = Some(excluded);
        if inserts.is_empty() {
            break;
        }
        last = None;
        for c in inserts {
            cdt.insert(Point2::new(c[0], c[1])).map_err(tri_err)?;
        }
    }
    let excluded =
        last.ok_or_else(|| MeshError::Internal("size grading did not converge".into()))?;

    extract(&cdt, &excluded, &poly, &poly_vid, &seg_vid, spec)
}

/// The index along a Hilbert curve (of a 2^16 x 2^16 grid over the box `lo..hi`, stretched to a
/// square) of a point in that box: sorting by it keeps points that are close in space close in
/// the order (the mesher numbers nodes and cells this way; the partition groups cells by it).
pub(crate) fn hilbert_key(lo: [f64; 2], hi: [f64; 2]) -> impl Fn([f64; 2]) -> u64 {
    let ext = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(f64::MIN_POSITIVE);
    move |p: [f64; 2]| {
        let q = |x: f64, l: f64| (((x - l) / ext) * 65535.0).round().clamp(0.0, 65535.0) as u32;
        hilbert_index(q(p[0], lo[0]), q(p[1], lo[1]))
    }
}

fn extract(
    cdt: &Cdt,
    excluded: &[bool],
    poly: &Polygon,
    poly_vid: &[usize],
    seg_vid: &[(usize, usize)],
    spec: &MeshSpec,
) -> Result<Mesh, MeshError> {
    let nv = cdt.num_vertices();
    let mut faces: Vec<(usize, [usize; 3])> = Vec::new();
    // Mesh edges with a single domain triangle; each must be a walked boundary edge.
    let mut open = 0usize;
    for f in cdt.inner_faces() {
        let fi = f.fix().index();
        if excluded[fi] {
            continue;
        }
        faces.push((fi, f.vertices().map(|v| v.fix().index())));
        for e in f.adjacent_edges() {
            let other = e.rev().face().as_inner().map(|g| g.fix().index());
            if other.map_or(true, |g| excluded[g]) {
                open += 1;
            }
        }
    }
    if faces.is_empty() {
        return Err(MeshError::Internal("no triangle inside the polygon".into()));
    }
    let mut used = vec![false; nv];
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for (_, t) in &faces {
        for &v in t {
            if !used[v] {
                used[v] = true;
                let p = vpos(cdt, v);
                for k in 0..2 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
        }
    }
    let key = hilbert_key(lo, hi);
    let mut nodes: Vec<(u64, usize)> = (0..nv)
        .filter(|&v| used[v])
        .map(|v| (key(vpos(cdt, v)), v))
        .collect();
    nodes.sort_unstable();
    let mut new_id = vec![NodeId::MAX; nv];
    let mut points = Vec::with_capacity(nodes.len());
    for (k, &(_, v)) in nodes.iter().enumerate() {
        new_id[v] = k as NodeId;
        points.push(vpos(cdt, v));
    }
    let mut cells: Vec<(u64, usize, [usize; 3])> = faces
        .iter()
        .map(|&(fi, t)| {
            let p = t.map(|v| vpos(cdt, v));
            let c = [
                (p[0][0] + p[1][0] + p[2][0]) / 3.0,
                (p[0][1] + p[1][1] + p[2][1]) / 3.0,
            ];
            (key(c), fi, t)
        })
        .collect();
    cells.sort_unstable();
    let mut face_cell = vec![u32::MAX; excluded.len()];
    let mut triangles = Vec::with_capacity(cells.len());
    for (c, &(_, fi, t)) in cells.iter().enumerate() {
        face_cell[fi] = c as u32;
        let mut tri = t.map(|v| new_id[v]);
        let x = tri.map(|v| points[v as usize]);
        let a = orient(x[0], x[1], x[2]);
        if a < 0.0 {
            tri.swap(1, 2);
        } else if a == 0.0 {
            return Err(MeshError::Internal(format!(
                "degenerate triangle at ({}, {})",
                x[0][0], x[0][1]
            )));
        }
        triangles.push(tri);
    }
    let cell_left = |face: Option<usize>, a: usize, b: usize| -> Result<u32, MeshError> {
        match face.map(|f| face_cell[f]) {
            Some(c) if c != u32::MAX => Ok(c),
            _ => Err(MeshError::Internal(format!(
                "constraint edge ({}, {})-({}, {}) has no domain triangle on its left",
                vpos(cdt, a)[0],
                vpos(cdt, a)[1],
                vpos(cdt, b)[0],
                vpos(cdt, b)[1]
            ))),
        }
    };
    let n = poly.v.len();
    let mut boundary_edges = Vec::new();
    for i in 0..n {
        for (a, b, face, _) in walk(cdt, poly_vid[i], poly_vid[(i + 1) % n])? {
            let cell = cell_left(face, a, b)?;
            boundary_edges.push(BoundaryEdge {
                nodes: [new_id[a], new_id[b]],
                part: poly.parts[i],
                cell,
            });
        }
    }
    // Every mesh edge with a single domain triangle must be one of the walked boundary edges.
    if open != boundary_edges.len() {
        return Err(MeshError::Internal(format!(
            "{open} open mesh edges but {} boundary edges on the polygon",
            boundary_edges.len()
        )));
    }
    let mut constraint_edges = Vec::new();
    for (k, &(a0, b0)) in seg_vid.iter().enumerate() {
        for (a, b, face, _) in walk(cdt, a0, b0)? {
            cell_left(face, a, b)?;
            constraint_edges.push(([new_id[a], new_id[b]], k as u32));
        }
    }
    Ok(Mesh {
        points,
        triangles,
        boundary_edges,
        part_names: spec.part_names.clone(),
        interior_lines: Vec::new(),
        constraint_edges,
    })
}
