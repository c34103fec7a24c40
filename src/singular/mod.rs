//! Refusal of singular scenes before the solve: a piece of the body that some rigid motion moves
//! without any constraint holding it ([`rigid`]), or a piece of the pressure graph whose pressure
//! level nothing fixes ([`flow`]). Either would be "solved" into an arbitrary answer (a direct
//! solver) or fail inside the preconditioner; the message names the piece and what would hold it.

pub mod flow;
pub mod rigid;
pub mod rowspace;

use crate::case::Case;
use crate::dof::PlateSpec;
use crate::mesh::Mesh;
use crate::system::System;

/// Checks the system's mechanics and flow for free rigid motions and floating pressure levels.
/// `geo_mesh` is the conforming mesh (its `constraint_edges` are the fracture cells), `plates` the
/// rigid plates on the system's mesh. The error is one line: the case file, the piece (number, cell
/// count, a point inside) and what to add.
pub fn check(
    case: &Case,
    geo_mesh: &Mesh,
    system: &System,
    plates: &[PlateSpec],
) -> Result<(), String> {
    let src = case.source.display();
    let seg_frac = crate::scene::segment_fractures(case);
    let fracture_name = |k: usize| -> &str {
        geo_mesh
            .constraint_edges
            .get(k)
            .and_then(|e| seg_frac.get(e.1 as usize))
            .map_or("?", |&i| case.fractures[i].name.as_str())
    };
    if let Some(m) = &system.mech {
        let faces: Vec<rigid::Face> = system.fmech.as_ref().map_or(Vec::new(), |fm| {
            fm.faces
                .iter()
                .zip(&fm.geometry)
                .zip(&fm.law)
                .map(|((c, g), l)| rigid::Face {
                    plus: c[0],
                    minus: c[1],
                    normal: g.normal,
                    normal_held: l.kn > 0.0 || l.contact > 0.0,
                    tangent_held: l.ks > 0.0,
                })
                .collect()
        });
        let r = rigid::Restraints {
            mesh: system.mesh,
            dirichlet: &m.dirichlet,
            plates,
            faces: &faces,
        };
        if let Some(free) = rigid::free_motion(&r) {
            let msg = mechanics_message(system.mesh, &r, &free, &fracture_name);
            return Err(format!("{src}: {msg}"));
        }
    }
    if let Some(f) = &system.flow {
        let through_opening: Vec<bool> = match (&system.fmech, &system.mech) {
            (Some(fm), Some(_)) => fm.coupling.as_ref().map_or(Vec::new(), |c| {
                c.volume_change
                    .iter()
                    .zip(&fm.law)
                    .map(|(&v, l)| v && l.biot > 0.0)
                    .collect()
            }),
            _ => Vec::new(),
        };
        if let Some(p) = flow::floating_piece(f, &through_opening) {
            let msg = flow_message(system.mesh, f, &p);
            return Err(format!("{src}: {msg}"));
        }
    }
    Ok(())
}

/// `n` names as "`a`, `b` or `c`" (sorted, without repeats).
fn names(mut n: Vec<&str>, last: &str) -> String {
    n.sort_unstable();
    n.dedup();
    let q: Vec<String> = n.iter().map(|s| format!("`{s}`")).collect();
    match q.len() {
        0 | 1 => q.concat(),
        k => format!("{} {last} {}", q[..k - 1].join(", "), q[k - 1]),
    }
}

/// The centroid of the cell of `cells` nearest to their area centroid: a point inside them.
fn point_inside(mesh: &Mesh, cells: &[u32]) -> [f64; 2] {
    let mut s = [0.0; 3];
    for &c in cells {
        let x = mesh.cell_coords(c);
        let a = crate::geometry::signed_area(x[0], x[1], x[2]).abs();
        let g = crate::geometry::centroid(&x);
        s = [s[0] + a, s[1] + a * g[0], s[2] + a * g[1]];
    }
    let m = [s[1] / s[0], s[2] / s[0]];
    let d = |c: &u32| {
        let g = mesh.centroid(*c);
        (g[0] - m[0]).hypot(g[1] - m[1])
    };
    cells
        .iter()
        .min_by(|a, b| d(a).total_cmp(&d(b)))
        .map_or(m, |&c| mesh.centroid(c))
}

