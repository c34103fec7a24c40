//! Writing a case back as a complete TOML case file.

use super::{
    Case, FracturePermeability, Geometry, PressureValue, Value, WellControl, IMPLICIT_PART,
};
use toml::{Table, Value as V};

fn v2(p: [f64; 2]) -> V {
    V::Array(vec![V::Float(p[0]), V::Float(p[1])])
}

fn disp(v: Value) -> V {
    match v {
        Value::Fixed(x) => V::Float(x),
        Value::Exact => V::String("exact".into()),
        Value::Plate => V::String("plate".into()),
    }
}

fn m2(k: [[f64; 2]; 2]) -> V {
    if k[0][1] == 0.0 && k[1][0] == 0.0 && k[0][0] == k[1][1] {
        V::Float(k[0][0])
    } else {
        V::Array(vec![v2(k[0]), v2(k[1])])
    }
}

fn opt(t: &mut Table, key: &str, x: Option<f64>) {
    if let Some(x) = x {
        t.insert(key.into(), V::Float(x));
    }
}

fn path_text(p: &std::path::Path) -> V {
    V::String(p.to_string_lossy().into_owned())
}

pub(crate) fn to_toml_string(case: &Case) -> String {
    let mut root = Table::new();
    if let Some(t) = &case.title {
        root.insert("title".into(), V::String(t.clone()));
    }
    if let Some(d) = &case.description {
        root.insert("description".into(), V::String(d.clone()));
    }
    let mut physics = Table::new();
    physics.insert("mechanics".into(), V::Boolean(case.physics.mechanics));
    physics.insert("flow".into(), V::Boolean(case.physics.flow));
    root.insert("physics".into(), V::Table(physics));
    write_mesh(case, &mut root);
    write_material(case, &mut root);
    write_fluid_flow(case, &mut root);
    write_wells(case, &mut root);
    write_fractures(case, &mut root);
    write_loads_boundary(case, &mut root);
    write_exact_time(case, &mut root);
    write_output(case, &mut root);
    toml::to_string(&root).unwrap_or_default()
}

/// The `[domain]` and `[mesh]` tables (or `mesh.file`).
fn write_mesh(case: &Case, root: &mut Table) {
    let mut mesh = Table::new();
    match &case.geometry {
        Geometry::Polygon {
            vertices,
            edge_parts,
            part_names,
        } => {
            let mut domain = Table::new();
            domain.insert(
                "vertices".into(),
                V::Array(vertices.iter().map(|p| v2(*p)).collect()),
            );
            let mut parts = Table::new();
            for (id, name) in part_names.iter().enumerate() {
                let edges: Vec<V> = edge_parts
                    .iter()
                    .enumerate()
                    .filter(|(_, &p)| p as usize == id)
                    .map(|(e, _)| V::Integer(e as i64))
                    .collect();
                if !edges.is_empty() || name != IMPLICIT_PART {
                    parts.insert(name.clone(), V::Array(edges));
                }
            }
            domain.insert("parts".into(), V::Table(parts));
            root.insert("domain".into(), V::Table(domain));
            if let Some(size) = case.mesh.size {
                mesh.insert("size".into(), V::Float(size));
            }
            mesh.insert("min_angle".into(), V::Float(case.mesh.min_angle));
            if !case.mesh.refine.is_empty() {
                let refine = case
                    .mesh
                    .refine
                    .iter()
                    .map(|r| {
                        let mut t = Table::new();
                        t.insert("point".into(), v2(r.point));
                        t.insert("size".into(), V::Float(r.size));
                        t.insert("radius".into(), V::Float(r.radius));
                        V::Table(t)
                    })
                    .collect();
                mesh.insert("refine".into(), V::Array(refine));
            }
        }
        Geometry::MeshFile(file) => {
            let abs = std::path::absolute(file).unwrap_or_else(|_| file.clone());
            mesh.insert("file".into(), path_text(&abs));
        }
    }
    root.insert("mesh".into(), V::Table(mesh));
}

