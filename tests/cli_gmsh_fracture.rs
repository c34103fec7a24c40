//! Fractures imported from Gmsh: a `[[fracture]]` without `points` names an interior physical
//! curve of a `mesh.file`. The mesh file `cases/meshes/fracture-parallel.msh` is written by
//! [`write_msh41`] below from fracporo's own mesh of `cases/fracture-parallel-flow.toml` (no gmsh
//! binary is needed): regenerate it with
//! `FRACPORO_WRITE_MSH=1 cargo test --release --test cli_gmsh_fracture committed_mesh`.

mod common;
use common::*;
use fracporo::mesh::Mesh;
use std::fmt::Write as _;
use std::path::Path;

/// A Gmsh MSH 4.1 (ASCII) file of `mesh`: one physical curve per boundary part (tags 1..) and one
/// per fracture (the edges of `mesh.constraint_edges` with fracture id k get the name
/// `fracture_names[k]`), each its own curve entity, all triangles on surface 1 ("domain").
fn write_msh41(mesh: &Mesh, fracture_names: &[&str]) -> String {
    let np = mesh.part_names.len();
    let names: Vec<&str> = mesh
        .part_names
        .iter()
        .map(String::as_str)
        .chain(fracture_names.iter().copied())
        .collect();
    // Line elements of each curve (curve tag = physical tag = index + 1).
    let mut lines: Vec<Vec<[u32; 2]>> = vec![Vec::new(); names.len()];
    for e in &mesh.boundary_edges {
        lines[e.part as usize].push(e.nodes);
    }
    for &(nodes, k) in &mesh.constraint_edges {
        lines[np + k as usize].push(nodes);
    }
    let bbox = |edges: &[[u32; 2]]| {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for &v in edges.iter().flatten() {
            let p = mesh.points[v as usize];
            for d in 0..2 {
                lo[d] = lo[d].min(p[d]);
                hi[d] = hi[d].max(p[d]);
            }
        }
        (lo, hi)
    };
    let mut s = String::from("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$PhysicalNames\n");
    writeln!(s, "{}", names.len() + 1).unwrap();
    for (i, n) in names.iter().enumerate() {
        writeln!(s, "1 {} \"{n}\"", i + 1).unwrap();
    }
    writeln!(s, "2 {} \"domain\"\n$EndPhysicalNames", names.len() + 1).unwrap();
    writeln!(s, "$Entities\n0 {} 1 0", names.len()).unwrap();
    for (i, l) in lines.iter().enumerate() {
        let (lo, hi) = bbox(l);
        writeln!(
            s,
            "{} {} {} 0 {} {} 0 1 {} 0",
            i + 1,
            lo[0],
            lo[1],
            hi[0],
            hi[1],
            i + 1
        )
        .unwrap();
    }
    let all: Vec<[u32; 2]> = lines.iter().flatten().copied().collect();
    let (lo, hi) = bbox(&all);
    write!(
        s,
        "1 {} {} 0 {} {} 0 1 {} {}",
        lo[0],
        lo[1],
        hi[0],
        hi[1],
        names.len() + 1,
        names.len()
    )
    .unwrap();
    for i in 0..names.len() {
        write!(s, " {}", i + 1).unwrap();
    }
    s.push_str("\n$EndEntities\n");
    let nn = mesh.points.len();
    writeln!(s, "$Nodes\n1 {nn} 1 {nn}\n2 1 0 {nn}").unwrap();
    for i in 0..nn {
        writeln!(s, "{}", i + 1).unwrap();
    }
    for p in &mesh.points {
        writeln!(s, "{} {} 0", p[0], p[1]).unwrap();
    }
    s.push_str("$EndNodes\n");
    let ne = all.len() + mesh.triangles.len();
    writeln!(s, "$Elements\n{} {ne} 1 {ne}", names.len() + 1).unwrap();
    let mut tag = 0;
    for (i, l) in lines.iter().enumerate() {
        writeln!(s, "1 {} 1 {}", i + 1, l.len()).unwrap();
        for e in l {
            tag += 1;
            writeln!(s, "{tag} {} {}", e[0] + 1, e[1] + 1).unwrap();
        }
    }
    writeln!(s, "2 1 2 {}", mesh.triangles.len()).unwrap();
    for t in &mesh.triangles {
        tag += 1;
        writeln!(s, "{tag} {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1).unwrap();
    }
    s.push_str("$EndElements\n");
    s
}

/// The MSH text of fracporo's mesh of `cases/fracture-parallel-flow.toml`, fracture curve "f".
fn parallel_flow_msh() -> String {
    let case = fracporo::case::load(&repo().join("cases/fracture-parallel-flow.toml"), &[])
        .expect("case loads");
    let mesh = fracporo::mesh::build_mesh(&case).expect("mesh");
    write_msh41(&mesh, &["f"])
}

const MSH: &str = "cases/meshes/fracture-parallel.msh";

#[test]
fn committed_mesh_is_the_generators_output() {
    let text = parallel_flow_msh();
    let path = repo().join(MSH);
    if std::env::var_os("FRACPORO_WRITE_MSH").is_some() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, &text).unwrap();
    }
    let committed = std::fs::read_to_string(&path).expect("committed mesh file");
    assert!(
        committed == text,
        "{MSH} differs from write_msh41's output; regenerate it (see the header of this file)"
    );
    // It reads back with the fracture as an interior physical curve.
    let m = fracporo::mesh::gmsh::read_msh(&path).unwrap();
    let f = m.part_id("f").expect("curve f");
    let n = m.interior_lines.iter().filter(|l| l.1 == f).count();
    assert!(n > 10, "{n} fracture edges");
    assert!(m.boundary_edges.iter().all(|e| e.part != f));
}

