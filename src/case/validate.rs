//! Conversion of the decoded raw case into the clean types, with every range and consistency
//! check.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::raw::{
    RawBoundary, RawCase, RawDomain, RawFlow, RawFluid, RawMaterial, RawPermeability, RawTime,
    RawValue, RawWell,
};
use super::{
    list_or_none, one_line, Adaptive, BoundaryCondition, Case, CaseError, CellCentre, Ctx, Exact,
    ExactSolution, FlowControls, Fluid, Geometry, Loads, Material, MeshControls, Output, Physics,
    PressureValue, Refine, SampleLine, Time, Value, Well, WellControl, DEFAULT_AMPLITUDE,
    DEFAULT_BIOT_COEFFICIENT, DEFAULT_CUT, DEFAULT_DT_MIN_FRACTION, DEFAULT_EASY_NEWTON,
    DEFAULT_FLUID_DENSITY, DEFAULT_GROW, DEFAULT_MIN_ANGLE, DEFAULT_STABILIZATION,
    DEFAULT_WELL_RADIUS, IMPLICIT_PART, MAX_STEPS, MIN_ANGLE_RANGE,
};

/// A number, short and readable.
pub(crate) fn num(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-3..1e6).contains(&a) || !x.is_finite() {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

pub(crate) fn pt(p: [f64; 2]) -> String {
    format!("({}, {})", num(p[0]), num(p[1]))
}

fn finite(ctx: &Ctx, key: &str, x: f64, unit: &str) -> Result<f64, CaseError> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(ctx.invalid(
            key,
            format!("must be a finite number, got {}", num(x)),
            format!("give a finite value{unit}"),
        ))
    }
}

fn positive(ctx: &Ctx, key: &str, x: f64, unit: &str) -> Result<f64, CaseError> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(ctx.invalid(
            key,
            format!("must be a positive finite number, got {}", num(x)),
            format!("give a value > 0{unit}"),
        ))
    }
}

fn vec2(ctx: &Ctx, key: &str, v: [f64; 2], unit: &str) -> Result<[f64; 2], CaseError> {
    for (i, c) in v.iter().enumerate() {
        if !c.is_finite() {
            return Err(ctx.invalid(
                &format!("{key}.{i}"),
                format!("must be a finite number, got {}", num(*c)),
                format!("give finite components{unit}"),
            ));
        }
    }
    Ok(v)
}