/// The springs that would hold `free`'s pieces: a normal stiffness on the faces it opens, a shear
/// stiffness on those it slides, or both (the first that suffices), as the keys to give and the
/// faces.
fn spring_fix(
    r: &rigid::Restraints,
    free: &rigid::FreeMotion,
) -> Option<(&'static str, Vec<usize>)> {
    let held = |normal: bool, tangent: bool| -> bool {
        let mut faces = r.faces.to_vec();
        if normal {
            free.opens.iter().for_each(|&k| faces[k].normal_held = true);
        }
        if tangent {
            free.slides
                .iter()
                .for_each(|&k| faces[k].tangent_held = true);
        }
        let again = rigid::Restraints {
            faces: &faces,
            ..*r
        };
        rigid::free_motion(&again)
            .map_or(true, |f| !f.pieces.iter().any(|p| free.pieces.contains(p)))
    };
    let (o, s) = (free.opens.clone(), free.slides.clone());
    if !o.is_empty() && held(true, false) {
        Some(("normal_stiffness > 0", o))
    } else if !s.is_empty() && held(false, true) {
        Some(("shear_stiffness > 0", s))
    } else if !o.is_empty() && !s.is_empty() && held(true, true) {
        Some((
            "normal_stiffness > 0 and shear_stiffness > 0",
            [o, s].concat(),
        ))
    } else {
        None
    }
}

fn mechanics_message<'a>(
    mesh: &Mesh,
    r: &rigid::Restraints,
    free: &rigid::FreeMotion,
    fracture_name: &dyn Fn(usize) -> &'a str,
) -> String {
    let pieces = rigid::Pieces::of(mesh);
    let in_group = |c: u32| free.pieces.contains(&pieces.of_cell[c as usize]);
    let cells: Vec<u32> = (0..mesh.num_cells() as u32)
        .filter(|&c| in_group(c))
        .collect();
    let x = point_inside(mesh, &cells);
    let numbers: Vec<String> = free.pieces.iter().map(|p| (p + 1).to_string()).collect();
    let which = match numbers.len() {
        1 => format!("piece {}", numbers[0]),
        _ => format!("pieces {} (tied by springs)", numbers.join(", ")),
    };
    let parts: Vec<&str> = mesh
        .boundary_edges
        .iter()
        .filter(|e| in_group(e.cell))
        .map(|e| mesh.part_names[e.part as usize].as_str())
        .collect();
    let mut fixes = Vec::new();
    if !parts.is_empty() {
        fixes.push(format!(
            "add displacement conditions (ux, uy) on its boundary parts {}",
            names(parts, "or")
        ));
    }
    if let Some((keys, faces)) = spring_fix(r, free) {
        let f: Vec<&str> = faces.iter().map(|&k| fracture_name(k)).collect();
        fixes.push(format!("give {keys} to fracture {}", names(f, "and")));
    }
    if fixes.is_empty() {
        fixes.push("add a displacement condition or a rigid plate on it".to_string());
    }
    format!(
        "the displacement problem is singular: {which} of {} of the mesh ({} cells, around ({:.4}, {:.4})) can move freely ({}); {}",
        pieces.count,
        cells.len(),
        x[0],
        x[1],
        free.describe(),
        fixes.join(", or ")
    )
}

fn flow_message(mesh: &Mesh, f: &crate::system::FlowData, p: &flow::Floating) -> String {
    let x = if p.cells.is_empty() {
        p.fracture_cells
            .first()
            .and_then(|&k| {
                f.fractures
                    .as_ref()
                    .map(|fr| fr.dfm.fracture_centres[k as usize])
            })
            .unwrap_or([f64::NAN; 2])
    } else {
        point_inside(mesh, &p.cells)
    };
    let parts: Vec<&str> = f
        .tpfa
        .boundary_faces
        .iter()
        .filter(|b| p.cells.binary_search(&b.cell).is_ok())
        .map(|b| mesh.part_names[b.part as usize].as_str())
        .collect();
    let on_parts = if parts.is_empty() {
        String::new()
    } else {
        format!(
            "prescribe `pressure` on one of its boundary parts {}, ",
            names(parts, "or")
        )
    };
    let fractures = if p.fracture_cells.is_empty() {
        String::new()
    } else {
        format!(" and {} fracture cells", p.fracture_cells.len())
    };
    format!(
        "the flow problem is singular: piece {} of {} of the pressure graph ({} cells{fractures}, around ({:.4}, {:.4})) has no storage and nothing fixes its pressure level; {on_parts}add a `bottom_hole_pressure` well in it, or give storage (`fluid.compressibility` > 0 with `material.porosity` > 0)",
        p.index + 1,
        p.pieces,
        p.cells.len(),
        x[0],
        x[1],
    )
}
