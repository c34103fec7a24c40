//! The exact solution of a case (`[exact]`), for its boundary values, body forces and errors.

use super::Exact;
use crate::analytic::elastic_mms::ElasticMms;
use crate::analytic::linear_patch::LinearPatch;
use crate::analytic::mandel::{Mandel, MandelParams};
use crate::analytic::poro_mms::PoroMms;
use crate::analytic::terzaghi::Terzaghi;
use crate::case::{Case, ExactSolution, PressureValue};
use crate::mesh::Mesh;
use std::sync::Arc;

/// The exact solution named in `[exact]` on the bounding box of `mesh`; `inv_m`: 1/M of the
/// material and fluid (1/Pa).
pub fn exact_solution(case: &Case, mesh: &Mesh, inv_m: f64) -> Result<Option<Exact>, String> {
    let src = case.source.display().to_string();
    let mat = &case.material;
    let (lo, hi) = mesh.bounding_box();
    if case.exact.as_ref().map(|e| e.solution) == Some(ExactSolution::Sneddon) {
        let ok = case
            .fractures
            .first()
            .is_some_and(|f| f.points.len() == 2 && f.pressure.is_some());
        if !ok {
            return Err(format!(
                "{src}: [exact] solution = \"sneddon\" needs a first [[fracture]] that is one straight segment (two points) with a `pressure`; add `pressure = 1.0e6` to fracture.0 or split the polyline"
            ));
        }
    }
    let exact = case.exact.as_ref().map(|e| match e.solution {
        ExactSolution::ElasticMms => Exact::Elastic(Arc::new(ElasticMms {
            amplitude: e.amplitude,
            young_modulus: mat.young_modulus,
            poisson_ratio: mat.poisson_ratio,
        })),
        ExactSolution::LinearPatch => Exact::Elastic(Arc::new(LinearPatch {
            amplitude: e.amplitude,
        })),
        ExactSolution::FractureParallelFlow | ExactSolution::FractureBarrierFlow => {
            let (l, h) = (hi[0] - lo[0], hi[1] - lo[1]);
            let km = mat.permeability.map(|k| k[0][0]).unwrap_or(0.0);
            let mu = case.fluid.as_ref().map(|f| f.viscosity).unwrap_or(1.0);
            let pressure_on = |name: &str| {
                case.boundary
                    .iter()
                    .find(|b| b.part == name)
                    .and_then(|b| match b.pressure {
                        Some(PressureValue::Fixed(p)) => Some(p),
                        _ => None,
                    })
            };
            let dp = pressure_on("left").unwrap_or(0.0) - pressure_on("right").unwrap_or(0.0);
            let (a, kf) = case
                .fractures
                .first()
                .map(|f| (f.aperture, f.permeability.value(f.aperture)))
                .unwrap_or((0.0, 0.0));
            let inflow = if e.solution == ExactSolution::FractureParallelFlow {
                (km * h + kf * a) * dp / (mu * l)
            } else {
                dp / (mu * (l / (km * h) + a / (kf * h)))
            };
            Exact::FractureFlow { inflow }
        }
        ExactSolution::Sneddon => {
            let crack = case.fractures.first();
            let (a, b) = crack
                .map(|f| (f.points[0], f.points[f.points.len() - 1]))
                .unwrap_or(([0.0, 0.0], [1.0, 0.0]));
            let d = [b[0] - a[0], b[1] - a[1]];
            let l = d[0].hypot(d[1]);
            let (bf, dp) = crack
                .map(|f| {
                    (
                        f.biot_coefficient,
                        f.pressure.unwrap_or(0.0) - case.flow.initial_pressure,
                    )
                })
                .unwrap_or((0.0, 0.0));
            let nu = mat.poisson_ratio;
            Exact::Sneddon {
                centre: [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])],
                tangent: [d[0] / l, d[1] / l],
                half_length: 0.5 * l,
                scale: 4.0 * (1.0 - nu * nu) * bf * dp / mat.young_modulus,
            }
        }
        ExactSolution::PoroMmsLinear | ExactSolution::PoroMmsQuadratic => Exact::Poro(PoroMms {
            elastic: ElasticMms {
                amplitude: e.amplitude,
                young_modulus: mat.young_modulus,
                poisson_ratio: mat.poisson_ratio,
            },
            pressure_amplitude: e.load.unwrap_or(0.0),
            biot_coefficient: mat.biot_coefficient,
            inv_biot_modulus: inv_m,
            conductivity: mat.permeability.map(|k| k[0][0]).unwrap_or(0.0)
                / case.fluid.as_ref().map(|f| f.viscosity).unwrap_or(1.0),
            time_scale: case.time.end,
            quadratic: e.solution == ExactSolution::PoroMmsQuadratic,
        }),
        ExactSolution::Terzaghi | ExactSolution::Mandel => {
            let k = mat.permeability.map(|k| k[0][0]).unwrap_or(0.0);
            let mu = case.fluid.as_ref().map(|f| f.viscosity).unwrap_or(1.0);
            let load = e.load.unwrap_or(0.0);
            if e.solution == ExactSolution::Terzaghi {
                Exact::Terzaghi {
                    solution: Terzaghi {
                        height: hi[1] - lo[1],
                        load,
                        young_modulus: mat.young_modulus,
                        poisson_ratio: mat.poisson_ratio,
                        biot_coefficient: mat.biot_coefficient,
                        biot_modulus: 1.0 / inv_m,
                        permeability: k,
                        viscosity: mu,
                    },
                    base: lo[1],
                }
            } else {
                Exact::Mandel {
                    solution: Box::new(Mandel::new(MandelParams {
                        half_width: hi[0] - lo[0],
                        half_height: hi[1] - lo[1],
                        force: load,
                        young_modulus: mat.young_modulus,
                        poisson_ratio: mat.poisson_ratio,
                        biot_coefficient: mat.biot_coefficient,
                        biot_modulus: 1.0 / inv_m,
                        permeability: k,
                        viscosity: mu,
                    })),
                    origin: lo,
                }
            }
        }
    });
    Ok(exact)
}
