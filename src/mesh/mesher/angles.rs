//! Angles between input features (polygon edges and extra segments) that meet at a point: where
//! such an angle is below the requested minimum, the triangles inside it keep angles below it too
//! (the constraints cannot be moved), and the mesher reports them.

use super::breaks::{merge_close, Breaks};
use super::predicates::{dist, point_in_polygon, polygon_signed_area};
use super::validate::Polygon;
use super::MeshSpec;

/// An input feature of a [`MeshSpec`](super::MeshSpec).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Feature {
    /// Polygon edge `i` (from vertex `i` to vertex `i + 1`, in the order of `vertices`).
    Boundary(usize),
    /// Extra segment `k` (index into `extra_segments`).
    Segment(usize),
}

impl std::fmt::Display for Feature {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Feature::Boundary(i) => write!(f, "polygon edge {i}"),
            Feature::Segment(k) => write!(f, "extra segment {k}"),
        }
    }
}

/// An angle inside the domain between two input features meeting at a point, below the requested
/// minimum angle: triangles between the two features may have angles down to about this one.
#[derive(Clone, Debug, PartialEq)]
pub struct InputAngle {
    /// The point where the features meet (m).
    pub at: [f64; 2],
    /// The angle between them, inside the domain (degrees).
    pub angle_deg: f64,
    /// The two features.
    pub between: [Feature; 2],
}

impl std::fmt::Display for InputAngle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let [a, b] = self.between;
        let (x, y) = (self.at[0], self.at[1]);
        match (a, b) {
            (Feature::Boundary(i), Feature::Boundary(j)) => {
                let v = if j == i + 1 { j } else { i };
                write!(
                    f,
                    "domain angle of {:.3} degrees at ({x}, {y}) (polygon edges {i} and {j}, vertex {v})",
                    self.angle_deg
                )
            }
            _ => write!(
                f,
                "{a} and {b} meet at an angle of {:.3} degrees at ({x}, {y})",
                self.angle_deg
            ),
        }
    }
}

/// One constraint direction leaving a point: angle (rad), feature, length of the piece (m).
type Ray = (f64, Feature, f64);

/// Every angle below `spec.min_angle_deg` between consecutive constraint pieces around a break
/// point, measured inside the domain; sorted by angle, smallest first.
pub(super) fn small_input_angles(poly: &Polygon, br: &Breaks, spec: &MeshSpec) -> Vec<InputAngle> {
    let n = poly.v.len();
    // `poly` is CCW; its edge k is edge n-2-k of the spec when the spec is clockwise.
    let reversed = polygon_signed_area(&spec.vertices) < 0.0;
    let spec_edge = |k: usize| if reversed { (2 * n - 2 - k) % n } else { k };
    let mut cls = merge_close(&br.pts, poly.tol);
    let mut rays: Vec<Vec<Ray>> = vec![Vec::new(); br.pts.len()];
    let chains = br
        .boundary
        .iter()
        .enumerate()
        .map(|(k, c)| (Feature::Boundary(spec_edge(k)), c))
        .chain(
            br.segments
                .iter()
                .enumerate()
                .map(|(k, c)| (Feature::Segment(k), c)),
        );
    for (feature, chain) in chains {
        let b = chain.merged_breaks(&mut cls);
        for w in b.windows(2) {
            let (p, q) = (br.pts[w[0].1], br.pts[w[1].1]);
            let len = dist(p, q);
            rays[w[0].1].push(((q[1] - p[1]).atan2(q[0] - p[0]), feature, len));
            rays[w[1].1].push(((p[1] - q[1]).atan2(p[0] - q[0]), feature, len));
        }
    }
    let limit = spec.min_angle_deg.to_radians();
    let mut out = Vec::new();
    for (id, r) in rays.iter_mut().enumerate() {
        if r.len() < 2 {
            continue;
        }
        r.sort_by(|a, b| a.0.total_cmp(&b.0));
        for k in 0..r.len() {
            let (a, b) = (r[k], r[(k + 1) % r.len()]);
            let mut sector = b.0 - a.0;
            if sector <= 0.0 {
                sector += std::f64::consts::TAU;
            }
            if sector >= limit || a.1 == b.1 {
                continue;
            }
            // Inside the domain? Probe along the bisector, well within both pieces.
            let mid = a.0 + 0.5 * sector;
            let p = br.pts[id];
            let d = 1e-3 * a.2.min(b.2);
            if point_in_polygon([p[0] + d * mid.cos(), p[1] + d * mid.sin()], &poly.v) {
                let mut between = [a.1, b.1];
                between.sort();
                out.push(InputAngle {
                    at: p,
                    angle_deg: sector.to_degrees(),
                    between,
                });
            }
        }
    }
    out.sort_by(|a, b| a.angle_deg.total_cmp(&b.angle_deg));
    out
}
