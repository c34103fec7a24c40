//! From a validated case and its mesh to the discrete scene: which physics, the mechanics and flow
//! data of [`crate::system`], rigid plates and the exact solution. No PETSc, no MPI.

mod discretization;
mod exact;
mod flow_data;
mod mechanics_data;

pub use discretization::{Discretization, Physics};

use crate::analytic::mandel::Mandel;
use crate::analytic::poro_mms::PoroMms;
use crate::analytic::terzaghi::Terzaghi;
use crate::analytic::ElasticExact;
use crate::case::{Case, WellControl};
use crate::dof::PlateSpec;
use crate::mesh::Mesh;
use crate::physics::flow as fl;
use crate::system::{FlowData, MechanicsData, WellKind};
use std::sync::Arc;

/// An exact solution a run is compared with.
#[derive(Clone)]
pub enum Exact {
    Elastic(Arc<dyn ElasticExact + Send + Sync>),
    /// Terzaghi's column; z measured up from `base` (the lowest y of the mesh).
    Terzaghi {
        solution: Terzaghi,
        base: f64,
    },
    /// Mandel's slab, quarter model with its centre at `origin` (lowest x and y of the mesh).
    Mandel {
        solution: Box<Mandel>,
        origin: [f64; 2],
    },
    /// Manufactured poroelastic solution (time-dependent boundary values, body force and source).
    Poro(PoroMms),
    /// Steady flow with one fracture: the exact inflow through the part `left` (m^2/s).
    FractureFlow {
        inflow: f64,
    },
    /// Sneddon's pressurized crack: centre, unit tangent, half-length a (m), and the opening scale
    /// `4 (1 - nu^2) b_f p / E` (dimensionless); opening `scale sqrt(a^2 - s^2)`.
    Sneddon {
        centre: [f64; 2],
        tangent: [f64; 2],
        half_length: f64,
        scale: f64,
    },
}

impl Exact {
    /// Displacement (m) at `x` and time `t`.
    pub fn displacement(&self, x: [f64; 2], t: f64) -> [f64; 2] {
        match self {
            Exact::Elastic(e) => e.displacement(x),
            Exact::Terzaghi { solution, base } => [0.0, solution.displacement(x[1] - base, t)],
            Exact::Mandel { solution, origin } => {
                solution.displacement(x[0] - origin[0], x[1] - origin[1], t)
            }
            Exact::Poro(m) => m.displacement(x, t),
            Exact::FractureFlow { .. } | Exact::Sneddon { .. } => [0.0, 0.0],
        }
    }

    /// Pore pressure change (Pa) at `x` and `t`, when the solution has one.
    pub fn pressure(&self, x: [f64; 2], t: f64) -> Option<f64> {
        match self {
            Exact::Elastic(_) => None,
            Exact::Terzaghi { solution, base } => Some(solution.pressure(x[1] - base, t)),
            Exact::Mandel { solution, origin } => Some(solution.pressure(x[0] - origin[0], t)),
            Exact::Poro(m) => Some(m.pressure(x, t)),
            Exact::FractureFlow { .. } | Exact::Sneddon { .. } => None,
        }
    }

    /// Whether [`Exact::displacement`] is a displacement field to compare with.
    pub fn has_displacement(&self) -> bool {
        !matches!(self, Exact::FractureFlow { .. } | Exact::Sneddon { .. })
    }

    /// Sneddon: the exact opening at the point `x` on the crack line (0 beyond the tips).
    pub fn opening(&self, x: [f64; 2]) -> Option<f64> {
        match self {
            Exact::Sneddon {
                centre,
                tangent,
                half_length,
                scale,
            } => {
                let s = (x[0] - centre[0]) * tangent[0] + (x[1] - centre[1]) * tangent[1];
                Some(scale * (half_length * half_length - s * s).max(0.0).sqrt())
            }
            _ => None,
        }
    }

    pub fn is_elastic(&self) -> bool {
        matches!(self, Exact::Elastic(_))
    }

    /// Whether boundary values taken from this solution change in time.
    pub fn time_dependent_boundary(&self) -> bool {
        matches!(self, Exact::Poro(_))
    }
}

/// The discrete scene of a case.
pub struct Scene {
    pub mech: Option<MechanicsData>,
    pub flow: Option<FlowData>,
    pub plates: Vec<PlateSpec>,
    /// Total force on each plate (N/m), along its component.
    pub plate_forces: Vec<f64>,
    pub exact: Option<Exact>,
    /// Warnings worth printing (e.g. non-Gabriel Dirichlet faces).
    pub notes: Vec<String>,
}

