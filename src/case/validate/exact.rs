//! `[exact]`: the exact solution a case is compared with, and the physics it needs.

use super::super::raw::RawExact;
use super::super::{
    list_or_none, one_line, CaseError, Ctx, Exact, ExactSolution, Physics, DEFAULT_AMPLITUDE,
};
use super::check::positive;

/// `[exact]`: the solution by name, its amplitude and (poroelastic solutions) its load.
pub(super) fn exact(
    ctx: &Ctx,
    raw: Option<RawExact>,
    physics: Physics,
) -> Result<Option<Exact>, CaseError> {
    match raw {
        None => Ok(None),
        Some(e) => {
            let names: Vec<String> = ExactSolution::ALL
                .iter()
                .map(|s| s.name().to_string())
                .collect();
            let Some(solution) = ExactSolution::from_name(&e.solution) else {
                return Err(ctx.invalid(
                    "exact.solution",
                    format!("unknown solution `{}`", one_line(e.solution.clone())),
                    format!("use one of: {}", list_or_none(&names)),
                ));
            };
            let amplitude = positive(
                ctx,
                "exact.amplitude",
                e.amplitude.unwrap_or(DEFAULT_AMPLITUDE),
                " in m, e.g. 1.0e-3",
            )?;
            let load = if solution.is_poroelastic() {
                if !(physics.mechanics && physics.flow) {
                    return Err(ctx.invalid(
                        "exact.solution",
                        format!(
                            "`{}` is a poroelastic solution, but physics has mechanics = {} and flow = {}",
                            solution.name(),
                            physics.mechanics,
                            physics.flow
                        ),
                        "set `mechanics = true` and `flow = true` under [physics]",
                    ));
                }
                let Some(load) = e.load else {
                    return Err(CaseError::Missing {
                        location: ctx.at("exact"),
                        key: "exact.load".into(),
                        fix: format!(
                            "add `load = 1.0e4` under [exact] ({})",
                            load_meaning(solution)
                        ),
                    });
                };
                Some(positive(
                    ctx,
                    "exact.load",
                    load,
                    &format!(" ({})", load_meaning(solution)),
                )?)
            } else {
                let fracture_flow = matches!(
                    solution,
                    ExactSolution::FractureParallelFlow | ExactSolution::FractureBarrierFlow
                );
                if fracture_flow && (physics.mechanics || !physics.flow) {
                    return Err(ctx.invalid(
                        "exact.solution",
                        format!("`{}` is a flow-only solution", solution.name()),
                        "set `mechanics = false` and `flow = true` under [physics]",
                    ));
                }
                if solution == ExactSolution::Sneddon && (!physics.mechanics || physics.flow) {
                    return Err(ctx.invalid(
                        "exact.solution",
                        "`sneddon` is a mechanics-only solution (the crack pressure is `fracture.0.pressure`)",
                        "set `mechanics = true` and `flow = false` under [physics]",
                    ));
                }
                if e.load.is_some() {
                    return Err(ctx.invalid(
                        "exact.load",
                        format!("has no effect with solution `{}`", solution.name()),
                        "remove it (it is used by \"terzaghi\" and \"mandel\")",
                    ));
                }
                None
            };
            Ok(Some(Exact {
                solution,
                amplitude,
                load,
            }))
        }
    }
}

fn load_meaning(solution: ExactSolution) -> &'static str {
    match solution {
        ExactSolution::Mandel => "the force F on the half-width in N/m, compressive positive",
        ExactSolution::PoroMmsLinear | ExactSolution::PoroMmsQuadratic => {
            "the pressure amplitude P0 in Pa"
        }
        _ => "the load q in Pa, compressive positive",
    }
}
