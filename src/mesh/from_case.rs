//! The mesh of a case: the built-in mesher on the case's polygon and fractures, or a Gmsh file.

use super::{gmsh, mesher, Mesh};
use crate::case::{Case, Geometry};
use crate::error::AppError;

/// Builds or reads the mesh of a case.
pub fn build_mesh(case: &Case) -> Result<Mesh, AppError> {
    let src = case.source.display();
    let mesh = match &case.geometry {
        Geometry::Polygon {
            vertices,
            edge_parts,
            part_names,
        } => {
            let spec = mesher::MeshSpec {
                vertices: vertices.clone(),
                edge_parts: edge_parts.clone(),
                part_names: part_names.clone(),
                size: case.mesh.size.unwrap_or(0.0),
                min_angle_deg: case.mesh.min_angle,
                refine: case
                    .mesh
                    .refine
                    .iter()
                    .map(|r| mesher::SizePoint {
                        point: r.point,
                        size: r.size,
                        radius: r.radius,
                    })
                    .collect(),
                extra_segments: crate::scene::fracture_segments(case),
            };
            mesher::mesh_polygon(&spec)
                .map_err(|e| AppError::Input(format!("{src}: [domain]/[mesh]: {e}")))?
        }
        Geometry::MeshFile(path) => {
            let mut m = gmsh::read_msh(path)
                .map_err(|e| AppError::Input(format!("{src}: mesh.file: {e}")))?;
            let names: Vec<&str> = case.fractures.iter().map(|f| f.name.as_str()).collect();
            gmsh::fractures_from_curves(&mut m, &names).map_err(|e| {
                AppError::Input(format!("{src}: mesh.file `{}`: {e}", path.display()))
            })?;
            m
        }
    };
    case.check_parts(&mesh.part_names)
        .map_err(|e| AppError::Input(e.to_string()))?;
    Ok(mesh)
}
