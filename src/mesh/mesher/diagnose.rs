//! Naming the input feature responsible when refinement cannot finish at a point: a small angle
//! between features, two features closer than the cells can resolve, or cells below the
//! floating-point resolution of the coordinates.

use super::angles::{Feature, InputAngle};
use super::predicates::{dist, project, segment_hit, SegHit};
use super::{MeshError, MeshSpec};

fn feature_segment(spec: &MeshSpec, f: Feature) -> [[f64; 2]; 2] {
    let v = &spec.vertices;
    match f {
        Feature::Boundary(i) => [v[i], v[(i + 1) % v.len()]],
        Feature::Segment(k) => spec.extra_segments[k],
    }
}

/// Smallest distance between two segments that do not meet (m), and a point of the gap.
fn gap(a: [[f64; 2]; 2], b: [[f64; 2]; 2]) -> Option<(f64, [f64; 2])> {
    if segment_hit(a[0], a[1], b[0], b[1], 0.0) != SegHit::None {
        return None;
    }
    let cands = [
        (project(a[0], b[0], b[1]).1, a[0]),
        (project(a[1], b[0], b[1]).1, a[1]),
        (project(b[0], a[0], a[1]).1, b[0]),
        (project(b[1], a[0], a[1]).1, b[1]),
    ];
    cands.into_iter().min_by(|x, y| x.0.total_cmp(&y.0))
}

/// The error for refinement that cannot finish near `at`, naming the nearest input cause.
pub(super) fn refinement_error(spec: &MeshSpec, angles: &[InputAngle], at: [f64; 2]) -> MeshError {
    let scale = spec
        .vertices
        .iter()
        .fold(0.0f64, |s, p| s.max(p[0].abs()).max(p[1].abs()));
    let n = spec.vertices.len();
    let features: Vec<Feature> = (0..n)
        .map(Feature::Boundary)
        .chain((0..spec.extra_segments.len()).map(Feature::Segment))
        .collect();
    // Features passing near `at`, nearest first.
    let mut near: Vec<(f64, Feature)> = features
        .iter()
        .map(|&f| {
            let s = feature_segment(spec, f);
            (project(at, s[0], s[1]).1, f)
        })
        .collect();
    near.sort_by(|a, b| a.0.total_cmp(&b.0));
    let reach = near.first().map_or(0.0, |x| x.0) + spec.size;
    // The closest pair of features near `at` that do not meet.
    let mut best_gap: Option<(f64, [f64; 2], Feature, Feature)> = None;
    for (i, &(di, fi)) in near.iter().enumerate() {
        if di > reach {
            break;
        }
        for &(dj, fj) in &near[i + 1..] {
            if dj > reach {
                break;
            }
            let g = gap(feature_segment(spec, fi), feature_segment(spec, fj));
            if let Some((d, p)) = g {
                if best_gap.map_or(true, |b| d < b.0) {
                    best_gap = Some((d, p, fi, fj));
                }
            }
        }
    }
    let angle = angles
        .iter()
        .filter(|a| dist(a.at, at) <= reach.max(2.0 * spec.size))
        .min_by(|a, b| a.angle_deg.total_cmp(&b.angle_deg));
    let (cause, fix) = match (angle, best_gap) {
        (_, Some((d, p, a, b)))
            if d < 0.5 * spec.size && angle.map_or(true, |x| x.angle_deg > 5.0) =>
        {
            (
                format!(
                "{a} and {b} pass {d:.3e} m from each other at ({}, {}), far below mesh.size = {}",
                p[0], p[1], spec.size
            ),
                "move them apart or let them meet",
            )
        }
        (Some(a), _) => (
            a.to_string(),
            "widen that angle, or lower mesh.min_angle (e.g. to 20)",
        ),
        (None, Some((d, p, a, b))) => (
            format!(
                "{a} and {b} pass {d:.3e} m from each other at ({}, {})",
                p[0], p[1]
            ),
            "move them apart or let them meet, or lower mesh.min_angle (e.g. to 20)",
        ),
        (None, None) => match near.first() {
            Some(&(_, f)) => (format!("next to {f}"), "lower mesh.min_angle (e.g. to 20)"),
            None => ("no input feature nearby".into(), "lower mesh.min_angle"),
        },
    };
    let fix = if best_gap.is_some_and(|g| g.0 < 1e-9 * scale) {
        "the coordinates (up to {scale:e} m) are too large for cells this small: shift the domain near the origin, or move the features apart"
            .replace("{scale:e}", &format!("{scale:e}"))
    } else {
        fix.to_string()
    };
    MeshError::Refinement {
        x: at[0],
        y: at[1],
        cause,
        fix,
    }
}
