//! `[[well]]`: rate and bottom-hole-pressure wells.

use super::super::raw::RawWell;
use super::super::{CaseError, Ctx, Physics, Well, WellControl, DEFAULT_WELL_RADIUS};
use super::check::{finite, positive, pt, unique_name, vec2};
use super::segments::inside;

pub(super) fn wells(
    ctx: &Ctx,
    raw: Vec<RawWell>,
    physics: Physics,
    vertices: Option<&[[f64; 2]]>,
) -> Result<Vec<Well>, CaseError> {
    if !raw.is_empty() && !physics.flow {
        return Err(ctx.invalid(
            "well",
            "wells need flow, but physics.flow is false",
            "set `flow = true` under [physics], or remove the [[well]] entries",
        ));
    }
    let mut out: Vec<Well> = Vec::with_capacity(raw.len());
    for (i, w) in raw.into_iter().enumerate() {
        let key = format!("well.{i}");
        unique_name(
            ctx,
            "well",
            i,
            &w.name,
            out.iter().map(|o| o.name.as_str()),
            "\"injector\"",
        )?;
        let point = vec2(ctx, &format!("{key}.point"), w.point, " in m")?;
        if let Some(v) = vertices {
            if !inside(point, v) {
                return Err(ctx.invalid(
                    &format!("{key}.point"),
                    format!("{} is not inside the [domain] polygon", pt(point)),
                    "give a point strictly inside the domain",
                ));
            }
        }
        let control = match (w.rate, w.bottom_hole_pressure) {
            (Some(_), Some(_)) => {
                return Err(ctx.invalid(
                    &key,
                    "gives both `rate` and `bottom_hole_pressure`",
                    "keep exactly one: `rate` (m^2/s, + = injection) or `bottom_hole_pressure` (Pa)",
                ))
            }
            (None, None) => {
                return Err(CaseError::Missing {
                    location: ctx.at(&key),
                    key: format!("{key}.rate"),
                    fix: "add `rate = 1.0e-4` (m^2/s, + = injection) or `bottom_hole_pressure = 2.0e6` (Pa) under this [[well]]".into(),
                })
            }
            (Some(rate), None) => {
                if w.radius.is_some() {
                    return Err(ctx.invalid(
                        &format!("{key}.radius"),
                        "has no effect on a rate-controlled well",
                        "remove it (it is used with `bottom_hole_pressure`)",
                    ));
                }
                WellControl::Rate(finite(ctx, &format!("{key}.rate"), rate, " in m^2/s")?)
            }
            (None, Some(p)) => WellControl::BottomHolePressure {
                pressure: finite(ctx, &format!("{key}.bottom_hole_pressure"), p, " in Pa")?,
                radius: positive(
                    ctx,
                    &format!("{key}.radius"),
                    w.radius.unwrap_or(DEFAULT_WELL_RADIUS),
                    " in m, e.g. 0.1",
                )?,
            },
        };
        out.push(Well {
            name: w.name,
            point,
            control,
        });
    }
    Ok(out)
}