pub(crate) fn convert(ctx: &Ctx, raw: RawCase, origin: &Path) -> Result<Case, CaseError> {
    let physics = match raw.physics {
        Some(p) => Physics {
            mechanics: p.mechanics.unwrap_or(true),
            flow: p.flow.unwrap_or(false),
        },
        None => Physics {
            mechanics: true,
            flow: false,
        },
    };
    if !physics.mechanics && !physics.flow {
        return Err(ctx.invalid(
            "physics",
            "both mechanics and flow are off, so there is nothing to simulate",
            "set `mechanics = true` or `flow = true` under [physics]",
        ));
    }

    // Geometry: exactly one of [domain] and mesh.file.
    let mesh = raw.mesh.unwrap_or(super::raw::RawMesh {
        size: None,
        min_angle: None,
        file: None,
        refine: None,
    });
    let geometry = match (raw.domain, &mesh.file) {
        (Some(_), Some(_)) => {
            return Err(ctx.invalid(
                "mesh.file",
                "both [domain] and mesh.file give the geometry",
                "keep one: [domain] for a polygon meshed by fracporo, or mesh.file for a Gmsh mesh",
            ))
        }
        (None, None) => {
            return Err(ctx.invalid(
                "domain",
                "no geometry: neither [domain] nor mesh.file is given",
                "add [domain] with `vertices = [[x, y], ...]`, or set `file = \"mesh.msh\"` under [mesh]",
            ))
        }
        (Some(domain), None) => polygon(ctx, domain)?,
        (None, Some(file)) => {
            if file.trim().is_empty() {
                return Err(ctx.invalid(
                    "mesh.file",
                    "is empty",
                    "give a Gmsh MSH 4.1 file path relative to the case file's directory",
                ));
            }
            let p = Path::new(file);
            let resolved = if p.is_absolute() {
                p.to_path_buf()
            } else {
                origin.parent().unwrap_or(Path::new("")).join(p)
            };
            Geometry::MeshFile(resolved)
        }
    };

    let mesh = mesh_controls(ctx, mesh, matches!(geometry, Geometry::MeshFile(_)))?;

    let material = material(ctx, raw.material, physics)?;
    let fluid = match raw.fluid {
        Some(f) => Some(fluid(ctx, f)?),
        None if physics.flow => {
            return Err(CaseError::Missing {
                location: ctx.at(""),
                key: "fluid".into(),
                fix: "physics.flow is true: add a [fluid] table, e.g. `fluid = { viscosity = 1.0e-3, compressibility = 4.4e-10 }`".into(),
            })
        }
        None => None,
    };
    let flow = flow_controls(ctx, raw.flow)?;

    let loads = match raw.loads {
        Some(l) => Loads {
            gravity: vec2(
                ctx,
                "loads.gravity",
                l.gravity.unwrap_or([0.0; 2]),
                " in m/s^2",
            )?,
            body_force: vec2(
                ctx,
                "loads.body_force",
                l.body_force.unwrap_or([0.0; 2]),
                " in N/m^3",
            )?,
        },
        None => Loads {
            gravity: [0.0; 2],
            body_force: [0.0; 2],
        },
    };

    let exact = match raw.exact {
        None => None,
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
            Some(Exact {
                solution,
                amplitude,
                load,
            })
        }
    };

    let part_names = match &geometry {
        Geometry::Polygon { part_names, .. } => Some(part_names.as_slice()),
        Geometry::MeshFile(_) => None,
    };
    let boundary = boundaries(ctx, raw.boundary, part_names, exact.as_ref(), physics)?;
    let vertices = match &geometry {
        Geometry::Polygon { vertices, .. } => Some(vertices.as_slice()),
        Geometry::MeshFile(_) => None,
    };
    let wells = wells(ctx, raw.well, physics, vertices)?;
    let fractures = super::fracture::fractures(ctx, raw.fracture, &geometry, physics)?;
    if physics.flow {
        singular_check(ctx, &material, fluid.as_ref(), physics, &boundary, &wells)?;
    }

    let time = time(ctx, raw.time)?;

    let stem = origin
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "case".to_string());
    let (dir, vtu, raw_lines) = match raw.output {
        None => (None, None, Vec::new()),
        Some(o) => (o.dir, o.vtu, o.line),
    };
    let mut lines = Vec::new();
    for (i, l) in raw_lines.into_iter().enumerate() {
        let key = |k: &str| format!("output.line.{i}.{k}");
        if l.name.trim().is_empty()
            || !l
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(ctx.invalid(
                &key("name"),
                format!(
                    "`{}` is not a usable file-name part",
                    one_line(l.name.clone())
                ),
                "use letters, digits, `_` or `-`, e.g. \"y07\"",
            ));
        }
        if lines.iter().any(|x: &SampleLine| x.name == l.name) {
            return Err(ctx.invalid(
                &key("name"),
                format!("`{}` is used twice", l.name),
                "give each line its own name",
            ));
        }
        if !(l.from.iter().chain(&l.to).all(|v| v.is_finite())) || l.from == l.to {
            return Err(ctx.invalid(
                &key("to"),
                "the line has no length (or a non-finite end)",
                "give two distinct points",
            ));
        }
        let points = l.points.unwrap_or(201);
        if !(2..=100_000).contains(&points) {
            return Err(ctx.invalid(
                &key("points"),
                format!("{points} is out of range"),
                "give 2 to 100000 sample points",
            ));
        }
        lines.push(SampleLine {
            name: l.name,
            from: l.from,
            to: l.to,
            points: points as usize,
        });
    }
    let dir = match dir {
        Some(d) if d.trim().is_empty() => {
            return Err(ctx.invalid(
                "output.dir",
                "is empty",
                format!("give a directory such as \"out/{stem}\", or leave the key out"),
            ))
        }
        Some(d) => PathBuf::from(d),
        None => Path::new("out").join(&stem),
    };
    let output_lines = lines;

    Ok(Case {
        title: raw.title,
        description: raw.description,
        physics,
        geometry,
        mesh,
        material,
        loads,
        boundary,
        exact,
        time,
        output: Output {
            dir,
            vtu: vtu.unwrap_or(true),
            lines: output_lines,
        },
        source: origin.to_path_buf(),
        fluid,
        flow,
        wells,
        fractures,
    })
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

