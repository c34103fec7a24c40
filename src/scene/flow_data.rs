//! The flow data of a scene: TPFA transmissibilities, boundary pressures and fluxes, wells, the
//! discrete fractures, the P1-P0 stabilization.

use super::{fracture_well_kinds, on_constraint_edge, part_of, segment_fractures, Exact};
use crate::case::{self, Case, PressureValue, WellControl};
use crate::mesh::Mesh;
use crate::physics::flow::{self as fl, CellCentre};
use crate::physics::mechanics;
use crate::system::{FlowData, FractureFlow, WellData, WellKind};

/// The flow of `case` on `mesh`; `inv_m`: 1/M (1/Pa). Warnings worth printing go to `notes`.
pub fn flow_data(
    case: &Case,
    mesh: &Mesh,
    exact: Option<&Exact>,
    inv_m: f64,
    notes: &mut Vec<String>,
) -> Result<FlowData, String> {
    let src = case.source.display().to_string();
    let mech_on = case.physics.mechanics;
    let mat = &case.material;
    let part_of = |name: &str| part_of(mesh, &src, name);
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
                        let e = exact.and_then(|e| e.pressure(bf.midpoint, 0.0)).ok_or_else(|| {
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
    let (wells, fracture_wells) = matrix_wells(case, mesh, &tpfa, k, &dirichlet_parts)?;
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
        Some(fracture_flow(
            case,
            mesh,
            &mut tpfa,
            k,
            fluid.compressibility,
            &fracture_wells,
        )?)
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
    Ok(FlowData {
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
        bc_pressure_field: match exact {
            Some(Exact::Poro(m)) => {
                let m = *m;
                Some(Box::new(move |x, t| m.pressure(x, t)))
            }
            _ => None,
        },
        bc_pressure_exact,
        source: match exact {
            Some(Exact::Poro(m)) => {
                let m = *m;
                Some(Box::new(move |x, t| m.source(x, t)))
            }
            _ => None,
        },
    })
}

/// Wells on fracture edges: `(well index, mesh constraint edge)`.
type FractureWells = Vec<(usize, usize)>;

/// The wells of `case` in matrix cells, and those on fracture edges as `(well, edge)`: a well on
/// a fracture edge is a source in that fracture cell.
fn matrix_wells(
    case: &Case,
    mesh: &Mesh,
    tpfa: &fl::Tpfa,
    k: [[f64; 2]; 2],
    dirichlet_parts: &[u32],
) -> Result<(Vec<WellData>, FractureWells), String> {
    let src = case.source.display().to_string();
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
                let re = fl::peaceman_equivalent_radius(tpfa, cell, w.point, kiso, dirichlet_parts)
                    .map_err(|e| format!("{src}: well.{wi} (`{}`): {e}", w.name))?;
                let index = fl::peaceman_well_index(kiso, re, radius)
                    .map_err(|e| format!("{src}: well.{wi} (`{}`): {e}", w.name))?;
                WellKind::Pressure { pressure, index }
            }
        };
        wells.push(WellData { cell, kind });
    }
    Ok((wells, fracture_wells))
}

/// The discrete fractures of the flow: DFM connections (which replace the matrix faces of `tpfa`
/// across fracture edges), storage, boundary pressures at fracture ends and fracture wells;
/// `cf`: the fluid compressibility (1/Pa).
fn fracture_flow(
    case: &Case,
    mesh: &Mesh,
    tpfa: &mut fl::Tpfa,
    k: [[f64; 2]; 2],
    cf: f64,
    fracture_wells: &[(usize, usize)],
) -> Result<FractureFlow, String> {
    let src = case.source.display().to_string();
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
    let dfm = fl::dfm::build_dfm(mesh, tpfa, &|_| k, &edges, &props)
        .map_err(|e| format!("{src}: [[fracture]]: {e}"))?;
    tpfa.faces = dfm.matrix_faces.clone();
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
    let wells = fracture_well_kinds(case, mesh, &dfm, &seg_frac, fracture_wells)?;
    Ok(FractureFlow {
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
}