/// `cases/fracture-parallel-gmsh.toml` (the Gmsh twin of `fracture-parallel-flow`) gives the exact
/// total flux on 1 and 2 ranks, with as many fracture cells as the polygon case.
#[test]
fn gmsh_fractures_give_the_exact_parallel_flux_on_1_and_2_ranks() {
    let poly = run_ok(
        1,
        &repo().join("cases/fracture-parallel-flow.toml"),
        &out_dir("gmshfrac_poly"),
        &[],
    );
    for ranks in [1, 2] {
        let s = run_ok(
            ranks,
            &repo().join("cases/fracture-parallel-gmsh.toml"),
            &out_dir(&format!("gmshfrac_{ranks}")),
            &[],
        );
        let e = num(&s, &["errors", "flux_rel"]);
        println!(
            "Gmsh fracture, {ranks} rank(s): flux_rel {e:.3e}, dofs {}",
            s["dofs"]
        );
        assert!(e <= 1e-10, "flux_rel {e:e}");
        assert_eq!(s["dofs"], poly["dofs"]);
        assert!(num(&s, &["dofs", "pf"]) > 10.0);
    }
}

fn write_case(name: &str, text: &str) -> std::path::PathBuf {
    let dir = out_dir(&format!("case_{name}"));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

fn gmsh_case_text() -> String {
    std::fs::read_to_string(repo().join("cases/fracture-parallel-gmsh.toml"))
        .unwrap()
        .replace(
            "file = \"meshes/fracture-parallel.msh\"",
            &format!("file = {:?}", repo().join(MSH).display().to_string()),
        )
}

fn input_error(case: &Path, tag: &str) -> String {
    let o = run(1, case, &out_dir(tag), &[]);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    err
}

#[test]
fn unnamed_interior_curve_and_missing_curve_are_clear_errors() {
    let text = gmsh_case_text();
    // The fracture renamed: curve `f` is named by no [[fracture]].
    let renamed = text.replace("name = \"f\"", "name = \"g\"");
    assert_ne!(renamed, text);
    let err = input_error(&write_case("gmshfrac_renamed", &renamed), "gmshfrac_e1");
    assert!(
        err.contains("`f`") && err.contains("no [[fracture]] names it") && err.contains(".msh"),
        "{err}"
    );
    // A second fracture naming a curve the file lacks.
    let missing = text.replacen(
        "[[boundary]]",
        "[[fracture]]\nname = \"nope\"\naperture = 1.0e-4\n\n[[boundary]]",
        1,
    );
    let err = input_error(&write_case("gmshfrac_missing", &missing), "gmshfrac_e2");
    assert!(
        err.contains("fracture.1 (`nope`)") && err.contains("not a physical curve"),
        "{err}"
    );
    // A boundary curve is not a fracture.
    let boundary = text.replacen(
        "[[boundary]]",
        "[[fracture]]\nname = \"top\"\naperture = 1.0e-4\n\n[[boundary]]",
        1,
    );
    let err = input_error(&write_case("gmshfrac_top", &boundary), "gmshfrac_e3");
    assert!(
        err.contains("fracture.1 (`top`)") && err.contains("no interior edges"),
        "{err}"
    );
    // Points with mesh.file.
    let points = text.replace(
        "name = \"f\"",
        "name = \"f\"\npoints = [[0.0, 0.5], [2.0, 0.5]]",
    );
    let err = input_error(&write_case("gmshfrac_points", &points), "gmshfrac_e4");
    assert!(
        err.contains("fracture.0.points") && err.contains("physical curve"),
        "{err}"
    );
}
