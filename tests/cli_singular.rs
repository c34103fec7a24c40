//! Singular scenes are refused before the solve (exit 2, one line naming the piece and what would
//! hold it), and their held counterparts run: pieces of a Gmsh mesh without a displacement
//! condition, a piece hinged at one node, pieces that slide along a straight crack with a normal
//! spring only or float free without springs, and a floating pressure level.

mod common;
use common::*;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Squares `(x0, y0)` of side 1, `n` x `n` cells of two triangles each, merged where their nodes
/// coincide; each square's boundary is two physical curves, `{name}_bottom` (y = y0) and
/// `{name}_sides` (the other three sides). Returns the MSH 4.1 text.
fn squares_msh(squares: &[([f64; 2], &str)], n: usize) -> String {
    let mut points: Vec<[f64; 2]> = Vec::new();
    let mut index: HashMap<(i64, i64), usize> = HashMap::new();
    let mut node = |x: f64, y: f64| -> usize {
        let key = ((x * 1e6).round() as i64, (y * 1e6).round() as i64);
        *index.entry(key).or_insert_with(|| {
            points.push([x, y]);
            points.len() - 1
        })
    };
    let mut triangles = Vec::new();
    let mut curves: Vec<(String, Vec<[usize; 2]>)> = Vec::new();
    let h = 1.0 / n as f64;
    for &([x0, y0], name) in squares {
        let mut id = vec![vec![0; n + 1]; n + 1];
        for (i, row) in id.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = node(x0 + i as f64 * h, y0 + j as f64 * h);
            }
        }
        for i in 0..n {
            for j in 0..n {
                let (a, b, c, d) = (id[i][j], id[i + 1][j], id[i + 1][j + 1], id[i][j + 1]);
                triangles.push([a, b, c]);
                triangles.push([a, c, d]);
            }
        }
        let bottom = (0..n).map(|i| [id[i][0], id[i + 1][0]]).collect();
        let mut sides: Vec<[usize; 2]> = (0..n).map(|j| [id[n][j], id[n][j + 1]]).collect();
        sides.extend((0..n).map(|i| [id[i + 1][n], id[i][n]]));
        sides.extend((0..n).map(|j| [id[0][j + 1], id[0][j]]));
        curves.push((format!("{name}_bottom"), bottom));
        curves.push((format!("{name}_sides"), sides));
    }
    let nc = curves.len();
    let mut s = String::from("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$PhysicalNames\n");
    writeln!(s, "{}", nc + 1).unwrap();
    for (i, (name, _)) in curves.iter().enumerate() {
        writeln!(s, "1 {} \"{name}\"", i + 1).unwrap();
    }
    writeln!(s, "2 {} \"domain\"\n$EndPhysicalNames", nc + 1).unwrap();
    writeln!(s, "$Entities\n0 {nc} 1 0").unwrap();
    for i in 0..nc {
        writeln!(s, "{} 0 0 0 3 1 0 1 {} 0", i + 1, i + 1).unwrap();
    }
    write!(s, "1 0 0 0 3 1 0 1 {} {nc}", nc + 1).unwrap();
    for i in 0..nc {
        write!(s, " {}", i + 1).unwrap();
    }
    s.push_str("\n$EndEntities\n");
    let nn = points.len();
    writeln!(s, "$Nodes\n1 {nn} 1 {nn}\n2 1 0 {nn}").unwrap();
    for i in 0..nn {
        writeln!(s, "{}", i + 1).unwrap();
    }
    for p in &points {
        writeln!(s, "{} {} 0", p[0], p[1]).unwrap();
    }
    s.push_str("$EndNodes\n");
    let ne = curves.iter().map(|c| c.1.len()).sum::<usize>() + triangles.len();
    writeln!(s, "$Elements\n{} {ne} 1 {ne}", nc + 1).unwrap();
    let mut tag = 0;
    for (i, (_, edges)) in curves.iter().enumerate() {
        writeln!(s, "1 {} 1 {}", i + 1, edges.len()).unwrap();
        for e in edges {
            tag += 1;
            writeln!(s, "{tag} {} {}", e[0] + 1, e[1] + 1).unwrap();
        }
    }
    writeln!(s, "2 1 2 {}", triangles.len()).unwrap();
    for t in &triangles {
        tag += 1;
        writeln!(s, "{tag} {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1).unwrap();
    }
    s.push_str("$EndElements\n");
    s
}

