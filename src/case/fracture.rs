//! Validation of `[[fracture]]` entries: names, points, inside-the-domain and overlap checks,
//! and the fracture properties.

use super::raw::{RawFracture, RawValue};
use super::validate::{num, pt};
use super::{
    one_line, CaseError, Ctx, Fracture, FracturePermeability, Geometry, Physics,
    DEFAULT_FRACTURE_BIOT_COEFFICIENT,
};

/// Relative tolerance (times the length scale) for geometric tests.
const REL_TOL: f64 = 1e-9;

type P = [f64; 2];

fn sub(a: P, b: P) -> P {
    [a[0] - b[0], a[1] - b[1]]
}

fn dot(a: P, b: P) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

fn cross(a: P, b: P) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

fn dist(a: P, b: P) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

fn lerp(a: P, b: P, t: f64) -> P {
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
}

/// Distance from `p` to the closed segment `ab`.
fn dist_to_segment(p: P, a: P, b: P) -> f64 {
    let ab = sub(b, a);
    let l2 = dot(ab, ab);
    let t = if l2 > 0.0 {
        (dot(sub(p, a), ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    dist(p, lerp(a, b, t))
}

/// Where `p` is relative to a polygon.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Where {
    Inside,
    OnBoundary,
    Outside,
}

fn locate(p: P, v: &[P], tol: f64) -> Where {
    let n = v.len();
    if (0..n).any(|i| dist_to_segment(p, v[i], v[(i + 1) % n]) <= tol) {
        return Where::OnBoundary;
    }
    if super::validate::even_odd(p, v) {
        Where::Inside
    } else {
        Where::Outside
    }
}

/// Parameters `t` in [0, 1] along `ab` where it meets the boundary of polygon `v` (crossings,
/// touches, ends of collinear overlaps), with 0 and 1, sorted.
fn boundary_params(a: P, b: P, v: &[P], tol: f64) -> Vec<f64> {
    let n = v.len();
    let r = sub(b, a);
    let len = dot(r, r).sqrt();
    let mut ts = vec![0.0, 1.0];
    let mut push = |t: f64| {
        if t > 0.0 && t < 1.0 {
            ts.push(t);
        }
    };
    for i in 0..n {
        let (c, d) = (v[i], v[(i + 1) % n]);
        // Vertices of the polygon on the segment.
        for q in [c, d] {
            if dist_to_segment(q, a, b) <= tol {
                push(dot(sub(q, a), r) / (len * len));
            }
        }
        let s = sub(d, c);
        let den = cross(r, s);
        if den.abs() > 1e-12 * len * dot(s, s).sqrt() {
            let t = cross(sub(c, a), s) / den;
            let u = cross(sub(c, a), r) / den;
            if (0.0..=1.0).contains(&u) {
                push(t);
            }
        }
    }
    ts.sort_by(f64::total_cmp);
    ts.dedup_by(|x, y| (*x - *y).abs() * len <= tol);
    ts
}

/// Overlap of two segments along a common line, as the interval of points, when they are
/// collinear (within `tol`) and share more than `tol` of length.
fn collinear_overlap(a: P, b: P, c: P, d: P, tol: f64) -> Option<(P, P)> {
    let r = sub(b, a);
    let len = dot(r, r).sqrt();
    let off = |q: P| cross(r, sub(q, a)).abs() / len;
    if off(c) > tol || off(d) > tol {
        return None;
    }
    let tc = dot(sub(c, a), r) / len;
    let td = dot(sub(d, a), r) / len;
    let lo = tc.min(td).max(0.0);
    let hi = tc.max(td).min(len);
    if hi - lo > tol {
        Some((lerp(a, b, lo / len), lerp(a, b, hi / len)))
    } else {
        None
    }
}

fn range(
    ctx: &Ctx,
    key: &str,
    x: f64,
    lo: f64,
    hi: f64,
    what: &str,
    fix: &str,
) -> Result<f64, CaseError> {
    if x.is_finite() && x >= lo && x <= hi {
        Ok(x)
    } else {
        Err(ctx.invalid(key, format!("{} {what}", num(x)), fix))
    }
}

pub(crate) fn fractures(
    ctx: &Ctx,
    raw: Vec<RawFracture>,
    geometry: &Geometry,
    physics: Physics,
) -> Result<Vec<Fracture>, CaseError> {
    if raw.is_empty() {
        return Ok(Vec::new());
    }
    let vertices = match geometry {
        Geometry::Polygon { vertices, .. } => vertices.as_slice(),
        Geometry::MeshFile(_) => return curve_fractures(ctx, raw, physics),
    };
    // Length scale: the domain's bounding-box diagonal.
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in vertices {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let tol = REL_TOL * dist(lo, hi);

    let mut out: Vec<Fracture> = Vec::with_capacity(raw.len());
    for (i, f) in raw.into_iter().enumerate() {
        let key = format!("fracture.{i}");
        let pkey = format!("{key}.points");
        unique_name(ctx, i, &f, &out)?;
        let Some(points) = f.points.clone() else {
            return Err(CaseError::Missing {
                location: ctx.at(&key),
                key: pkey,
                fix: "add `points = [[0.2, 0.5], [0.8, 0.5]]` under [[fracture]] (with a [domain] polygon a fracture is a segment or polyline; only with mesh.file may it be a physical curve of the mesh file)".into(),
            });
        };
        check_polyline(ctx, &pkey, &f.name, &points, vertices, tol)?;
        out.push(properties(ctx, &key, f, points, physics)?);
    }

    check_overlaps(ctx, &out, tol)?;
    Ok(out)
}

/// The points of fracture `name` (`pkey`) form a polyline of non-zero segments inside the
/// [domain] polygon `vertices` (end points may lie on its boundary).
fn check_polyline(
    ctx: &Ctx,
    pkey: &str,
    name: &str,
    points: &[P],
    vertices: &[P],
    tol: f64,
) -> Result<(), CaseError> {
    let n = points.len();
    if n < 2 {
        return Err(ctx.invalid(
            pkey,
            format!(
                "has {n} point{}, at least 2 are needed",
                if n == 1 { "" } else { "s" }
            ),
            "give a segment [[x0, y0], [x1, y1]] or a polyline of 2 or more points (m)",
        ));
    }
    for (k, p) in points.iter().enumerate() {
        for (c, x) in p.iter().enumerate() {
            if !x.is_finite() {
                return Err(ctx.invalid(
                    &format!("{pkey}.{k}.{c}"),
                    format!("must be a finite number, got {}", num(*x)),
                    "give finite coordinates in m",
                ));
            }
        }
    }
    for k in 1..n {
        if dist(points[k - 1], points[k]) <= tol {
            return Err(ctx.invalid(
                &format!("{pkey}.{k}"),
                format!(
                    "point {k} {} equals point {} {}, so segment {} has zero length",
                    pt(points[k]),
                    k - 1,
                    pt(points[k - 1]),
                    k - 1
                ),
                "remove the repeated point",
            ));
        }
    }
    // Inside the domain (or on its boundary).
    let places: Vec<Where> = points.iter().map(|&p| locate(p, vertices, tol)).collect();
    if places.iter().all(|w| *w == Where::Outside) {
        return Err(ctx.invalid(
            pkey,
            format!(
                "fracture `{}` lies entirely outside the [domain] polygon",
                one_line(name.to_string())
            ),
            "give points inside the domain or on its boundary (m)",
        ));
    }
    if let Some(k) = places.iter().position(|w| *w == Where::Outside) {
        return Err(ctx.invalid(
            &format!("{pkey}.{k}"),
            format!(
                "point {k} {} of fracture `{}` is outside the [domain] polygon",
                pt(points[k]),
                one_line(name.to_string())
            ),
            "move it inside the domain or onto its boundary",
        ));
    }
    for k in 1..n {
        let (a, b) = (points[k - 1], points[k]);
        let ts = boundary_params(a, b, vertices, tol);
        for w in ts.windows(2) {
            let m = lerp(a, b, 0.5 * (w[0] + w[1]));
            let problem = match locate(m, vertices, tol) {
                Where::Inside => continue,
                Where::Outside => "leaves the [domain] polygon",
                Where::OnBoundary => "runs along the domain boundary",
            };
            return Err(ctx.invalid(
                pkey,
                format!(
                    "segment {} from {} to {} of fracture `{}` {problem} near {}",
                    k - 1,
                    pt(a),
                    pt(b),
                    one_line(name.to_string()),
                    pt(m)
                ),
                "keep every segment inside the domain (end points may lie on the boundary); a boundary part is not a fracture",
            ));
        }
    }
    Ok(())
}

/// No two segments of the fractures `out`, in one polyline or in two, are collinear and overlap.
fn check_overlaps(ctx: &Ctx, out: &[Fracture], tol: f64) -> Result<(), CaseError> {
    // Collinear overlaps, between fractures and within one polyline.
    let segs: Vec<(usize, usize, P, P)> = out
        .iter()
        .enumerate()
        .flat_map(|(i, f)| {
            f.segments()
                .into_iter()
                .enumerate()
                .map(move |(s, [a, b])| (i, s, a, b))
        })
        .collect();
    for (x, &(i, s, a, b)) in segs.iter().enumerate() {
        for &(j, t, c, d) in &segs[x + 1..] {
            if let Some((p, q)) = collinear_overlap(a, b, c, d, tol) {
                let whom = if i == j {
                    format!(
                        "segments {s} and {t} of fracture.{i} (`{}`)",
                        one_line(out[i].name.clone())
                    )
                } else {
                    format!(
                        "fracture.{i} (`{}`, segment {s}) and fracture.{j} (`{}`, segment {t})",
                        one_line(out[i].name.clone()),
                        one_line(out[j].name.clone())
                    )
                };
                return Err(ctx.invalid(
                    &format!("fracture.{j}.points"),
                    format!(
                        "{whom} are collinear and overlap from {} to {}",
                        pt(p),
                        pt(q)
                    ),
                    "merge overlapping fractures into one, or move one; crossing and touching fractures (X, T, shared end points) are fine",
                ));
            }
        }
    }
    Ok(())
}

/// Fracture `i`'s name is non-empty and not one of the fractures before it.
fn unique_name(ctx: &Ctx, i: usize, f: &RawFracture, before: &[Fracture]) -> Result<(), CaseError> {
    super::validate::unique_name(
        ctx,
        "fracture",
        i,
        &f.name,
        before.iter().map(|o| o.name.as_str()),
        "\"f1\"",
    )
}

/// Fractures of a `mesh.file` case: each `[[fracture]]` names a physical curve of the mesh file
/// by its `name` and has no `points`; the curve is matched when the mesh is read
/// ([`crate::mesh::gmsh::fractures_from_curves`]).
fn curve_fractures(
    ctx: &Ctx,
    raw: Vec<RawFracture>,
    physics: Physics,
) -> Result<Vec<Fracture>, CaseError> {
    let mut out: Vec<Fracture> = Vec::with_capacity(raw.len());
    for (i, f) in raw.into_iter().enumerate() {
        let key = format!("fracture.{i}");
        unique_name(ctx, i, &f, &out)?;
        if f.points.is_some() {
            return Err(ctx.invalid(
                &format!("{key}.points"),
                "is given, but with mesh.file a fracture is the physical curve of the mesh file named by the fracture's `name` (the mesh already follows it)",
                "remove `points` and set `name` to the name of the Gmsh physical curve (Physical Curve(\"name\") = {...};), or describe the domain with [domain] instead of mesh.file",
            ));
        }
        out.push(properties(ctx, &key, f, Vec::new(), physics)?);
    }
    Ok(out)
}

/// The properties of fracture `key` (aperture, permeability, stiffnesses, Biot coefficient,
/// storage), checked, with its points (empty for a physical curve of a mesh file).
fn properties(
    ctx: &Ctx,
    key: &str,
    f: RawFracture,
    points: Vec<P>,
    physics: Physics,
) -> Result<Fracture, CaseError> {
    let aperture = f.aperture;
    if !(aperture.is_finite() && aperture > 0.0) {
        return Err(ctx.invalid(
            &format!("{key}.aperture"),
            format!("must be a positive finite number, got {}", num(aperture)),
            "give the initial hydraulic aperture w0 > 0 in m, e.g. 1.0e-4",
        ));
    }
    let kkey = format!("{key}.permeability");
    let permeability = match f.permeability {
        None => FracturePermeability::CubicLaw,
        Some(RawValue::Number(k)) if k.is_finite() && k > 0.0 => FracturePermeability::Given(k),
        Some(RawValue::Number(k)) => {
            return Err(ctx.invalid(
                &kkey,
                format!("must be a positive finite number, got {}", num(k)),
                "give a permeability > 0 in m^2, e.g. 1.0e-8, or \"cubic\" for w^2/12",
            ))
        }
        Some(RawValue::Text(s)) if s == "cubic" => FracturePermeability::CubicLaw,
        Some(RawValue::Text(s)) => {
            return Err(ctx.invalid(
                &kkey,
                format!("the string {:?} is not a permeability", one_line(s)),
                "give a number (m^2) or \"cubic\" (the cubic law w^2/12)",
            ))
        }
    };
    let normal_stiffness = range(
        ctx,
        &format!("{key}.normal_stiffness"),
        f.normal_stiffness.unwrap_or(0.0),
        0.0,
        f64::MAX,
        "is not a finite number >= 0",
        "give a normal stiffness kn >= 0 in Pa/m, e.g. 1.0e10 (0 = no resistance to opening)",
    )?;
    let shear_stiffness = range(
        ctx,
        &format!("{key}.shear_stiffness"),
        f.shear_stiffness.unwrap_or(0.0),
        0.0,
        f64::MAX,
        "is not a finite number >= 0",
        "give a shear stiffness ks >= 0 in Pa/m (0 = free slip, the default)",
    )?;
    let biot_coefficient = range(
        ctx,
        &format!("{key}.biot_coefficient"),
        f.biot_coefficient
            .unwrap_or(DEFAULT_FRACTURE_BIOT_COEFFICIENT),
        0.0,
        1.0,
        "is out of range [0, 1]",
        "give a fracture Biot coefficient b_f in [0, 1], e.g. 1.0 (the default; 0 = pressure does not load the faces)",
    )?;
    let storage = f.storage.unwrap_or(false);
    if storage && !physics.flow {
        return Err(ctx.invalid(
            &format!("{key}.storage"),
            "is true but physics.flow is false, so there is no fracture storage",
            "set `storage = false`, or set `flow = true` under [physics]",
        ));
    }
    let pressure = match f.pressure {
        None => None,
        Some(p) if !p.is_finite() => {
            return Err(ctx.invalid(
                &format!("{key}.pressure"),
                format!("must be a finite number, got {}", num(p)),
                "give the fluid pressure on the fracture faces in Pa, e.g. 1.0e6",
            ))
        }
        Some(_) if physics.flow => {
            return Err(ctx.invalid(
                &format!("{key}.pressure"),
                "is set but physics.flow is true, so the fracture pressure is an unknown",
                "remove `pressure` (prescribe pressures with [[boundary]] or wells), or set `flow = false` under [physics]",
            ))
        }
        Some(_) if !physics.mechanics => {
            return Err(ctx.invalid(
                &format!("{key}.pressure"),
                "is set but physics.mechanics is false, so nothing feels it",
                "remove `pressure`, or set `mechanics = true` under [physics]",
            ))
        }
        Some(p) => Some(p),
    };
    let contact_stiffness = range(
        ctx,
        &format!("{key}.contact_stiffness"),
        f.contact_stiffness.unwrap_or(0.0),
        0.0,
        f64::MAX,
        "is not a finite number >= 0",
        "give a contact penalty stiffness kc >= 0 in Pa/m, e.g. 100 E / h (0 = no contact, the default)",
    )?;
    let volume_change = f.volume_change.unwrap_or(false);
    if volume_change && !(physics.flow && physics.mechanics) {
        return Err(ctx.invalid(
            &format!("{key}.volume_change"),
            "is true but the scene is not coupled (it needs physics.mechanics and physics.flow)",
            "set `volume_change = false`, or set `mechanics = true` and `flow = true` under [physics]",
        ));
    }
    Ok(Fracture {
        pressure,
        contact_stiffness,
        volume_change,
        name: f.name,
        points,
        aperture,
        permeability,
        normal_stiffness,
        shear_stiffness,
        biot_coefficient,
        storage,
    })
}
