//! The geometry: a `[domain]` polygon with its boundary parts, or a mesh file.

use std::collections::BTreeMap;
use std::path::Path;

use super::super::raw::{RawDomain, RawMesh};
use super::super::{CaseError, Ctx, Geometry, IMPLICIT_PART};
use super::check::{pt, vec2};
use super::segments::{crossing, folds_back, segments_touch};

/// Where the geometry comes from: exactly one of `[domain]` and `mesh.file` (a path relative to the
/// case file `origin`).
pub(super) fn geometry(
    ctx: &Ctx,
    domain: Option<RawDomain>,
    mesh: &RawMesh,
    origin: &Path,
) -> Result<Geometry, CaseError> {
    let geometry = match (domain, &mesh.file) {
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
    Ok(geometry)
}

/// The `[domain]` polygon and its boundary parts.
fn polygon(ctx: &Ctx, domain: RawDomain) -> Result<Geometry, CaseError> {
    simple_polygon(ctx, &domain.vertices)?;
    let v = domain.vertices;
    let n = v.len();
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

/// The `[domain]` polygon: at least 3 finite vertices, no zero-length edge, no self-intersection.
fn simple_polygon(ctx: &Ctx, v: &[[f64; 2]]) -> Result<(), CaseError> {
    let key = "domain.vertices";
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
    Ok(())
}
