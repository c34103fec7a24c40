//! `[mesh]`: the mesh controls of a `[domain]` polygon (size, minimum angle, local refinement).

use super::super::raw::RawMesh;
use super::super::{CaseError, Ctx, MeshControls, Refine, DEFAULT_MIN_ANGLE, MIN_ANGLE_RANGE};
use super::check::{num, positive, vec2};

pub(super) fn mesh_controls(
    ctx: &Ctx,
    mesh: RawMesh,
    from_file: bool,
) -> Result<MeshControls, CaseError> {
    if from_file {
        for (key, given) in [
            ("mesh.size", mesh.size.is_some()),
            ("mesh.min_angle", mesh.min_angle.is_some()),
            ("mesh.refine", mesh.refine.is_some()),
        ] {
            if given {
                return Err(ctx.invalid(
                    key,
                    "has no effect when the mesh is read from mesh.file",
                    "remove it, or give a [domain] polygon instead of mesh.file",
                ));
            }
        }
        return Ok(MeshControls {
            size: None,
            min_angle: DEFAULT_MIN_ANGLE,
            refine: Vec::new(),
        });
    }
    let Some(size) = mesh.size else {
        return Err(CaseError::Missing {
            location: ctx.at("mesh"),
            key: "mesh.size".into(),
            fix: "add `size = 0.05` (target edge length, m) under [mesh]".into(),
        });
    };
    let size = positive(ctx, "mesh.size", size, " (target edge length in m)")?;
    let min_angle = mesh.min_angle.unwrap_or(DEFAULT_MIN_ANGLE);
    let (lo, hi) = MIN_ANGLE_RANGE;
    if !(min_angle.is_finite() && (lo..=hi).contains(&min_angle)) {
        return Err(ctx.invalid(
            "mesh.min_angle",
            format!(
                "{} degrees is out of range [{lo}, {hi}]: below {lo} triangles get too poor for accurate stresses and two-point fluxes, above {hi} Delaunay refinement may not terminate",
                num(min_angle)
            ),
            format!("give a value in [{lo}, {hi}], e.g. the default {DEFAULT_MIN_ANGLE}"),
        ));
    }
    let mut refine = Vec::new();
    for (i, r) in mesh.refine.unwrap_or_default().into_iter().enumerate() {
        let key = format!("mesh.refine.{i}");
        let point = vec2(ctx, &format!("{key}.point"), r.point, " in m")?;
        let rsize = positive(ctx, &format!("{key}.size"), r.size, " in m")?;
        let radius = positive(ctx, &format!("{key}.radius"), r.radius, " in m")?;
        if rsize > size {
            return Err(ctx.invalid(
                &format!("{key}.size"),
                format!(
                    "{} is larger than mesh.size = {}, so it would not refine anything",
                    num(rsize),
                    num(size)
                ),
                "give a local size smaller than mesh.size",
            ));
        }
        refine.push(Refine {
            point,
            size: rsize,
            radius,
        });
    }
    Ok(MeshControls {
        size: Some(size),
        min_angle,
        refine,
    })
}
