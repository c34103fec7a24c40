//! `[[boundary]]`: displacement, traction, rigid-plate and flow conditions per boundary part.

use super::super::raw::{RawBoundary, RawValue};
use super::super::{
    list_or_none, one_line, BoundaryCondition, CaseError, Ctx, Exact, Physics, PressureValue, Value,
};
use super::check::{finite, num, vec2};

pub(super) fn boundaries(
    ctx: &Ctx,
    raw: Vec<RawBoundary>,
    parts: Option<&[String]>,
    exact: Option<&Exact>,
    physics: Physics,
) -> Result<Vec<BoundaryCondition>, CaseError> {
    let mut out: Vec<BoundaryCondition> = Vec::with_capacity(raw.len());
    for (i, b) in raw.into_iter().enumerate() {
        let bc = boundary(ctx, i, b, parts, exact, physics, &out)?;
        out.push(bc);
    }
    let fixes = |u: &Option<Value>| matches!(u, Some(Value::Fixed(_) | Value::Exact));
    if physics.mechanics && !out.iter().any(|b| fixes(&b.ux) || fixes(&b.uy)) {
        return Err(ctx.invalid(
            "boundary",
            "no boundary part has a prescribed displacement (a \"plate\" component does not count), so the body can move as a rigid body",
            "add a [[boundary]] with ux and/or uy on at least one part (e.g. `part = \"bottom\"`, `ux = 0.0`, `uy = 0.0`)",
        ));
    }
    Ok(out)
}

/// Entry `i` of `[[boundary]]`, checked against the earlier entries `out`.
fn boundary(
    ctx: &Ctx,
    i: usize,
    b: RawBoundary,
    parts: Option<&[String]>,
    exact: Option<&Exact>,
    physics: Physics,
    out: &[BoundaryCondition],
) -> Result<BoundaryCondition, CaseError> {
    let has_exact = exact.is_some();
    let key = format!("boundary.{i}");
    part(ctx, &key, &b, parts, out)?;
    physics_keys(ctx, &key, &b, physics)?;
    if b.pressure.is_some() && b.flux.is_some() {
        return Err(ctx.invalid(
            &format!("{key}.flux"),
            "is given together with pressure on the same part",
            "give either `pressure` (Pa) or `flux` (m/s, + = into the domain), not both",
        ));
    }
    let pressure = pressure(ctx, &key, b.pressure, exact)?;
    let flux = b
        .flux
        .map(|q| {
            finite(
                ctx,
                &format!("{key}.flux"),
                q,
                " in m/s, + = into the domain",
            )
        })
        .transpose()?;
    let (ux, uy) = displacements(ctx, &key, b.displacement, b.ux, b.uy, has_exact)?;
    let traction = traction(ctx, &key, b.traction, ux, uy)?;
    let plate_force = plate_force(ctx, &key, ux, uy, b.plate_force)?;
    Ok(BoundaryCondition {
        part: b.part,
        ux,
        uy,
        traction,
        pressure,
        flux,
        plate_force,
    })
}

/// `boundary.{i}.part`: a non-empty part name of the polygon (when it is one), not used by an
/// earlier entry.
fn part(
    ctx: &Ctx,
    key: &str,
    b: &RawBoundary,
    parts: Option<&[String]>,
    out: &[BoundaryCondition],
) -> Result<(), CaseError> {
    let part_key = format!("{key}.part");
    if b.part.trim().is_empty() {
        return Err(ctx.invalid(
            &part_key,
            "is empty",
            "name a boundary part, e.g. \"bottom\"",
        ));
    }
    if let Some(names) = parts {
        if !names.iter().any(|n| n == &b.part) {
            return Err(ctx.invalid(
                &part_key,
                format!(
                    "there is no boundary part `{}` in [domain.parts]",
                    one_line(b.part.clone())
                ),
                format!("use one of: {}", list_or_none(names)),
            ));
        }
    }
    if let Some(j) = out.iter().position(|o| o.part == b.part) {
        return Err(ctx.invalid(
            &part_key,
            format!(
                "part `{}` already has conditions in boundary.{j}",
                one_line(b.part.clone())
            ),
            "merge the two [[boundary]] entries into one",
        ));
    }
    Ok(())
}