/// The `[material]` table.
fn write_material(case: &Case, root: &mut Table) {
    let m = &case.material;
    let mut material = Table::new();
    if case.physics.mechanics {
        material.insert("young_modulus".into(), V::Float(m.young_modulus));
        material.insert("poisson_ratio".into(), V::Float(m.poisson_ratio));
    }
    material.insert("density".into(), V::Float(m.density));
    material.insert("porosity".into(), V::Float(m.porosity));
    material.insert("biot_coefficient".into(), V::Float(m.biot_coefficient));
    opt(&mut material, "biot_modulus", m.biot_modulus);
    opt(&mut material, "grain_bulk_modulus", m.grain_bulk_modulus);
    if let Some(k) = m.permeability {
        material.insert("permeability".into(), m2(k));
    }
    root.insert("material".into(), V::Table(material));
}

/// The `[fluid]` and `[flow]` tables.
fn write_fluid_flow(case: &Case, root: &mut Table) {
    if let Some(f) = &case.fluid {
        let mut fluid = Table::new();
        fluid.insert("viscosity".into(), V::Float(f.viscosity));
        fluid.insert("compressibility".into(), V::Float(f.compressibility));
        fluid.insert("density".into(), V::Float(f.density));
        root.insert("fluid".into(), V::Table(fluid));
    }

    let mut flow = Table::new();
    flow.insert(
        "cell_centre".into(),
        V::String(case.flow.cell_centre.name().into()),
    );
    flow.insert("stabilization".into(), V::Float(case.flow.stabilization));
    flow.insert(
        "initial_pressure".into(),
        V::Float(case.flow.initial_pressure),
    );
    flow.insert("gravity".into(), V::Boolean(case.flow.gravity));
    root.insert("flow".into(), V::Table(flow));
}

/// The `[[well]]` list.
fn write_wells(case: &Case, root: &mut Table) {
    if !case.wells.is_empty() {
        let list = case
            .wells
            .iter()
            .map(|w| {
                let mut t = Table::new();
                t.insert("name".into(), V::String(w.name.clone()));
                t.insert("point".into(), v2(w.point));
                match w.control {
                    WellControl::Rate(q) => {
                        t.insert("rate".into(), V::Float(q));
                    }
                    WellControl::BottomHolePressure { pressure, radius } => {
                        t.insert("bottom_hole_pressure".into(), V::Float(pressure));
                        t.insert("radius".into(), V::Float(radius));
                    }
                }
                V::Table(t)
            })
            .collect();
        root.insert("well".into(), V::Array(list));
    }
}

/// The `[[fracture]]` list.
fn write_fractures(case: &Case, root: &mut Table) {
    if !case.fractures.is_empty() {
        let list = case
            .fractures
            .iter()
            .map(|f| {
                let mut t = Table::new();
                t.insert("name".into(), V::String(f.name.clone()));
                if !f.points.is_empty() {
                    t.insert(
                        "points".into(),
                        V::Array(f.points.iter().map(|p| v2(*p)).collect()),
                    );
                }
                t.insert("aperture".into(), V::Float(f.aperture));
                t.insert(
                    "permeability".into(),
                    match f.permeability {
                        FracturePermeability::Given(k) => V::Float(k),
                        FracturePermeability::CubicLaw => V::String("cubic".into()),
                    },
                );
                t.insert("normal_stiffness".into(), V::Float(f.normal_stiffness));
                t.insert("shear_stiffness".into(), V::Float(f.shear_stiffness));
                t.insert("biot_coefficient".into(), V::Float(f.biot_coefficient));
                t.insert("storage".into(), V::Boolean(f.storage));
                if let Some(p) = f.pressure {
                    t.insert("pressure".into(), V::Float(p));
                }
                t.insert("contact_stiffness".into(), V::Float(f.contact_stiffness));
                t.insert("volume_change".into(), V::Boolean(f.volume_change));
                V::Table(t)
            })
            .collect();
        root.insert("fracture".into(), V::Array(list));
    }
}

