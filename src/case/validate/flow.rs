//! `[fluid]` and `[flow]`, and the check that the flow problem is not singular.

use super::super::raw::{RawFlow, RawFluid};
use super::super::{
    one_line, BoundaryCondition, CaseError, CellCentre, Ctx, FlowControls, Fluid, Material,
    Physics, Well, WellControl, DEFAULT_FLUID_DENSITY, DEFAULT_STABILIZATION,
};
use super::check::{finite, num, positive};

/// `[fluid]`: required with `physics.flow`, kept when given otherwise.
pub(super) fn fluid(
    ctx: &Ctx,
    raw: Option<RawFluid>,
    physics: Physics,
) -> Result<Option<Fluid>, CaseError> {
    let fluid = match raw {
        Some(f) => Some(fluid_table(ctx, f)?),
        None if physics.flow => {
            return Err(CaseError::Missing {
                location: ctx.at(""),
                key: "fluid".into(),
                fix: "physics.flow is true: add a [fluid] table, e.g. `fluid = { viscosity = 1.0e-3, compressibility = 4.4e-10 }`".into(),
            })
        }
        None => None,
    };
    Ok(fluid)
}

fn fluid_table(ctx: &Ctx, f: RawFluid) -> Result<Fluid, CaseError> {
    let viscosity = positive(ctx, "fluid.viscosity", f.viscosity, " in Pa s, e.g. 1.0e-3")?;
    let compressibility = f.compressibility.unwrap_or(0.0);
    if !(compressibility.is_finite() && compressibility >= 0.0) {
        return Err(ctx.invalid(
            "fluid.compressibility",
            format!("must be a finite number >= 0, got {}", num(compressibility)),
            "give a compressibility in 1/Pa, e.g. 4.4e-10 (water), or 0 for an incompressible fluid",
        ));
    }
    let density = f.density.unwrap_or(DEFAULT_FLUID_DENSITY);
    if !(density.is_finite() && density >= 0.0) {
        return Err(ctx.invalid(
            "fluid.density",
            format!("must be a finite number >= 0, got {}", num(density)),
            "give a density in kg/m^3, e.g. 1000.0",
        ));
    }
    Ok(Fluid {
        viscosity,
        compressibility,
        density,
    })
}

pub(super) fn flow_controls(ctx: &Ctx, f: Option<RawFlow>) -> Result<FlowControls, CaseError> {
    let d = FlowControls::default();
    let Some(f) = f else { return Ok(d) };
    let cell_centre = match f.cell_centre {
        None => d.cell_centre,
        Some(name) => CellCentre::from_name(&name).ok_or_else(|| {
            ctx.invalid(
                "flow.cell_centre",
                format!("unknown cell centre `{}`", one_line(name.clone())),
                "use \"circumcentre\" (default) or \"centroid\"",
            )
        })?,
    };
    let stabilization = f.stabilization.unwrap_or(DEFAULT_STABILIZATION);
    if !(stabilization.is_finite() && stabilization >= 0.0) {
        return Err(ctx.invalid(
            "flow.stabilization",
            format!("must be a finite number >= 0, got {}", num(stabilization)),
            "give a multiplier such as 1.0 (the default), or 0 to turn stabilization off",
        ));
    }
    let initial_pressure = finite(
        ctx,
        "flow.initial_pressure",
        f.initial_pressure.unwrap_or(0.0),
        " in Pa",
    )?;
    Ok(FlowControls {
        cell_centre,
        stabilization,
        initial_pressure,
        gravity: f.gravity.unwrap_or(d.gravity),
    })
}

/// With flow: a pure-Neumann problem with no storage has a singular matrix.
pub(super) fn singular_check(
    ctx: &Ctx,
    material: &Material,
    fluid: Option<&Fluid>,
    physics: Physics,
    boundary: &[BoundaryCondition],
    wells: &[Well],
) -> Result<(), CaseError> {
    let cf = fluid.map_or(0.0, |f| f.compressibility);
    let storage = material.inverse_biot_modulus(cf);
    let anchored = boundary.iter().any(|b| b.pressure.is_some())
        || wells
            .iter()
            .any(|w| matches!(w.control, WellControl::BottomHolePressure { .. }));
    if storage == 0.0 && !physics.mechanics && !anchored {
        return Err(ctx.invalid(
            "fluid.compressibility",
            "the flow problem is singular: there is no storage (fluid compressibility, porosity and grain compressibility give 1/M = 0, no biot_modulus, no mechanics) and no pressure condition fixes the pressure level",
            "give `fluid.compressibility` > 0 with `material.porosity` > 0 (or `material.biot_modulus`), or prescribe `pressure` on a [[boundary]] part, or add a `bottom_hole_pressure` well",
        ));
    }
    Ok(())
}