/// Writes `text` as `NAME.toml` (and `msh`, if any, as `NAME.msh` next to it, which the case
/// names as `mesh.file`).
fn write_case(name: &str, text: &str, msh: Option<&str>) -> PathBuf {
    let dir = out_dir(&format!("singular_{name}"));
    std::fs::create_dir_all(&dir).unwrap();
    if let Some(m) = msh {
        std::fs::write(dir.join(format!("{name}.msh")), m).unwrap();
    }
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text.replace("MESH", &format!("{name}.msh"))).unwrap();
    p
}

const ELASTIC: &str = "[physics]\nmechanics = true\nflow = false\n\n[mesh]\nfile = \"MESH\"\n\n[material]\nyoung_modulus = 1.0e9\npoisson_ratio = 0.25\n";

/// Refused with exit 2 and one line holding `needles`, with the default recipe and with the
/// direct solve (which would otherwise return an arbitrary rigid motion).
fn assert_refused(case: &Path, needles: &[&str]) {
    let tag = case.file_stem().unwrap().to_string_lossy().into_owned();
    let o = run(1, case, &out_dir(&format!("{tag}_out")), &[]);
    println!("{}", String::from_utf8_lossy(&o.stderr));
    assert_one_line_error(&o, 2, needles);
    let direct = ["-options_file", "petsc-options/mechanics-direct.opts"];
    let o = run(1, case, &out_dir(&format!("{tag}_out_direct")), &direct);
    assert_one_line_error(&o, 2, needles);
}

/// Issue 26's first scene: two disconnected pieces, the second without a displacement condition
/// (BoomerAMG failed with DIVERGED_INDEFINITE_PC; MUMPS returned 7e13 m).
#[test]
fn a_disconnected_piece_without_displacement_condition() {
    let msh = squares_msh(&[([0.0, 0.0], "a"), ([2.0, 0.0], "b")], 8);
    let load = "\n[[boundary]]\npart = \"a_bottom\"\nux = 0.0\nuy = 0.0\n\n[[boundary]]\npart = \"b_sides\"\ntraction = [0.0, -1.0e5]\n";
    let case = write_case("two_pieces", &format!("{ELASTIC}{load}"), Some(&msh));
    assert_refused(
        &case,
        &[
            "piece 2 of 2",
            "128 cells",
            "translation in x, translation in y and rotation",
            "`b_bottom` or `b_sides`",
        ],
    );
    let held = format!("{ELASTIC}{load}\n[[boundary]]\npart = \"b_bottom\"\nux = 0.0\nuy = 0.0\n");
    let case = write_case("two_pieces_held", &held, Some(&msh));
    let s = run_ok(1, &case, &out_dir("two_pieces_held_out"), &[]);
    let u = num(&s, &["qoi", "displacement_y_max_abs"]);
    assert!(u > 0.0 && u < 1e-2, "max |uy| {u}");
}

/// A square joined to another at one corner node only turns about that node.
#[test]
fn a_piece_hinged_at_one_node() {
    let msh = squares_msh(&[([0.0, 0.0], "a"), ([1.0, 1.0], "b")], 6);
    let load = "\n[[boundary]]\npart = \"a_bottom\"\nux = 0.0\nuy = 0.0\n\n[[boundary]]\npart = \"b_sides\"\ntraction = [1.0e5, 0.0]\n";
    let case = write_case("hinge", &format!("{ELASTIC}{load}"), Some(&msh));
    assert_refused(&case, &["piece 2 of 2", "rotation about (1.0000, 1.0000)"]);
    let held = format!("{ELASTIC}{load}\n[[boundary]]\npart = \"b_bottom\"\nuy = 0.0\n");
    let case = write_case("hinge_held", &held, Some(&msh));
    run_ok(1, &case, &out_dir("hinge_held_out"), &[]);
}