/// The entry gives mechanics conditions only with mechanics and flow conditions only with flow.
fn physics_keys(ctx: &Ctx, key: &str, b: &RawBoundary, physics: Physics) -> Result<(), CaseError> {
    let mechanics = physics.mechanics;
    if !mechanics {
        for (name, given) in [
            ("ux", b.ux.is_some()),
            ("uy", b.uy.is_some()),
            ("traction", b.traction.is_some()),
            ("displacement", b.displacement.is_some()),
            ("plate_force", b.plate_force.is_some()),
        ] {
            if given {
                return Err(ctx.invalid(
                    &format!("{key}.{name}"),
                    "is a mechanics condition, but physics.mechanics is false",
                    "remove it, or set `mechanics = true` under [physics]",
                ));
            }
        }
    }
    if !physics.flow {
        for (name, given) in [
            ("pressure", b.pressure.is_some()),
            ("flux", b.flux.is_some()),
        ] {
            if given {
                return Err(ctx.invalid(
                    &format!("{key}.{name}"),
                    "is a flow condition, but physics.flow is false",
                    "remove it, or set `flow = true` under [physics]",
                ));
            }
        }
    }
    Ok(())
}

/// `boundary.{i}.pressure`: a number (Pa), or "exact" with an exact solution that has a pressure.
fn pressure(
    ctx: &Ctx,
    key: &str,
    pressure: Option<RawValue>,
    exact: Option<&Exact>,
) -> Result<Option<PressureValue>, CaseError> {
    let pkey = format!("{key}.pressure");
    let pressure = match pressure {
        None => None,
        Some(RawValue::Number(x)) => Some(PressureValue::Fixed(finite(ctx, &pkey, x, " in Pa")?)),
        Some(RawValue::Text(s)) if s == "exact" => match exact {
            Some(e) if e.solution.is_poroelastic() => Some(PressureValue::Exact),
            Some(e) => {
                let problem = format!(
                    "\"exact\" needs an exact solution with a pressure field, but `{}` has none",
                    e.solution.name()
                );
                return Err(ctx.invalid(
                    &pkey,
                    problem,
                    "use exact solution \"terzaghi\" or \"mandel\", or give a number (Pa)",
                ));
            }
            None => {
                return Err(ctx.invalid(
                    &pkey,
                    "\"exact\" needs an exact solution, but there is no [exact] table",
                    "add [exact] with `solution = \"terzaghi\"`, or give a number (Pa)",
                ))
            }
        },
        Some(RawValue::Text(s)) => {
            return Err(ctx.invalid(
                &pkey,
                format!("the string {:?} is not a pressure", one_line(s)),
                "give a number (Pa) or \"exact\"",
            ))
        }
    };
    Ok(pressure)
}

/// `boundary.{i}.ux`, `.uy` or `.displacement = "exact"` (one or the other).
fn displacements(
    ctx: &Ctx,
    key: &str,
    displacement: Option<String>,
    ux: Option<RawValue>,
    uy: Option<RawValue>,
    has_exact: bool,
) -> Result<(Option<Value>, Option<Value>), CaseError> {
    let (ux, uy) = match displacement {
        Some(d) => {
            let dkey = format!("{key}.displacement");
            if d != "exact" {
                return Err(ctx.invalid(
                    &dkey,
                    format!("{:?} is not a known displacement source", one_line(d)),
                    "use \"exact\", or give ux and uy as numbers instead",
                ));
            }
            if ux.is_some() || uy.is_some() {
                return Err(ctx.invalid(
                    &dkey,
                    "is given together with ux or uy",
                    "give either `displacement = \"exact\"` or ux/uy, not both",
                ));
            }
            if !has_exact {
                return Err(ctx.invalid(
                    &dkey,
                    "\"exact\" needs an exact solution, but there is no [exact] table",
                    "add [exact] with `solution = \"elastic-mms\"`, or give ux and uy as numbers",
                ));
            }
            (Some(Value::Exact), Some(Value::Exact))
        }
        None => (
            displacement_value(ctx, &format!("{key}.ux"), ux, has_exact)?,
            displacement_value(ctx, &format!("{key}.uy"), uy, has_exact)?,
        ),
    };
    Ok((ux, uy))
}

