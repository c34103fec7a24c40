//! Conversion of the decoded raw case into the clean types, with every range and consistency
//! check: [`convert`] takes the sections in a fixed order (the first error found is the one
//! reported), one module per section of the case file.

mod boundary;
mod check;
mod domain;
mod exact;
mod flow;
mod material;
mod mesh;
mod output;
mod segments;
mod time;
mod wells;

use std::path::Path;

use super::raw::{RawCase, RawLoads, RawMesh, RawPhysics};
use super::{Case, CaseError, Ctx, Geometry, Loads, Physics};
use check::vec2;

pub(crate) use check::{num, pt, unique_name};
pub(crate) use segments::even_odd;

pub(crate) fn convert(ctx: &Ctx, raw: RawCase, origin: &Path) -> Result<Case, CaseError> {
    let physics = physics(ctx, raw.physics)?;

    let mesh = raw.mesh.unwrap_or(RawMesh {
        size: None,
        min_angle: None,
        file: None,
        refine: None,
    });
    let geometry = domain::geometry(ctx, raw.domain, &mesh, origin)?;
    let mesh = mesh::mesh_controls(ctx, mesh, matches!(geometry, Geometry::MeshFile(_)))?;

    let material = material::material(ctx, raw.material, physics)?;
    let fluid = flow::fluid(ctx, raw.fluid, physics)?;
    let flow = flow::flow_controls(ctx, raw.flow)?;
    let loads = loads(ctx, raw.loads)?;
    let exact = exact::exact(ctx, raw.exact, physics)?;

    let part_names = match &geometry {
        Geometry::Polygon { part_names, .. } => Some(part_names.as_slice()),
        Geometry::MeshFile(_) => None,
    };
    let boundary = boundary::boundaries(ctx, raw.boundary, part_names, exact.as_ref(), physics)?;
    let vertices = match &geometry {
        Geometry::Polygon { vertices, .. } => Some(vertices.as_slice()),
        Geometry::MeshFile(_) => None,
    };
    let wells = wells::wells(ctx, raw.well, physics, vertices)?;
    let fractures = super::fracture::fractures(ctx, raw.fracture, &geometry, physics)?;
    if physics.flow {
        flow::singular_check(ctx, &material, fluid.as_ref(), physics, &boundary, &wells)?;
    }

    let time = time::time(ctx, raw.time)?;
    let output = output::output(ctx, raw.output, origin)?;

    Ok(Case {
        title: raw.title,
        description: raw.description,
        physics,
        geometry,
        mesh,
        material,
        loads,
        boundary,
        exact,
        time,
        output,
        source: origin.to_path_buf(),
        fluid,
        flow,
        wells,
        fractures,
    })
}

/// `[physics]`: mechanics on and flow off by default; at least one of them on.
fn physics(ctx: &Ctx, raw: Option<RawPhysics>) -> Result<Physics, CaseError> {
    let physics = match raw {
        Some(p) => Physics {
            mechanics: p.mechanics.unwrap_or(true),
            flow: p.flow.unwrap_or(false),
        },
        None => Physics {
            mechanics: true,
            flow: false,
        },
    };
    if !physics.mechanics && !physics.flow {
        return Err(ctx.invalid(
            "physics",
            "both mechanics and flow are off, so there is nothing to simulate",
            "set `mechanics = true` or `flow = true` under [physics]",
        ));
    }
    Ok(physics)
}

/// `[loads]`: gravity and a body force, zero by default.
fn loads(ctx: &Ctx, raw: Option<RawLoads>) -> Result<Loads, CaseError> {
    let loads = match raw {
        Some(l) => Loads {
            gravity: vec2(
                ctx,
                "loads.gravity",
                l.gravity.unwrap_or([0.0; 2]),
                " in m/s^2",
            )?,
            body_force: vec2(
                ctx,
                "loads.body_force",
                l.body_force.unwrap_or([0.0; 2]),
                " in N/m^3",
            )?,
        },
        None => Loads {
            gravity: [0.0; 2],
            body_force: [0.0; 2],
        },
    };
    Ok(loads)
}