/// A unit square cut at y = 0.5 by the straight fracture `f1` with springs `kn`, `ks`; fixed
/// bottom, sheared and compressed top; `extra` boundary lines.
fn crack_case(name: &str, kn: &str, ks: &str, extra: &str) -> PathBuf {
    let text = format!(
        "[domain]\nvertices = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]\n[domain.parts]\nbottom = [0]\nright = [1]\ntop = [2]\nleft = [3]\n\n[mesh]\nsize = 0.1\n\n[material]\nyoung_modulus = 1.0e9\npoisson_ratio = 0.25\n\n[[fracture]]\nname = \"f1\"\npoints = [[0.0, 0.5], [1.0, 0.5]]\naperture = 1.0e-4\nnormal_stiffness = {kn}\nshear_stiffness = {ks}\n\n[[boundary]]\npart = \"bottom\"\nux = 0.0\nuy = 0.0\n\n[[boundary]]\npart = \"top\"\ntraction = [1.0e5, -1.0e6]\n{extra}"
    );
    write_case(name, &text, None)
}

/// Issue 26's second scene: a normal spring only on a straight crack through the body lets the
/// upper half slide (MUMPS returned an arbitrary ux with status ok).
#[test]
fn sliding_along_a_straight_crack() {
    let case = crack_case("slide", "1.0e10", "0.0", "");
    assert_refused(
        &case,
        &[
            "piece 2 of 2",
            "(translation in x)",
            "give shear_stiffness > 0 to fracture `f1`",
            "`left`, `right` or `top`",
        ],
    );
    // Without springs it floats; both springs are needed on a straight crack.
    let case = crack_case("float", "0.0", "0.0", "");
    assert_refused(
        &case,
        &[
            "piece 2 of 2",
            "translation in x, translation in y and rotation",
            "normal_stiffness > 0 and shear_stiffness > 0 to fracture `f1`",
        ],
    );
    // A shear spring alone lets it open and turn about a point of the crack.
    let case = crack_case("open", "0.0", "1.0e9", "");
    assert_refused(
        &case,
        &[
            "translation in y and rotation about",
            "give normal_stiffness > 0 to fracture `f1`",
        ],
    );
    // Held: both springs, or the normal spring and rollers on the sides.
    let case = crack_case("slide_held", "1.0e10", "1.0e9", "");
    let s = run_ok(1, &case, &out_dir("slide_held_out"), &[]);
    assert!(num(&s, &["qoi", "displacement_x_max_abs"]) < 1e-2);
    let rollers =
        "\n[[boundary]]\npart = \"left\"\nux = 0.0\n\n[[boundary]]\npart = \"right\"\nux = 0.0\n";
    let case = crack_case("slide_rollers", "1.0e10", "0.0", rollers);
    run_ok(1, &case, &out_dir("slide_rollers_out"), &[]);
    run_ok(2, &case, &out_dir("slide_rollers_out2"), &[]);
}

/// Flow without storage on two disconnected pieces: the pressure level of the piece without a
/// pressure condition is free.
#[test]
fn a_floating_pressure_level() {
    let msh = squares_msh(&[([0.0, 0.0], "a"), ([2.0, 0.0], "b")], 8);
    let text = "[physics]\nmechanics = false\nflow = true\n\n[mesh]\nfile = \"MESH\"\n\n[material]\nporosity = 0.2\npermeability = 1.0e-12\n\n[fluid]\nviscosity = 1.0e-3\ncompressibility = 0.0\n\n[[boundary]]\npart = \"a_bottom\"\npressure = 1.0e6\n\n[[boundary]]\npart = \"b_sides\"\nflux = 1.0e-6\n\n[time]\nend = 1.0\nsteps = 1\n";
    let case = write_case("floating", text, Some(&msh));
    let o = run(1, &case, &out_dir("floating_out"), &[]);
    println!("{}", String::from_utf8_lossy(&o.stderr));
    assert_one_line_error(
        &o,
        2,
        &[
            "the flow problem is singular",
            "piece 2 of 2",
            "128 cells",
            "`b_bottom` or `b_sides`",
        ],
    );
    let held = format!("{text}\n[[boundary]]\npart = \"b_bottom\"\npressure = 0.0\n");
    let case = write_case("floating_held", &held, Some(&msh));
    run_ok(1, &case, &out_dir("floating_held_out"), &[]);
    // Storage holds it too.
    let case = write_case("floating_storage", text, Some(&msh));
    run_ok(
        1,
        &case,
        &out_dir("floating_storage_out"),
        &["--set", "fluid.compressibility=1.0e-9"],
    );
}
