//! Scalar quantities of interest of a state: strain energy, displacements, pressures, boundary
//! inflows and well rates.

use crate::mesh::Mesh;
use crate::output::fields::Fieldset;
use crate::physics::mechanics;
use crate::scene::Exact;
use std::collections::BTreeMap;

/// Quantities of interest at time t (same on every rank): top settlement, centre pressure, plate
/// displacement, with their exact values when known.
pub fn quantities(
    mesh: &Mesh,
    fs: &Fieldset,
    d: Option<&nalgebra::Matrix3<f64>>,
    exact: Option<&Exact>,
    centres: Option<&[[f64; 2]]>,
    p0: f64,
    t: f64,
) -> BTreeMap<String, f64> {
    let mut q = BTreeMap::new();
    if let (Some(d), false) = (d, fs.u.is_empty()) {
        // Elastic strain energy 1/2 u^T K u (J per m).
        let mut e = 0.0;
        for c in 0..mesh.num_cells() as u32 {
            let tr = mesh.triangles[c as usize];
            let mut u = [0.0; 6];
            for a in 0..3 {
                u[2 * a] = fs.u[tr[a] as usize][0];
                u[2 * a + 1] = fs.u[tr[a] as usize][1];
            }
            let k = mechanics::element_stiffness(&mesh.cell_coords(c), d);
            for i in 0..6 {
                for j in 0..6 {
                    e += 0.5 * u[i] * k[(i, j)] * u[j];
                }
            }
        }
        q.insert("strain_energy".to_string(), e);
    }
    if !fs.u.is_empty() {
        let max = fs.u.iter().map(|u| u[0].hypot(u[1])).fold(0.0, f64::max);
        q.insert("max_displacement".to_string(), max);
        if let Some(top) = mesh.part_id("top") {
            let mut nodes: Vec<u32> = mesh
                .boundary_edges
                .iter()
                .filter(|e| e.part == top)
                .flat_map(|e| e.nodes)
                .collect();
            nodes.sort_unstable();
            nodes.dedup();
            if !nodes.is_empty() {
                let mean =
                    nodes.iter().map(|&n| fs.u[n as usize][1]).sum::<f64>() / nodes.len() as f64;
                q.insert("top_uy".to_string(), mean);
                if let Some(e) = exact {
                    if !e.is_elastic() {
                        let ex = nodes
                            .iter()
                            .map(|&n| e.displacement(mesh.points[n as usize], t)[1])
                            .sum::<f64>()
                            / nodes.len() as f64;
                        q.insert("top_uy_exact".to_string(), ex);
                    }
                }
            }
        }
        for (k, v) in fs.plates.iter().enumerate() {
            q.insert(format!("plate_{k}_displacement"), *v);
        }
    }
    if !fs.p.is_empty() {
        let (pmin, pmax) =
            fs.p.iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |a, &p| {
                    (a.0.min(p), a.1.max(p))
                });
        q.insert("pressure_min".to_string(), pmin);
        q.insert("pressure_max".to_string(), pmax);
        if let Some(cc) = centres {
            // The cell nearest the lowest-left corner: the centre of Mandel's slab, the base of Terzaghi's column.
            let origin = mesh
                .points
                .iter()
                .fold([f64::INFINITY; 2], |a, p| [a[0].min(p[0]), a[1].min(p[1])]);
            let c0 = (0..mesh.num_cells())
                .min_by(|&a, &b| {
                    let da = (cc[a][0] - origin[0]).hypot(cc[a][1] - origin[1]);
                    let db = (cc[b][0] - origin[0]).hypot(cc[b][1] - origin[1]);
                    da.total_cmp(&db)
                })
                .unwrap_or(0);
            q.insert("corner_pressure".to_string(), fs.p[c0] - p0);
            if let Some(e) = exact.and_then(|e| e.pressure(cc[c0], t)) {
                q.insert("corner_pressure_exact".to_string(), e);
            }
        }
    }
    q
}

/// Volumetric inflow (m^2/s per m of thickness, + = into the domain) through each boundary part with a
/// prescribed pressure, matrix faces and fracture ends together: `inflow_<part>`.
pub fn boundary_inflows(
    mesh: &Mesh,
    f: &crate::system::FlowData,
    fs: &Fieldset,
) -> BTreeMap<String, f64> {
    let mut q = BTreeMap::new();
    if fs.p.is_empty() {
        return q;
    }
    for (k, bf) in f.tpfa.boundary_faces.iter().enumerate() {
        if let Some(pb) = f.bc_pressure[k] {
            let c = bf.cell as usize;
            let dz = crate::geometry::dot(
                f.gravity,
                crate::geometry::sub(f.tpfa.cell_centres[c], bf.midpoint),
            );
            let out = f.mobility * bf.half_transmissibility * (fs.p[c] - pb - f.fluid_density * dz);
            *q.entry(format!("inflow_{}", mesh.part_names[bf.part as usize]))
                .or_insert(0.0) -= out;
        }
    }
    if let Some(fr) = &f.fractures {
        for &(fc, alpha, pb, xe) in &fr.boundary {
            let xf = fr.dfm.fracture_centres[fc as usize];
            let dz = crate::geometry::dot(f.gravity, crate::geometry::sub(xf, xe));
            let out = f.mobility * alpha * (fs.pf[fc as usize] - pb - f.fluid_density * dz);
            // The part of the end node: the first boundary edge touching it.
            let node = fr.dfm.fracture_cells[fc as usize]
                .0
                .into_iter()
                .find(|n| mesh.points[*n as usize] == xe);
            if let Some(e) = mesh
                .boundary_edges
                .iter()
                .find(|e| node.is_some_and(|n| e.nodes.contains(&n)))
            {
                *q.entry(format!("inflow_{}", mesh.part_names[e.part as usize]))
                    .or_insert(0.0) -= out;
            }
        }
    }
    q
}

/// Injection rate (m^2/s per m of thickness, + = injection) of each well in a fracture cell:
/// `well_rate_<name>`.
pub fn fracture_well_rates(f: &crate::system::FlowData, fs: &Fieldset) -> BTreeMap<String, f64> {
    let mut q = BTreeMap::new();
    let Some(fr) = f.fractures.as_ref().filter(|_| !fs.pf.is_empty()) else {
        return q;
    };
    for (&(fc, kind), name) in fr.wells.iter().zip(&fr.well_names) {
        let Ok(out) = kind.outflow(f.mobility, fs.pf[fc as usize]) else {
            continue;
        };
        let rate = -out;
        q.insert(format!("well_rate_{name}"), rate);
    }
    q
}
