//! Constrained Delaunay mesher of a simple polygon (with optional internal constraint segments).
//!
//! Pipeline (all steps deterministic: same input, bit-identical output):
//! 1. validate the input (polygon simple, sizes positive, segments inside) and orient it CCW;
//! 2. collect the break points of every constraint chain: polygon vertices, segment end points,
//!    points where segments touch the boundary, segment–segment intersections (X and T junctions),
//!    and the input angles below the angle limit (the only places where triangles may stay below it);
//! 3. pre-split every chain piece at spacing <= local size h(x), so boundary parts conform; with
//!    segments, surround the domain by a rectangular constraint frame (see `add_frame`);
//! 4. load a constrained Delaunay triangulation (`spade`) and refine it (Ruppert/Chew) with the
//!    angle limit and the global area limit `sqrt(3)/4 size²`; local grading (size points) is done
//!    by inserting centroids of too large triangles and refining again, until no triangle exceeds
//!    its local area limit `sqrt(3)/4 h(centroid)²`; triangles spade leaves below the angle limit
//!    that no small input angle explains are repaired (circumcentre, or split of the constraint
//!    piece it encroaches on) and refined again; refinement that cannot finish is reported with
//!    the input feature responsible (`diagnose`);
//! 5. drop the triangles outside the polygon, renumber nodes and cells along a Hilbert curve, and
//!    recover boundary edges and segment pieces by walking the constraint chains.

mod angles;
mod breaks;
mod chains;
mod diagnose;
mod error;
mod extract;
mod predicates;
mod quality;
mod repair;
mod size;
mod triangulate;
mod validate;

pub use angles::{Feature, InputAngle};
pub use error::MeshError;
pub(crate) use extract::hilbert_key;
pub use quality::{quality, MeshQuality};

use super::Mesh;
use size::{SizeField, SQRT3_4};
use spade::{ConstrainedDelaunayTriangulation, Point2};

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

/// Upper limit on the estimated number of triangles.
const MAX_CELLS: f64 = 2.0e8;

/// Mesh the polygon of `spec` (see the module documentation for the algorithm).
///
/// The result has CCW triangles, every boundary edge exactly once (domain on its left, tagged with
/// the part of the polygon edge it lies on, listed polygon edge by polygon edge), and the pieces
/// of `extra_segments` in [`Mesh::constraint_edges`]. The minimum angle reaches `min_angle_deg`
/// except next to small input angles (between boundary edges and/or segments), which are kept.
pub fn mesh_polygon(spec: &MeshSpec) -> Result<Mesh, MeshError> {
    mesh_polygon_with_angles(spec).map(|(mesh, _)| mesh)
}

/// [`mesh_polygon`], and the input angles below `min_angle_deg` (smallest first): the only places
/// where triangles may have angles below `min_angle_deg`.
pub fn mesh_polygon_with_angles(spec: &MeshSpec) -> Result<(Mesh, Vec<InputAngle>), MeshError> {
    let poly = validate::validate_polygon(spec)?;
    validate::validate_size_points(spec)?;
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

    let br = breaks::collect_breaks(&poly, spec)?;
    let angles = angles::small_input_angles(&poly, &br, spec);
    let mut cons = triangulate::presplit_chains(&poly, &br, &hfield)?;
    // An axis-parallel rectangle's boundary splits exactly: it is its own hull, without a frame.
    if !spec.extra_segments.is_empty() && !axis_parallel_rectangle(&poly.v) {
        let outside = triangulate::add_frame(&mut cons, &poly, spec.size);
        estimate += outside / (SQRT3_4 * spec.size * spec.size);
    }
    let forced = repair::Forced::new(spec, &angles);
    let named = |e: MeshError| match e {
        MeshError::Stuck { x, y, .. } => forced.error_at([x, y]),
        e => e,
    };
    let mut cdt = triangulate::load(&cons).map_err(named)?;
    let excluded =
        triangulate::refine(&mut cdt, &cons, estimate, spec, &hfield, &forced).map_err(named)?;
    let mesh = extract::extract(&cdt, &excluded, &poly, &cons.poly_vid, &cons.seg_vid, spec)
        .map_err(named)?;
    Ok((mesh, angles))
}

/// Whether the polygon `v` is a rectangle with sides parallel to the axes (4 vertices, each side
/// exactly horizontal or vertical).
fn axis_parallel_rectangle(v: &[[f64; 2]]) -> bool {
    v.len() == 4
        && (0..4).all(|k| {
            let (a, b) = (v[k], v[(k + 1) % 4]);
            (a[0] == b[0]) != (a[1] == b[1])
        })
}
