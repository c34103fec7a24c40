//! Angle, area and edge-length statistics of a mesh.

use super::predicates::dist;
use crate::mesh::Mesh;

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