fn material(ctx: &Ctx, m: RawMaterial, physics: Physics) -> Result<Material, CaseError> {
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

fn fluid(ctx: &Ctx, f: RawFluid) -> Result<Fluid, CaseError> {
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

fn flow_controls(ctx: &Ctx, f: Option<RawFlow>) -> Result<FlowControls, CaseError> {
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

fn wells(
    ctx: &Ctx,
    raw: Vec<RawWell>,
    physics: Physics,
    vertices: Option<&[[f64; 2]]>,
) -> Result<Vec<Well>, CaseError> {
    if !raw.is_empty() && !physics.flow {
        return Err(ctx.invalid(
            "well",
            "wells need flow, but physics.flow is false",
            "set `flow = true` under [physics], or remove the [[well]] entries",
        ));
    }
    let mut out: Vec<Well> = Vec::with_capacity(raw.len());
    for (i, w) in raw.into_iter().enumerate() {
        let key = format!("well.{i}");
        unique_name(
            ctx,
            "well",
            i,
            &w.name,
            out.iter().map(|o| o.name.as_str()),
            "\"injector\"",
        )?;
        let point = vec2(ctx, &format!("{key}.point"), w.point, " in m")?;
        if let Some(v) = vertices {
            if !inside(point, v) {
                return Err(ctx.invalid(
                    &format!("{key}.point"),
                    format!("{} is not inside the [domain] polygon", pt(point)),
                    "give a point strictly inside the domain",
                ));
            }
        }
        let control = match (w.rate, w.bottom_hole_pressure) {
            (Some(_), Some(_)) => {
                return Err(ctx.invalid(
                    &key,
                    "gives both `rate` and `bottom_hole_pressure`",
                    "keep exactly one: `rate` (m^2/s, + = injection) or `bottom_hole_pressure` (Pa)",
                ))
            }
            (None, None) => {
                return Err(CaseError::Missing {
                    location: ctx.at(&key),
                    key: format!("{key}.rate"),
                    fix: "add `rate = 1.0e-4` (m^2/s, + = injection) or `bottom_hole_pressure = 2.0e6` (Pa) under this [[well]]".into(),
                })
            }
            (Some(rate), None) => {
                if w.radius.is_some() {
                    return Err(ctx.invalid(
                        &format!("{key}.radius"),
                        "has no effect on a rate-controlled well",
                        "remove it (it is used with `bottom_hole_pressure`)",
                    ));
                }
                WellControl::Rate(finite(ctx, &format!("{key}.rate"), rate, " in m^2/s")?)
            }
            (None, Some(p)) => WellControl::BottomHolePressure {
                pressure: finite(ctx, &format!("{key}.bottom_hole_pressure"), p, " in Pa")?,
                radius: positive(
                    ctx,
                    &format!("{key}.radius"),
                    w.radius.unwrap_or(DEFAULT_WELL_RADIUS),
                    " in m, e.g. 0.1",
                )?,
            },
        };
        out.push(Well {
            name: w.name,
            point,
            control,
        });
    }
    Ok(out)
}

/// Is `p` strictly inside the polygon `v` (even-odd rule; points on an edge are outside)?
fn inside(p: [f64; 2], v: &[[f64; 2]]) -> bool {
    let n = v.len();
    for i in 0..n {
        let (a, b) = (v[i], v[(i + 1) % n]);
        if side(a, b, p) == 0 && within(p, a, b) {
            return false;
        }
    }
    let mut odd = false;
    for i in 0..n {
        let (a, b) = (v[i], v[(i + 1) % n]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
            if p[0] < x {
                odd = !odd;
            }
        }
    }
    odd
}

/// With flow: a pure-Neumann problem with no storage has a singular matrix.
fn singular_check(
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

fn time(ctx: &Ctx, t: Option<RawTime>) -> Result<Time, CaseError> {
    let Some(t) = t else {
        return Ok(Time::fixed(1.0, 1));
    };
    let end = positive(ctx, "time.end", t.end.unwrap_or(1.0), " in s")?;
    let steps = t.steps.unwrap_or(1);
    if steps < 1 {
        return Err(ctx.invalid(
            "time.steps",
            format!("must be at least 1, got {steps}"),
            "give a number of steps >= 1",
        ));
    }
    let steps = usize::try_from(steps)
        .ok()
        .filter(|&s| s <= MAX_STEPS)
        .ok_or_else(|| {
            ctx.invalid(
                "time.steps",
                format!("{steps} is more than the limit of {MAX_STEPS} steps"),
                "give fewer steps",
            )
        })?;
    let first_step = t
        .first_step
        .map(|x| positive(ctx, "time.first_step", x, " in s, e.g. 1.0e-3"))
        .transpose()?;
    let growth = t.growth.unwrap_or(1.0);
    if !(growth.is_finite() && growth >= 1.0) {
        return Err(ctx.invalid(
            "time.growth",
            format!("must be a finite number >= 1, got {}", num(growth)),
            "give a growth factor such as 1.2 (1 = constant steps)",
        ));
    }
    if growth != 1.0 && first_step.is_none() {
        return Err(ctx.invalid(
            "time.growth",
            "has no effect without time.first_step (steps are then end/steps)",
            "add `first_step = 1.0e-3` under [time], or remove growth",
        ));
    }
    let max_step = t
        .max_step
        .map(|x| positive(ctx, "time.max_step", x, " in s"))
        .transpose()?;
    let output_times = t.output_times.clone().unwrap_or_default();
    let tol = super::schedule::SNAP * end;
    let mut prev = 0.0;
    for (i, &x) in output_times.iter().enumerate() {
        let key = format!("time.output_times.{i}");
        if !(x.is_finite() && x > 0.0 && x <= end) {
            return Err(ctx.invalid(
                &key,
                format!("{} is outside (0, end] = (0, {}]", num(x), num(end)),
                "list output times after 0 and no later than time.end",
            ));
        }
        if x <= prev + tol {
            return Err(ctx.invalid(
                &key,
                format!(
                    "{} does not come after the previous time {}",
                    num(x),
                    num(prev)
                ),
                "list output times in strictly increasing order, without repeats",
            ));
        }
        if x < end && x > end - tol {
            return Err(ctx.invalid(
                &key,
                format!(
                    "{} is too close to time.end = {} to be a separate step",
                    num(x),
                    num(end)
                ),
                "use time.end itself, or an earlier time",
            ));
        }
        prev = x;
    }
    let time = Time {
        end,
        steps,
        first_step,
        growth,
        max_step,
        output_times,
        adaptive: None,
    };
    let adaptive = adaptive(ctx, &t, &time)?;
    if adaptive.is_some() {
        // The controller chooses the steps; it stops at MAX_STEPS accepted steps itself.
        return Ok(Time { adaptive, ..time });
    }
    if time.schedule_limited(MAX_STEPS).is_none() {
        let key = if first_step.is_some() {
            "time.first_step"
        } else if max_step.is_some() {
            "time.max_step"
        } else {
            "time.steps"
        };
        return Err(ctx.invalid(
            key,
            format!("the schedule would take more than {MAX_STEPS} steps"),
            "give larger steps (time.first_step, time.growth, time.max_step)",
        ));
    }
    Ok(time)
}

/// The adaptive controller's settings (`time.adaptive = true`), checked against the schedule keys.
fn adaptive(ctx: &Ctx, t: &RawTime, time: &Time) -> Result<Option<Adaptive>, CaseError> {
    let on = t.adaptive.unwrap_or(false);
    if !on {
        let given = [
            ("time.dt_min", t.dt_min.is_some()),
            ("time.dt_max", t.dt_max.is_some()),
            ("time.grow", t.grow.is_some()),
            ("time.cut", t.cut.is_some()),
            ("time.easy_newton", t.easy_newton.is_some()),
            ("time.easy_krylov", t.easy_krylov.is_some()),
        ];
        if let Some((key, _)) = given.iter().find(|(_, g)| *g) {
            return Err(ctx.invalid(
                key,
                "has no effect without adaptive time stepping",
                "add `adaptive = true` under [time], or remove the key",
            ));
        }
        return Ok(None);
    }
    if time.growth != 1.0 {
        return Err(ctx.invalid(
            "time.growth",
            "is the growth of the fixed geometric schedule; with time.adaptive the step grows by time.grow after easy steps",
            "remove `growth` (use `grow = 1.5` under [time])",
        ));
    }
    let first = time.initial_step();
    let dt_max = match t.dt_max {
        Some(x) => positive(ctx, "time.dt_max", x, " in s")?,
        None => time.max_step.unwrap_or(time.end).min(time.end),
    };
    let dt_min = match t.dt_min {
        Some(x) => positive(ctx, "time.dt_min", x, " in s")?,
        None => (DEFAULT_DT_MIN_FRACTION * first).min(dt_max),
    };
    if dt_min > dt_max {
        return Err(ctx.invalid(
            "time.dt_min",
            format!(
                "{} is larger than time.dt_max = {}",
                num(dt_min),
                num(dt_max)
            ),
            "give dt_min <= dt_max",
        ));
    }
    if dt_min > first {
        return Err(ctx.invalid(
            "time.dt_min",
            format!(
                "{} is larger than the first step {} (time.first_step, or time.end / time.steps)",
                num(dt_min),
                num(first)
            ),
            "give a dt_min below the first step, or a larger first step",
        ));
    }
    if time.end / dt_min > 1e15 {
        return Err(ctx.invalid(
            "time.dt_min",
            format!(
                "{} is below 1e-15 * time.end = {}: such a step does not advance the time in floating point",
                num(dt_min),
                num(time.end)
            ),
            "give a larger dt_min",
        ));
    }
    let grow = t.grow.unwrap_or(DEFAULT_GROW);
    if !(grow.is_finite() && grow > 1.0) {
        return Err(ctx.invalid(
            "time.grow",
            format!("must be a finite number > 1, got {}", num(grow)),
            "give a growth factor after easy steps such as 1.5",
        ));
    }
    let cut = t.cut.unwrap_or(DEFAULT_CUT);
    if !(cut.is_finite() && cut > 0.0 && cut < 1.0) {
        return Err(ctx.invalid(
            "time.cut",
            format!("must be a number in (0, 1), got {}", num(cut)),
            "give the factor a failed step is shortened by, such as 0.5",
        ));
    }
    let count = |key: &str, v: i64| -> Result<usize, CaseError> {
        usize::try_from(v).ok().filter(|&n| n >= 1).ok_or_else(|| {
            ctx.invalid(
                key,
                format!("must be an integer >= 1, got {v}"),
                "give an iteration count >= 1",
            )
        })
    };
    let easy_newton = match t.easy_newton {
        Some(v) => count("time.easy_newton", v)?,
        None => DEFAULT_EASY_NEWTON,
    };
    let easy_krylov = t
        .easy_krylov
        .map(|v| count("time.easy_krylov", v))
        .transpose()?;
    Ok(Some(Adaptive {
        dt_min,
        dt_max,
        grow,
        cut,
        easy_newton,
        easy_krylov,
    }))
}

fn mesh_controls(
    ctx: &Ctx,
    mesh: super::raw::RawMesh,
    from_file: bool,
) -> Result<MeshControls, CaseError> {
    if from_file {
        for (key, given) in [
            ("mesh.size", mesh.size.is_some()),
            ("mesh.min_angle", mesh.min_angle.is_some()),
            ("mesh.refine", mesh.refine.is_some()),
        ] {
            if given {
                return Err(ctx.invalid(
                    key,
                    "has no effect when the mesh is read from mesh.file",
                    "remove it, or give a [domain] polygon instead of mesh.file",
                ));
            }
        }
        return Ok(MeshControls {
            size: None,
            min_angle: DEFAULT_MIN_ANGLE,
            refine: Vec::new(),
        });
    }
    let Some(size) = mesh.size else {
        return Err(CaseError::Missing {
            location: ctx.at("mesh"),
            key: "mesh.size".into(),
            fix: "add `size = 0.05` (target edge length, m) under [mesh]".into(),
        });
    };
    let size = positive(ctx, "mesh.size", size, " (target edge length in m)")?;
    let min_angle = mesh.min_angle.unwrap_or(DEFAULT_MIN_ANGLE);
    let (lo, hi) = MIN_ANGLE_RANGE;
    if !(min_angle.is_finite() && (lo..=hi).contains(&min_angle)) {
        return Err(ctx.invalid(
            "mesh.min_angle",
            format!(
                "{} degrees is out of range [{lo}, {hi}]: below {lo} triangles get too poor for accurate stresses and two-point fluxes, above {hi} Delaunay refinement may not terminate",
                num(min_angle)
            ),
            format!("give a value in [{lo}, {hi}], e.g. the default {DEFAULT_MIN_ANGLE}"),
        ));
    }
    let mut refine = Vec::new();
    for (i, r) in mesh.refine.unwrap_or_default().into_iter().enumerate() {
        let key = format!("mesh.refine.{i}");
        let point = vec2(ctx, &format!("{key}.point"), r.point, " in m")?;
        let rsize = positive(ctx, &format!("{key}.size"), r.size, " in m")?;
        let radius = positive(ctx, &format!("{key}.radius"), r.radius, " in m")?;
        if rsize > size {
            return Err(ctx.invalid(
                &format!("{key}.size"),
                format!(
                    "{} is larger than mesh.size = {}, so it would not refine anything",
                    num(rsize),
                    num(size)
                ),
                "give a local size smaller than mesh.size",
            ));
        }
        refine.push(Refine {
            point,
            size: rsize,
            radius,
        });
    }
    Ok(MeshControls {
        size: Some(size),
        min_angle,
        refine,
    })
}

fn polygon(ctx: &Ctx, domain: RawDomain) -> Result<Geometry, CaseError> {
    let key = "domain.vertices";
    let v = domain.vertices;
    let n = v.len();
    if n < 3 {
        return Err(ctx.invalid(
            key,
            format!("the polygon has {n} vertices, at least 3 are needed"),
            "list the polygon's corners in order, e.g. [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]",
        ));
    }
    for (i, p) in v.iter().enumerate() {
        vec2(ctx, &format!("{key}.{i}"), *p, " in m")?;
    }
    let edge = |i: usize| (v[i], v[(i + 1) % n]);
    for i in 0..n {
        let (a, b) = edge(i);
        if a == b {
            return Err(ctx.invalid(
                key,
                format!(
                    "edge {i} has zero length: vertices {i} and {} are both {}",
                    (i + 1) % n,
                    pt(a)
                ),
                "remove the repeated vertex",
            ));
        }
    }
    for i in 0..n {
        for j in (i + 1)..n {
            let (a, b) = edge(i);
            let (c, d) = edge(j);
            let adjacent = j == i + 1 || (i == 0 && j == n - 1);
            let bad = if adjacent {
                // Shared vertex s; the other ends p (edge i) and q (edge j) must not fold back
                // onto each other along one line.
                let (s, p, q) = if j == i + 1 { (b, a, d) } else { (a, b, c) };
                folds_back(s, p, q)
            } else {
                segments_touch(a, b, c, d)
            };
            if bad {
                let how = if adjacent {
                    "overlaps"
                } else {
                    "touches or crosses"
                };
                let at = crossing(a, b, c, d)
                    .map(|x| format!(" at {}", pt(x)))
                    .unwrap_or_default();
                return Err(ctx.invalid(
                    key,
                    format!(
                        "the polygon intersects itself: edge {i} from {} to {} {how} edge {j} from {} to {}{at}",
                        pt(a), pt(b), pt(c), pt(d)
                    ),
                    "list the vertices in order around the boundary (either orientation) so that no two edges meet except at shared corners",
                ));
            }
        }
    }

    // Parts: every edge at most once; unlisted edges go to the implicit part.
    let mut owner: Vec<Option<String>> = vec![None; n];
    for (name, edges) in &domain.parts {
        let pkey = format!("domain.parts.{name}");
        if name.trim().is_empty() {
            return Err(ctx.invalid(
                &pkey,
                "a part name is empty",
                "give the part a name such as \"bottom\"",
            ));
        }
        if edges.is_empty() {
            return Err(ctx.invalid(
                &pkey,
                "lists no edges",
                format!("list edge indices in 0..{n} (edge i joins vertex i and i+1), or remove the part"),
            ));
        }
        for &e in edges {
            let idx = usize::try_from(e).ok().filter(|&k| k < n);
            let Some(k) = idx else {
                return Err(ctx.invalid(
                    &pkey,
                    format!("edge index {e} is out of range: the polygon has {n} edges, numbered 0 to {}", n - 1),
                    format!("use indices 0..={} (edge i joins vertex i and i+1 mod {n})", n - 1),
                ));
            };
            if let Some(prev) = &owner[k] {
                let where_ = if prev == name {
                    format!("twice in part `{name}`")
                } else {
                    format!("in both parts `{prev}` and `{name}`")
                };
                return Err(ctx.invalid(
                    &pkey,
                    format!("edge {k} is listed {where_}"),
                    "list every edge in at most one part",
                ));
            }
            owner[k] = Some(name.clone());
        }
    }
    let mut names: Vec<String> = domain
        .parts
        .keys()
        .filter(|k| k.as_str() != IMPLICIT_PART)
        .cloned()
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    if owner.iter().any(|o| o.is_none()) || domain.parts.contains_key(IMPLICIT_PART) {
        names.push(IMPLICIT_PART.to_string());
    }
    let id: BTreeMap<&str, u32> = names
        .iter()
        .enumerate()
        .map(|(i, s)| (s.as_str(), i as u32))
        .collect();
    let edge_parts = owner
        .iter()
        .map(|o| id[o.as_deref().unwrap_or(IMPLICIT_PART)])
        .collect();
    Ok(Geometry::Polygon {
        vertices: v,
        edge_parts,
        part_names: names,
    })
}

fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

fn norm(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt()
}

/// Sign of orient(a, b, c), zero within a relative tolerance.
fn side(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> i8 {
    let o = orient(a, b, c);
    let tol = 1e-12 * norm(a, b) * norm(a, c).max(norm(b, c));
    if o > tol {
        1
    } else if o < -tol {
        -1
    } else {
        0
    }
}

/// For p collinear with segment ab: is p within its bounding box?
fn within(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> bool {
    let tol = 1e-12 * norm(a, b);
    (0..2).all(|k| p[k] >= a[k].min(b[k]) - tol && p[k] <= a[k].max(b[k]) + tol)
}

/// Do closed segments ab and cd share any point?
fn segments_touch(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let (d1, d2) = (side(a, b, c), side(a, b, d));
    let (d3, d4) = (side(c, d, a), side(c, d, b));
    if d1 * d2 < 0 && d3 * d4 < 0 {
        return true;
    }
    (d1 == 0 && within(c, a, b))
        || (d2 == 0 && within(d, a, b))
        || (d3 == 0 && within(a, c, d))
        || (d4 == 0 && within(b, c, d))
}

/// Two edges meeting at s, with other ends p and q: do they overlap along one line?
fn folds_back(s: [f64; 2], p: [f64; 2], q: [f64; 2]) -> bool {
    let dot = (p[0] - s[0]) * (q[0] - s[0]) + (p[1] - s[1]) * (q[1] - s[1]);
    side(s, p, q) == 0 && dot > 0.0
}

/// The crossing point of the lines through ab and cd, when they are not parallel.
fn crossing(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> Option<[f64; 2]> {
    let r = [b[0] - a[0], b[1] - a[1]];
    let s = [d[0] - c[0], d[1] - c[1]];
    let den = r[0] * s[1] - r[1] * s[0];
    if den.abs() <= 1e-12 * norm(a, b) * norm(c, d) {
        return None;
    }
    let t = ((c[0] - a[0]) * s[1] - (c[1] - a[1]) * s[0]) / den;
    Some([a[0] + t * r[0], a[1] + t * r[1]])
}

fn displacement_value(
    ctx: &Ctx,
    key: &str,
    v: Option<RawValue>,
    has_exact: bool,
) -> Result<Option<Value>, CaseError> {
    match v {
        None => Ok(None),
        Some(RawValue::Number(x)) => Ok(Some(Value::Fixed(finite(ctx, key, x, " in m")?))),
        Some(RawValue::Text(s)) if s == "exact" => {
            if has_exact {
                Ok(Some(Value::Exact))
            } else {
                Err(ctx.invalid(
                    key,
                    "\"exact\" needs an exact solution, but there is no [exact] table",
                    "add [exact] with `solution = \"elastic-mms\"`, or give a number (m)",
                ))
            }
        }
        Some(RawValue::Text(s)) if s == "plate" => Ok(Some(Value::Plate)),
        Some(RawValue::Text(s)) => Err(ctx.invalid(
            key,
            format!("the string {:?} is not a displacement", one_line(s)),
            "give a number (m), \"exact\" or \"plate\"",
        )),
    }
}

fn boundaries(
    ctx: &Ctx,
    raw: Vec<RawBoundary>,
    parts: Option<&[String]>,
    exact: Option<&Exact>,
    physics: Physics,
) -> Result<Vec<BoundaryCondition>, CaseError> {
    let has_exact = exact.is_some();
    let mechanics = physics.mechanics;
    let mut out: Vec<BoundaryCondition> = Vec::with_capacity(raw.len());
    for (i, b) in raw.into_iter().enumerate() {
        let key = format!("boundary.{i}");
        let part_key = format!("{key}.part");
        if b.part.trim().is_empty() {
            return Err(ctx.invalid(
                &part_key,
                "is empty",
                "name a boundary part, e.g. \"bottom\"",
            ));
        }
        if let Some(names) = parts {
            if !names.iter().any(|n| n == &b.part) {
                return Err(ctx.invalid(
                    &part_key,
                    format!(
                        "there is no boundary part `{}` in [domain.parts]",
                        one_line(b.part.clone())
                    ),
                    format!("use one of: {}", list_or_none(names)),
                ));
            }
        }
        if let Some(j) = out.iter().position(|o| o.part == b.part) {
            return Err(ctx.invalid(
                &part_key,
                format!(
                    "part `{}` already has conditions in boundary.{j}",
                    one_line(b.part.clone())
                ),
                "merge the two [[boundary]] entries into one",
            ));
        }
        if !mechanics {
            for (name, given) in [
                ("ux", b.ux.is_some()),
                ("uy", b.uy.is_some()),
                ("traction", b.traction.is_some()),
                ("displacement", b.displacement.is_some()),
                ("plate_force", b.plate_force.is_some()),
            ] {
                if given {
                    return Err(ctx.invalid(
                        &format!("{key}.{name}"),
                        "is a mechanics condition, but physics.mechanics is false",
                        "remove it, or set `mechanics = true` under [physics]",
                    ));
                }
            }
        }
        if !physics.flow {
            for (name, given) in [
                ("pressure", b.pressure.is_some()),
                ("flux", b.flux.is_some()),
            ] {
                if given {
                    return Err(ctx.invalid(
                        &format!("{key}.{name}"),
                        "is a flow condition, but physics.flow is false",
                        "remove it, or set `flow = true` under [physics]",
                    ));
                }
            }
        }
        if b.pressure.is_some() && b.flux.is_some() {
            return Err(ctx.invalid(
                &format!("{key}.flux"),
                "is given together with pressure on the same part",
                "give either `pressure` (Pa) or `flux` (m/s, + = into the domain), not both",
            ));
        }
        let pkey = format!("{key}.pressure");
        let pressure = match b.pressure {
            None => None,
            Some(RawValue::Number(x)) => Some(PressureValue::Fixed(finite(ctx, &pkey, x, " in Pa")?)),
            Some(RawValue::Text(s)) if s == "exact" => match exact {
                Some(e) if e.solution.is_poroelastic() => Some(PressureValue::Exact),
                Some(e) => {
                    return Err(ctx.invalid(
                        &pkey,
                        format!("\"exact\" needs an exact solution with a pressure field, but `{}` has none", e.solution.name()),
                        "use exact solution \"terzaghi\" or \"mandel\", or give a number (Pa)",
                    ))
                }
                None => {
                    return Err(ctx.invalid(
                        &pkey,
                        "\"exact\" needs an exact solution, but there is no [exact] table",
                        "add [exact] with `solution = \"terzaghi\"`, or give a number (Pa)",
                    ))
                }
            },
            Some(RawValue::Text(s)) => {
                return Err(ctx.invalid(
                    &pkey,
                    format!("the string {:?} is not a pressure", one_line(s)),
                    "give a number (Pa) or \"exact\"",
                ))
            }
        };
        let flux = b
            .flux
            .map(|q| {
                finite(
                    ctx,
                    &format!("{key}.flux"),
                    q,
                    " in m/s, + = into the domain",
                )
            })
            .transpose()?;
        let (ux, uy) = match b.displacement {
            Some(d) => {
                let dkey = format!("{key}.displacement");
                if d != "exact" {
                    return Err(ctx.invalid(
                        &dkey,
                        format!("{:?} is not a known displacement source", one_line(d)),
                        "use \"exact\", or give ux and uy as numbers instead",
                    ));
                }
                if b.ux.is_some() || b.uy.is_some() {
                    return Err(ctx.invalid(
                        &dkey,
                        "is given together with ux or uy",
                        "give either `displacement = \"exact\"` or ux/uy, not both",
                    ));
                }
                if !has_exact {
                    return Err(ctx.invalid(
                        &dkey,
                        "\"exact\" needs an exact solution, but there is no [exact] table",
                        "add [exact] with `solution = \"elastic-mms\"`, or give ux and uy as numbers",
                    ));
                }
                (Some(Value::Exact), Some(Value::Exact))
            }
            None => (
                displacement_value(ctx, &format!("{key}.ux"), b.ux, has_exact)?,
                displacement_value(ctx, &format!("{key}.uy"), b.uy, has_exact)?,
            ),
        };
        let traction = match b.traction {
            None => None,
            Some(t) => {
                let tkey = format!("{key}.traction");
                let t = vec2(ctx, &tkey, t, " in Pa")?;
                for (c, (name, u)) in [("ux", &ux), ("uy", &uy)].into_iter().enumerate() {
                    if u.is_some() && t[c] != 0.0 {
                        return Err(ctx.invalid(
                            &tkey,
                            format!(
                                "component {c} is {} but {name} is prescribed on this part, so that traction component would be ignored",
                                num(t[c])
                            ),
                            format!("set traction component {c} to 0, or drop {name}"),
                        ));
                    }
                }
                Some(t)
            }
        };
        let plate = [ux, uy]
            .iter()
            .filter(|u| **u == Some(Value::Plate))
            .count();
        if plate > 1 {
            return Err(ctx.invalid(
                &format!("{key}.uy"),
                "both ux and uy are \"plate\" on this part; a rigid plate moves along one component",
                "make only one of ux, uy \"plate\" (the other may be a number or left free)",
            ));
        }
        let fkey = format!("{key}.plate_force");
        let plate_force = match (plate, b.plate_force) {
            (1, Some(f)) => Some(finite(ctx, &fkey, f, " in N/m, + = along the + axis")?),
            (1, None) => {
                return Err(CaseError::Missing {
                    location: ctx.at(&key),
                    key: fkey,
                    fix: "a \"plate\" component needs the total force on the plate: add `plate_force = -1.0e4` (N/m, + = along the + axis) under this [[boundary]]".into(),
                })
            }
            (_, Some(_)) => {
                return Err(ctx.invalid(
                    &fkey,
                    "is given but neither ux nor uy is \"plate\" on this part",
                    "set `ux = \"plate\"` or `uy = \"plate\"`, or remove plate_force",
                ))
            }
            (_, None) => None,
        };
        out.push(BoundaryCondition {
            part: b.part,
            ux,
            uy,
            traction,
            pressure,
            flux,
            plate_force,
        });
    }
    let fixes = |u: &Option<Value>| matches!(u, Some(Value::Fixed(_) | Value::Exact));
    if mechanics && !out.iter().any(|b| fixes(&b.ux) || fixes(&b.uy)) {
        return Err(ctx.invalid(
            "boundary",
            "no boundary part has a prescribed displacement (a \"plate\" component does not count), so the body can move as a rigid body",
            "add a [[boundary]] with ux and/or uy on at least one part (e.g. `part = \"bottom\"`, `ux = 0.0`, `uy = 0.0`)",
        ));
    }
    Ok(out)
}

/// Checks that entry `index` of the array of tables `table` (`well`, `fracture`) has a non-empty
/// name not used by an earlier entry; `example` is a valid name for the message.
pub(crate) fn unique_name<'a>(
    ctx: &Ctx,
    table: &str,
    index: usize,
    name: &str,
    earlier: impl Iterator<Item = &'a str>,
    example: &str,
) -> Result<(), CaseError> {
    let key = format!("{table}.{index}.name");
    if name.trim().is_empty() {
        return Err(ctx.invalid(
            &key,
            "is empty",
            format!("give the {table} a name such as {example}"),
        ));
    }
    if let Some(j) = earlier.into_iter().position(|o| o == name) {
        return Err(ctx.invalid(
            &key,
            format!(
                "{table} name `{}` is already used by {table}.{j}",
                one_line(name.to_string())
            ),
            format!("give every {table} a unique name"),
        ));
    }
    Ok(())
}