/// `boundary.{i}.traction` (Pa), zero in the components that `ux`/`uy` prescribe.
fn traction(
    ctx: &Ctx,
    key: &str,
    traction: Option<[f64; 2]>,
    ux: Option<Value>,
    uy: Option<Value>,
) -> Result<Option<[f64; 2]>, CaseError> {
    let traction = match traction {
        None => None,
        Some(t) => {
            let tkey = format!("{key}.traction");
            let t = vec2(ctx, &tkey, t, " in Pa")?;
            for (c, (name, u)) in [("ux", &ux), ("uy", &uy)].into_iter().enumerate() {
                if u.is_some() && t[c] != 0.0 {
                    return Err(ctx.invalid(
                            &tkey,
                            format!(
                                "component {c} is {} but {name} is prescribed on this part, so that traction component would be ignored",
                                num(t[c])
                            ),
                            format!("set traction component {c} to 0, or drop {name}"),
                        ));
                }
            }
            Some(t)
        }
    };
    Ok(traction)
}

/// `boundary.{i}.plate_force` (N/m): given exactly when one of `ux`/`uy` is "plate".
fn plate_force(
    ctx: &Ctx,
    key: &str,
    ux: Option<Value>,
    uy: Option<Value>,
    plate_force: Option<f64>,
) -> Result<Option<f64>, CaseError> {
    let plate = [ux, uy]
        .iter()
        .filter(|u| **u == Some(Value::Plate))
        .count();
    if plate > 1 {
        return Err(ctx.invalid(
            &format!("{key}.uy"),
            "both ux and uy are \"plate\" on this part; a rigid plate moves along one component",
            "make only one of ux, uy \"plate\" (the other may be a number or left free)",
        ));
    }
    let fkey = format!("{key}.plate_force");
    let plate_force = match (plate, plate_force) {
            (1, Some(f)) => Some(finite(ctx, &fkey, f, " in N/m, + = along the + axis")?),
            (1, None) => {
                return Err(CaseError::Missing {
                    location: ctx.at(key),
                    key: fkey,
                    fix: "a \"plate\" component needs the total force on the plate: add `plate_force = -1.0e4` (N/m, + = along the + axis) under this [[boundary]]".into(),
                })
            }
            (_, Some(_)) => {
                return Err(ctx.invalid(
                    &fkey,
                    "is given but neither ux nor uy is \"plate\" on this part",
                    "set `ux = \"plate\"` or `uy = \"plate\"`, or remove plate_force",
                ))
            }
            (_, None) => None,
        };
    Ok(plate_force)
}

fn displacement_value(
    ctx: &Ctx,
    key: &str,
    v: Option<RawValue>,
    has_exact: bool,
) -> Result<Option<Value>, CaseError> {
    match v {
        None => Ok(None),
        Some(RawValue::Number(x)) => Ok(Some(Value::Fixed(finite(ctx, key, x, " in m")?))),
        Some(RawValue::Text(s)) if s == "exact" => {
            if has_exact {
                Ok(Some(Value::Exact))
            } else {
                Err(ctx.invalid(
                    key,
                    "\"exact\" needs an exact solution, but there is no [exact] table",
                    "add [exact] with `solution = \"elastic-mms\"`, or give a number (m)",
                ))
            }
        }
        Some(RawValue::Text(s)) if s == "plate" => Ok(Some(Value::Plate)),
        Some(RawValue::Text(s)) => Err(ctx.invalid(
            key,
            format!("the string {:?} is not a displacement", one_line(s)),
            "give a number (m), \"exact\" or \"plate\"",
        )),
    }
}