/// The `[loads]` table and the `[[boundary]]` list.
fn write_loads_boundary(case: &Case, root: &mut Table) {
    let mut loads = Table::new();
    loads.insert("gravity".into(), v2(case.loads.gravity));
    loads.insert("body_force".into(), v2(case.loads.body_force));
    root.insert("loads".into(), V::Table(loads));

    if !case.boundary.is_empty() {
        let list = case
            .boundary
            .iter()
            .map(|b| {
                let mut t = Table::new();
                t.insert("part".into(), V::String(b.part.clone()));
                if let Some(u) = b.ux {
                    t.insert("ux".into(), disp(u));
                }
                if let Some(u) = b.uy {
                    t.insert("uy".into(), disp(u));
                }
                if let Some(tr) = b.traction {
                    t.insert("traction".into(), v2(tr));
                }
                match b.pressure {
                    Some(PressureValue::Fixed(p)) => {
                        t.insert("pressure".into(), V::Float(p));
                    }
                    Some(PressureValue::Exact) => {
                        t.insert("pressure".into(), V::String("exact".into()));
                    }
                    None => {}
                }
                opt(&mut t, "flux", b.flux);
                opt(&mut t, "plate_force", b.plate_force);
                V::Table(t)
            })
            .collect();
        root.insert("boundary".into(), V::Array(list));
    }
}

/// The `[exact]` and `[time]` tables.
fn write_exact_time(case: &Case, root: &mut Table) {
    if let Some(e) = &case.exact {
        let mut t = Table::new();
        t.insert("solution".into(), V::String(e.solution.name().into()));
        t.insert("amplitude".into(), V::Float(e.amplitude));
        opt(&mut t, "load", e.load);
        root.insert("exact".into(), V::Table(t));
    }

    let mut time = Table::new();
    time.insert("end".into(), V::Float(case.time.end));
    time.insert(
        "steps".into(),
        V::Integer(i64::try_from(case.time.steps).unwrap_or(i64::MAX)),
    );
    opt(&mut time, "first_step", case.time.first_step);
    time.insert("growth".into(), V::Float(case.time.growth));
    opt(&mut time, "max_step", case.time.max_step);
    time.insert(
        "output_times".into(),
        V::Array(
            case.time
                .output_times
                .iter()
                .map(|&x| V::Float(x))
                .collect(),
        ),
    );
    if let Some(a) = &case.time.adaptive {
        time.insert("adaptive".into(), V::Boolean(true));
        time.insert("dt_min".into(), V::Float(a.dt_min));
        time.insert("dt_max".into(), V::Float(a.dt_max));
        time.insert("grow".into(), V::Float(a.grow));
        time.insert("cut".into(), V::Float(a.cut));
        time.insert("easy_newton".into(), V::Integer(a.easy_newton as i64));
        if let Some(k) = a.easy_krylov {
            time.insert("easy_krylov".into(), V::Integer(k as i64));
        }
    }
    root.insert("time".into(), V::Table(time));
}

/// The `[output]` table.
fn write_output(case: &Case, root: &mut Table) {
    let mut output = Table::new();
    output.insert("dir".into(), path_text(&case.output.dir));
    output.insert("vtu".into(), V::Boolean(case.output.vtu));
    if !case.output.lines.is_empty() {
        let lines = case
            .output
            .lines
            .iter()
            .map(|l| {
                let mut t = Table::new();
                t.insert("name".into(), V::String(l.name.clone()));
                t.insert(
                    "from".into(),
                    V::Array(vec![V::Float(l.from[0]), V::Float(l.from[1])]),
                );
                t.insert(
                    "to".into(),
                    V::Array(vec![V::Float(l.to[0]), V::Float(l.to[1])]),
                );
                t.insert("points".into(), V::Integer(l.points as i64));
                V::Table(t)
            })
            .collect();
        output.insert("line".into(), V::Array(lines));
    }
    root.insert("output".into(), V::Table(output));
}
