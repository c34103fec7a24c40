//! From a validated case and its mesh to the discrete scene: which physics, the mechanics and flow
//! data of [`crate::system`], rigid plates and the exact solution. No PETSc, no MPI.

mod discretization;

pub use discretization::{Discretization, Physics};

use crate::analytic::elastic_mms::ElasticMms;
use crate::analytic::linear_patch::LinearPatch;
use crate::analytic::mandel::{Mandel, MandelParams};
use crate::analytic::poro_mms::PoroMms;
use crate::analytic::terzaghi::Terzaghi;
use crate::analytic::ElasticExact;
use crate::case::{self, Case, ExactSolution, PressureValue, Value, WellControl};
use crate::dof::PlateSpec;
use crate::mesh::Mesh;
use crate::physics::flow::{self as fl, CellCentre};
use crate::physics::mechanics;
use crate::system::{BodyForce, FlowData, FractureFlow, MechanicsData, WellData, WellKind};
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
    let mech_on = case.physics.mechanics;
    let flow_on = case.physics.flow;
    let mat = &case.material;
    let inv_m = if flow_on {
        inv_biot_modulus(case).map_err(|e| format!("{src}: [material]/[fluid]: {e}"))?
    } else {
        0.0
    };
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

    let part_of = |name: &str| -> Result<u32, String> {
        mesh.part_id(name).ok_or_else(|| {
            format!(
                "{src}: boundary part `{name}` is not in the mesh; parts are {:?}",
                mesh.part_names
            )
        })
    };

    // Mechanics.
    let mut plates = Vec::new();
    let mut plate_forces = Vec::new();
    let mech = if mech_on {
        let mut dirichlet = vec![None; 2 * mesh.num_nodes()];
        let mut dirichlet_exact = vec![false; 2 * mesh.num_nodes()];
        let mut tractions = Vec::new();
        for bc in &case.boundary {
            let pid = part_of(&bc.part)?;
            let edges: Vec<usize> = (0..mesh.boundary_edges.len())
                .filter(|&i| mesh.boundary_edges[i].part == pid)
                .collect();
            for (comp, val) in [(0usize, bc.ux), (1, bc.uy)] {
                match val {
                    None => {}
                    Some(Value::Plate) => {
                        let mut nodes: Vec<u32> = edges
                            .iter()
                            .flat_map(|&i| mesh.boundary_edges[i].nodes)
                            .collect();
                        nodes.sort_unstable();
                        nodes.dedup();
                        plates.push(PlateSpec { nodes, comp });
                        plate_forces.push(bc.plate_force.unwrap_or(0.0));
                    }
                    Some(v) => {
                        for &i in &edges {
                            for &n in &mesh.boundary_edges[i].nodes {
                                let x = mesh.points[n as usize];
                                let g = match v {
                                    Value::Fixed(g) => g,
                                    Value::Exact => match &exact {
                                        Some(e) => e.displacement(x, 0.0)[comp],
                                        None => return Err(format!("{src}: part `{}` asks for the exact displacement but the case has no [exact]", bc.part)),
                                    },
                                    Value::Plate => unreachable!(),
                                };
                                dirichlet[2 * n as usize + comp] = Some(g);
                                dirichlet_exact[2 * n as usize + comp] = v == Value::Exact;
                            }
                        }
                    }
                }
            }
            if let Some(t) = bc.traction {
                tractions.extend(edges.iter().map(|&i| (i, t)));
            }
        }
        // A plate component is a single unknown: it removes no rigid mode by itself, but the DOFs it
        // ties cannot also be prescribed.
        for pl in &plates {
            if let Some(&n) = pl
                .nodes
                .iter()
                .find(|&&n| dirichlet[2 * n as usize + pl.comp].is_some())
            {
                return Err(format!(
                    "{src}: node at {:?} is on a rigid plate and has a prescribed displacement in the same component; drop one of the two conditions",
                    mesh.points[n as usize]
                ));
            }
        }
        let constraints = dirichlet
            .iter()
            .enumerate()
            .filter(|(_, v)| v.is_some())
            .map(|(k, _)| (mesh.points[k / 2], k % 2));
        if plates.is_empty() {
            if let Some(mode) = mechanics::unconstrained_rigid_modes(constraints) {
                return Err(format!(
                    "{src}: the displacement conditions leave a rigid-body motion free ({mode}), so the problem has no unique solution; prescribe ux and/or uy on enough boundary parts ([[boundary]] ux = 0.0 / uy = 0.0)"
                ));
            }
        }
        let d = mechanics::plane_strain_d(mat.young_modulus, mat.poisson_ratio);
        let constant = [
            mat.density * case.loads.gravity[0] + case.loads.body_force[0],
            mat.density * case.loads.gravity[1] + case.loads.body_force[1],
        ];
        let body_force = match &exact {
            Some(Exact::Elastic(e)) => {
                let e = e.clone();
                BodyForce::Field(Box::new(move |x, _t| {
                    let f = e.body_force(x);
                    [f[0] + constant[0], f[1] + constant[1]]
                }))
            }
            Some(Exact::Poro(m)) => {
                let m = *m;
                BodyForce::Field(Box::new(move |x, t| {
                    let f = m.body_force(x, t);
                    [f[0] + constant[0], f[1] + constant[1]]
                }))
            }
            _ => BodyForce::Constant(constant),
        };
        Some(MechanicsData {
            d,
            body_force,
            tractions,
            dirichlet,
            dirichlet_exact,
            point_forces: Vec::new(),
        })
    } else {
        None
    };

    // Flow.
    let mut notes = Vec::new();
    let flow = if flow_on {
        let fluid = case
            .fluid
            .as_ref()
            .ok_or_else(|| format!("{src}: physics.flow needs a [fluid] table"))?;
        let k = mat
            .permeability
            .ok_or_else(|| format!("{src}: physics.flow needs material.permeability"))?;
        let centre = match case.flow.cell_centre {
            case::CellCentre::Circumcentre => CellCentre::Circumcentre,
            case::CellCentre::Centroid => CellCentre::Centroid,
        };
        let tpfa = fl::build_tpfa(mesh, &|_| k, centre)
            .map_err(|e| format!("{src}: the mesh does not support two-point fluxes: {e}"))?;
        let mut bc_pressure = vec![None; tpfa.boundary_faces.len()];
        let mut bc_flux = vec![None; tpfa.boundary_faces.len()];
        let mut bc_pressure_exact = vec![false; tpfa.boundary_faces.len()];
        let mut dirichlet_parts = Vec::new();
        for bc in &case.boundary {
            let pid = part_of(&bc.part)?;
            for (i, bf) in tpfa.boundary_faces.iter().enumerate() {
                if bf.part != pid {
                    continue;
                }
                bc_pressure_exact[i] = bc.pressure == Some(PressureValue::Exact);
                if let Some(pv) = bc.pressure {
                    bc_pressure[i] = Some(match pv {
                        PressureValue::Fixed(p) => p,
                        PressureValue::Exact => {
                            let e = exact.as_ref().and_then(|e| e.pressure(bf.midpoint, 0.0)).ok_or_else(|| {
                                format!("{src}: part `{}` asks for the exact pressure but the exact solution has none", bc.part)
                            })?;
                            case.flow.initial_pressure + e
                        }
                    });
                }
                if let Some(v) = bc.flux {
                    bc_flux[i] = Some(v);
                }
            }
            if bc.pressure.is_some() {
                dirichlet_parts.push(pid);
            }
        }
        let non_gabriel = tpfa
            .boundary_faces
            .iter()
            .enumerate()
            .filter(|(i, bf)| bf.floored && bc_pressure[*i].is_some())
            .count();
        if non_gabriel > 0 {
            notes.push(format!(
                "note: {non_gabriel} prescribed-pressure boundary faces face an obtuse angle (circumcentre outside); their pressure is pinned to the boundary value (first-order local error)"
            ));
        }
        let mut wells = Vec::new();
        let mut fracture_wells = Vec::new();
        for (wi, w) in case.wells.iter().enumerate() {
            let cell = fl::locate_cell(mesh, w.point).ok_or_else(|| {
                format!("{src}: well.{wi} (`{}`) at {:?} is outside the mesh; move the point inside the domain", w.name, w.point)
            })?;
            // A well on a fracture edge is a source in that fracture cell (the cells follow
            // mesh.constraint_edges, so the edge index is the fracture cell index).
            if let Some(e) = on_constraint_edge(mesh, w.point) {
                fracture_wells.push((wi, e));
                continue;
            }
            let kind = match w.control {
                WellControl::Rate(q) => WellKind::Rate(q),
                WellControl::BottomHolePressure { pressure, radius } => {
                    let kiso = k[0][0];
                    let re = fl::peaceman_equivalent_radius(
                        &tpfa,
                        cell,
                        w.point,
                        kiso,
                        &dirichlet_parts,
                    )
                    .map_err(|e| format!("{src}: well.{wi} (`{}`): {e}", w.name))?;
                    let index = fl::peaceman_well_index(kiso, re, radius)
                        .map_err(|e| format!("{src}: well.{wi} (`{}`): {e}", w.name))?;
                    WellKind::Pressure { pressure, index }
                }
            };
            wells.push(WellData { cell, kind });
        }
        let row_scale = if mech_on && mat.biot_coefficient > 0.0 {
            let (lam, mu) = mechanics::lame(mat.young_modulus, mat.poisson_ratio);
            (lam + 2.0 * mu) / mat.biot_coefficient
        } else {
            1.0
        };
        // Fractures: DFM connections replace the matrix faces across fracture edges.
        let mut tpfa = tpfa;
        let fractures = if case.fractures.is_empty() {
            None
        } else {
            let seg_frac = segment_fractures(case);
            let props: Vec<fl::dfm::FractureProps> = seg_frac
                .iter()
                .map(|&fi| {
                    let fr = &case.fractures[fi];
                    fl::dfm::FractureProps {
                        aperture: fr.aperture,
                        permeability: fr.permeability.value(fr.aperture),
                    }
                })
                .collect();
            let edges = mesh.constraint_edges.clone();
            let dfm = fl::dfm::build_dfm(mesh, &tpfa, &|_| k, &edges, &props)
                .map_err(|e| format!("{src}: [[fracture]]: {e}"))?;
            tpfa.faces = dfm.matrix_faces.clone();
            let cf = fluid.compressibility;
            let storage = (0..dfm.num_fracture_cells())
                .map(|f| {
                    let fr = &case.fractures[seg_frac[dfm.fracture_cells[f].1 as usize]];
                    if fr.storage {
                        dfm.fracture_volume[f] * cf
                    } else {
                        0.0
                    }
                })
                .collect();
            let on_boundary: std::collections::BTreeSet<u32> =
                mesh.boundary_edges.iter().flat_map(|e| e.nodes).collect();
            let mut boundary = Vec::new();
            let mut done = std::collections::BTreeSet::new();
            for &(fc, part, alpha) in &dfm.fracture_boundary {
                let pressure = case
                    .boundary
                    .iter()
                    .find(|b| mesh.part_id(&b.part) == Some(part))
                    .and_then(|b| b.pressure);
                if let Some(PressureValue::Fixed(pb)) = pressure {
                    if done.insert(fc) {
                        let nodes = dfm.fracture_cells[fc as usize].0;
                        let end = if on_boundary.contains(&nodes[0]) {
                            nodes[0]
                        } else {
                            nodes[1]
                        };
                        boundary.push((fc, alpha, pb, mesh.points[end as usize]));
                    }
                }
            }
            let wells = fracture_well_kinds(case, mesh, &dfm, &seg_frac, &fracture_wells)?;
            Some(FractureFlow {
                dfm,
                storage,
                boundary,
                wells,
                well_names: fracture_wells
                    .iter()
                    .map(|&(wi, _)| case.wells[wi].name.clone())
                    .collect(),
                owner: Vec::new(),
            })
        };
        // On the final face list (the DFM removes the matrix faces across fracture edges).
        let stabilization = if mech_on && case.flow.stabilization > 0.0 {
            let (lam, mu) = mechanics::lame(mat.young_modulus, mat.poisson_ratio);
            let coef = case.flow.stabilization / (4.0 * (lam + 2.0 * mu));
            tpfa.faces
                .iter()
                .map(|f| coef * f.length * f.length)
                .collect()
        } else {
            vec![0.0; tpfa.faces.len()]
        };
        Some(FlowData {
            fractures,
            tpfa,
            mobility: 1.0 / fluid.viscosity,
            inv_biot_modulus: inv_m,
            biot_coefficient: if mech_on { mat.biot_coefficient } else { 0.0 },
            fluid_density: fluid.density,
            gravity: if case.flow.gravity {
                case.loads.gravity
            } else {
                [0.0, 0.0]
            },
            initial_pressure: case.flow.initial_pressure,
            bc_pressure,
            bc_flux,
            wells,
            row_scale,
            stabilization,
            bc_pressure_field: match &exact {
                Some(Exact::Poro(m)) => {
                    let m = *m;
                    Some(Box::new(move |x, t| m.pressure(x, t)))
                }
                _ => None,
            },
            bc_pressure_exact,
            source: match &exact {
                Some(Exact::Poro(m)) => {
                    let m = *m;
                    Some(Box::new(move |x, t| m.source(x, t)))
                }
                _ => None,
            },
        })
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