/// 1/M (1/Pa) of the material and fluid.
pub fn inv_biot_modulus(case: &Case) -> Result<f64, String> {
    let m = &case.material;
    if let Some(bm) = m.biot_modulus {
        return Ok(1.0 / bm);
    }
    let cf = case
        .fluid
        .as_ref()
        .map(|f| f.compressibility)
        .unwrap_or(0.0);
    fl::inv_biot_modulus(m.porosity, cf, m.biot_coefficient, m.grain_bulk_modulus)
        .map_err(|e| e.to_string())
}

/// Builds the scene. Errors are input errors with a message naming the case file.
pub fn build(case: &Case, mesh: &Mesh) -> Result<Scene, String> {
    let src = case.source.display().to_string();
    let flow_on = case.physics.flow;
    let inv_m = if flow_on {
        inv_biot_modulus(case).map_err(|e| format!("{src}: [material]/[fluid]: {e}"))?
    } else {
        0.0
    };
    let exact = exact::exact_solution(case, mesh, inv_m)?;
    let (mech, plates, plate_forces) = if case.physics.mechanics {
        let (m, plates, forces) = mechanics_data::mechanics_data(case, mesh, exact.as_ref())?;
        (Some(m), plates, forces)
    } else {
        (None, Vec::new(), Vec::new())
    };
    let mut notes = Vec::new();
    let flow = if flow_on {
        Some(flow_data::flow_data(
            case,
            mesh,
            exact.as_ref(),
            inv_m,
            &mut notes,
        )?)
    } else {
        None
    };
    Ok(Scene {
        mech,
        flow,
        plates,
        plate_forces,
        exact,
        notes,
    })
}

/// The id of boundary part `name` of `mesh`, or an error naming the case file `src`.
fn part_of(mesh: &Mesh, src: &str, name: &str) -> Result<u32, String> {
    mesh.part_id(name).ok_or_else(|| {
        format!(
            "{src}: boundary part `{name}` is not in the mesh; parts are {:?}",
            mesh.part_names
        )
    })
}

/// For each fracture segment (in the order the mesher receives them), the index of its fracture.
/// A fracture without points (a Gmsh physical curve) counts as one segment: its mesh edges carry
/// the fracture index ([`crate::mesh::gmsh::fractures_from_curves`]).
pub fn segment_fractures(case: &Case) -> Vec<usize> {
    case.fractures
        .iter()
        .enumerate()
        .flat_map(|(i, f)| std::iter::repeat(i).take(f.segments().len().max(1)))
        .collect()
}

/// The fracture segments of a case, in order (the mesher's `extra_segments`).
pub fn fracture_segments(case: &Case) -> Vec<[[f64; 2]; 2]> {
    case.fractures.iter().flat_map(|f| f.segments()).collect()
}

/// The controls of the wells in fracture cells (`(well index, fracture cell)`), a bottom-hole
/// pressure with the fracture well index of [`fl::wells::fracture_well_index`].
fn fracture_well_kinds(
    case: &Case,
    mesh: &Mesh,
    dfm: &fl::dfm::Dfm,
    seg_frac: &[usize],
    wells: &[(usize, usize)],
) -> Result<Vec<(u32, WellKind)>, String> {
    let src = case.source.display();
    let mut out = Vec::with_capacity(wells.len());
    for &(wi, e) in wells {
        let w = &case.wells[wi];
        let kind = match w.control {
            WellControl::Rate(q) => WellKind::Rate(q),
            WellControl::BottomHolePressure { pressure, radius } => {
                let fr = &case.fractures[seg_frac[mesh.constraint_edges[e].1 as usize]];
                let index = fl::wells::fracture_well_index(
                    fr.permeability.value(fr.aperture),
                    fr.aperture,
                    dfm.fracture_length[e],
                    radius,
                )
                .map_err(|err| {
                    format!(
                        "{src}: well.{wi} (`{}`) in fracture `{}`: {err}",
                        w.name, fr.name
                    )
                })?;
                WellKind::Pressure { pressure, index }
            }
        };
        out.push((e as u32, kind));
    }
    Ok(out)
}

/// The index of the constraint (fracture) edge on which `x` lies, if any (within 1e-9 of its length).
fn on_constraint_edge(mesh: &Mesh, x: [f64; 2]) -> Option<usize> {
    mesh.constraint_edges.iter().position(|(n, _)| {
        let (a, b) = (mesh.points[n[0] as usize], mesh.points[n[1] as usize]);
        let d = [b[0] - a[0], b[1] - a[1]];
        let l2 = d[0] * d[0] + d[1] * d[1];
        let t = ((x[0] - a[0]) * d[0] + (x[1] - a[1]) * d[1]) / l2;
        let cross = (x[0] - a[0]) * d[1] - (x[1] - a[1]) * d[0];
        (0.0..=1.0).contains(&t) && cross.abs() <= 1e-9 * l2
    })
}
