//! `[material]`: elastic, poroelastic and flow properties of the rock.

use super::super::raw::{RawMaterial, RawPermeability};
use super::super::{CaseError, Ctx, Material, Physics, DEFAULT_BIOT_COEFFICIENT};
use super::check::{num, positive};

pub(super) fn material(ctx: &Ctx, m: RawMaterial, physics: Physics) -> Result<Material, CaseError> {
    let required = |key: &str, example: &str, what: &str| CaseError::Missing {
        location: ctx.at("material"),
        key: format!("material.{key}"),
        fix: format!("add `{key} = {example}` under [material] (required with {what})"),
    };
    let (young_modulus, nu) = if physics.mechanics {
        let e = m
            .young_modulus
            .ok_or_else(|| required("young_modulus", "1.0e9", "physics.mechanics"))?;
        let nu = m
            .poisson_ratio
            .ok_or_else(|| required("poisson_ratio", "0.25", "physics.mechanics"))?;
        let e = positive(ctx, "material.young_modulus", e, " in Pa, e.g. 1.0e9")?;
        if !(nu.is_finite() && nu > -1.0 && nu < 0.5) {
            return Err(ctx.invalid(
                "material.poisson_ratio",
                format!(
                    "{} is out of range: it must lie in (-1, 0.5), both ends excluded (0.5 is incompressible, -1 has no shear stiffness)",
                    num(nu)
                ),
                "give a value such as 0.25",
            ));
        }
        (e, nu)
    } else {
        // Unused without mechanics.
        (0.0, 0.0)
    };
    let density = m.density.unwrap_or(0.0);
    if !(density.is_finite() && density >= 0.0) {
        return Err(ctx.invalid(
            "material.density",
            format!("must be a finite number >= 0, got {}", num(density)),
            "give a density in kg/m^3, e.g. 2400.0, or 0 for no self-weight",
        ));
    }
    let porosity = match m.porosity {
        Some(p) => p,
        None if physics.flow => return Err(required("porosity", "0.3", "physics.flow")),
        None => 0.0,
    };
    if !(porosity.is_finite() && (0.0..1.0).contains(&porosity)) {
        return Err(ctx.invalid(
            "material.porosity",
            format!("{} is out of range [0, 1)", num(porosity)),
            "give a porosity such as 0.3 (0 is allowed)",
        ));
    }
    let b = m.biot_coefficient.unwrap_or(DEFAULT_BIOT_COEFFICIENT);
    let coupled = physics.mechanics && physics.flow;
    let lo = if coupled { porosity } else { 0.0 };
    if !(b.is_finite() && b >= lo && b <= 1.0) {
        let why = if coupled {
            format!(
                "{} is out of range [porosity, 1] = [{}, 1] (b >= porosity keeps the storage (b - porosity)/K_s non-negative)",
                num(b),
                num(porosity)
            )
        } else {
            format!("{} is out of range [0, 1]", num(b))
        };
        return Err(ctx.invalid(
            "material.biot_coefficient",
            why,
            "give a Biot coefficient such as 1.0 (the default)",
        ));
    }
    let biot_modulus = m
        .biot_modulus
        .map(|x| positive(ctx, "material.biot_modulus", x, " in Pa, e.g. 1.0e10"))
        .transpose()?;
    let grain_bulk_modulus = m
        .grain_bulk_modulus
        .map(|x| {
            positive(
                ctx,
                "material.grain_bulk_modulus",
                x,
                " in Pa, e.g. 3.6e10, or leave it out for incompressible grains",
            )
        })
        .transpose()?;
    let permeability = match m.permeability {
        None if physics.flow => {
            return Err(required(
                "permeability",
                "1.0e-14",
                "physics.flow; a number or [[kxx, kxy], [kyx, kyy]] in m^2",
            ))
        }
        None => None,
        Some(k) => Some(permeability(ctx, k)?),
    };
    Ok(Material {
        young_modulus,
        poisson_ratio: nu,
        density,
        porosity,
        biot_coefficient: b,
        biot_modulus,
        grain_bulk_modulus,
        permeability,
    })
}

fn permeability(ctx: &Ctx, k: RawPermeability) -> Result<[[f64; 2]; 2], CaseError> {
    let key = "material.permeability";
    match k {
        RawPermeability::Isotropic(k) => {
            let k = positive(ctx, key, k, " in m^2, e.g. 1.0e-14")?;
            Ok([[k, 0.0], [0.0, k]])
        }
        RawPermeability::Tensor(t) => {
            for (i, row) in t.iter().enumerate() {
                for (j, x) in row.iter().enumerate() {
                    if !x.is_finite() {
                        return Err(ctx.invalid(
                            &format!("{key}.{i}.{j}"),
                            format!("must be a finite number, got {}", num(*x)),
                            "give finite components in m^2",
                        ));
                    }
                }
            }
            let scale = t.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
            if (t[0][1] - t[1][0]).abs() > 1e-12 * scale {
                return Err(ctx.invalid(
                    key,
                    format!(
                        "the tensor is not symmetric: kxy = {} but kyx = {}",
                        num(t[0][1]),
                        num(t[1][0])
                    ),
                    "give equal off-diagonal entries, [[kxx, kxy], [kxy, kyy]]",
                ));
            }
            let det = t[0][0] * t[1][1] - t[0][1] * t[1][0];
            if !(t[0][0] > 0.0 && t[1][1] > 0.0 && det > 0.0) {
                return Err(ctx.invalid(
                    key,
                    format!(
                        "the tensor is not positive definite (kxx = {}, kyy = {}, determinant = {})",
                        num(t[0][0]),
                        num(t[1][1]),
                        num(det)
                    ),
                    "give kxx > 0, kyy > 0 and kxy^2 < kxx kyy",
                ));
            }
            Ok(t)
        }
    }
}
