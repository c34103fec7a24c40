//! `[[fracture]]`: parsing, every validation error, overrides, round trip.

mod case_common;
use fracporo::case::{self, Case, FracturePermeability};

const FILE: &str = "cases/frac.toml";

const BASE: &str = r#"
[physics]
mechanics = true
flow = true
[domain]
vertices = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
[domain.parts]
bottom = [0]
top = [2]
[mesh]
size = 0.1
[material]
young_modulus = 1.0e9
poisson_ratio = 0.25
porosity = 0.2
permeability = 1.0e-14
[fluid]
viscosity = 1.0e-3
compressibility = 4.4e-10
[[boundary]]
part = "bottom"
ux = 0.0
uy = 0.0
pressure = 0.0
"#;

fn with(fractures: &str) -> String {
    format!("{BASE}\n{fractures}")
}

fn ok(text: &str, overrides: &[&str]) -> Case {
    let ov: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    case::from_str(text, FILE, &ov).unwrap_or_else(|e| panic!("{e}"))
}

/// Expect an error about `key`: one line, naming the file and the key.
fn err(text: &str, overrides: &[&str], key: &str) -> String {
    case_common::expect_key_error(text, FILE, overrides, key)
}

const SEGMENT: &str = r#"
[[fracture]]
name = "f1"
points = [[0.2, 0.5], [0.8, 0.5]]
aperture = 1.0e-4
permeability = 1.0e-8
"#;

#[test]
fn no_fractures_by_default() {
    assert!(ok(BASE, &[]).fractures.is_empty());
}

#[test]
fn segment_with_defaults() {
    let c = ok(&with(SEGMENT), &[]);
    assert_eq!(c.fractures.len(), 1);
    let f = &c.fractures[0];
    assert_eq!(f.name, "f1");
    assert_eq!(f.points, vec![[0.2, 0.5], [0.8, 0.5]]);
    assert_eq!(f.aperture, 1.0e-4);
    assert_eq!(f.permeability, FracturePermeability::Given(1.0e-8));
    assert_eq!(f.permeability.value(3.0), 1.0e-8);
    assert_eq!(f.normal_stiffness, 0.0);
    assert_eq!(f.shear_stiffness, 0.0);
    assert_eq!(f.biot_coefficient, 1.0);
    assert!(!f.storage);
    assert_eq!(f.segments(), vec![[[0.2, 0.5], [0.8, 0.5]]]);
    assert!((f.length() - 0.6).abs() < 1e-15);
}

#[test]
fn polyline_cubic_and_every_key() {
    let c = ok(
        &with(
            r#"
[[fracture]]
name = "zig"
points = [[0.1, 0.1], [0.5, 0.4], [0.9, 0.2]]
aperture = 2.0e-4
permeability = "cubic"
normal_stiffness = 1.0e10
shear_stiffness = 5.0e9
biot_coefficient = 0.5
storage = true
"#,
        ),
        &[],
    );
    let f = &c.fractures[0];
    assert_eq!(f.permeability, FracturePermeability::CubicLaw);
    assert!((f.permeability.value(f.aperture) - 4.0e-8 / 12.0).abs() < 1e-22);
    assert_eq!(f.normal_stiffness, 1.0e10);
    assert_eq!(f.shear_stiffness, 5.0e9);
    assert_eq!(f.biot_coefficient, 0.5);
    assert!(f.storage);
    assert_eq!(
        f.segments(),
        vec![[[0.1, 0.1], [0.5, 0.4]], [[0.5, 0.4], [0.9, 0.2]]]
    );
}

#[test]
fn permeability_defaults_to_cubic_law() {
    let c = ok(
        &with("[[fracture]]\nname = \"f\"\npoints = [[0.2, 0.5], [0.8, 0.5]]\naperture = 1e-3\n"),
        &[],
    );
    assert_eq!(c.fractures[0].permeability, FracturePermeability::CubicLaw);
}

#[test]
fn crossing_touching_and_boundary_fractures_are_allowed() {
    // X crossing, T junction, shared end point, end points on the boundary, a closed polyline
    // corner and a fracture across the whole domain.
    let c = ok(
        &with(
            r#"
[[fracture]]
name = "h"
points = [[0.0, 0.5], [1.0, 0.5]]
aperture = 1e-4
[[fracture]]
name = "v"
points = [[0.5, 0.2], [0.5, 0.8]]
aperture = 1e-4
[[fracture]]
name = "t"
points = [[0.7, 0.5], [0.7, 0.9]]
aperture = 1e-4
[[fracture]]
name = "tail"
points = [[0.7, 0.9], [0.9, 0.95], [0.8, 0.7]]
aperture = 1e-4
[[fracture]]
name = "collinear-touching"
points = [[0.5, 0.1], [0.5, 0.2]]
aperture = 1e-4
"#,
        ),
        &[],
    );
    assert_eq!(c.fractures.len(), 5);
}

#[test]
fn works_with_mechanics_only() {
    let text = with(SEGMENT)
        .replace("flow = true", "flow = false")
        .replace("pressure = 0.0\n", "");
    let c = ok(&text, &[]);
    assert_eq!(c.fractures.len(), 1);
}

#[test]
fn missing_and_wrong_type() {
    let msg = err(
        &with("[[fracture]]\npoints = [[0.2, 0.5], [0.8, 0.5]]\naperture = 1e-4\n"),
        &[],
        "fracture.0.name",
    );
    assert!(msg.contains("missing required key"), "{msg}");
    err(
        &with("[[fracture]]\nname = \"f\"\naperture = 1e-4\n"),
        &[],
        "fracture.0.points",
    );
    err(
        &with("[[fracture]]\nname = \"f\"\npoints = [[0.2, 0.5], [0.8, 0.5]]\n"),
        &[],
        "fracture.0.aperture",
    );
    err(
        &with(SEGMENT),
        &["fracture.0.points.1=[0.8]"],
        "fracture.0.points.1",
    );
    err(
        &with(SEGMENT),
        &["fracture.0.storage=1"],
        "fracture.0.storage",
    );
    let msg = err(
        &with(SEGMENT),
        &["fracture.0.apperture=1"],
        "fracture.0.apperture",
    );
    assert!(msg.contains("did you mean `fracture.0.aperture`?"), "{msg}");
}

#[test]
fn names() {
    err(&with(SEGMENT), &["fracture.0.name= "], "fracture.0.name");
    let two = format!("{SEGMENT}{}", SEGMENT.replace("0.5]", "0.6]"));
    let msg = err(&with(&two), &[], "fracture.1.name");
    assert!(msg.contains("fracture.0"), "{msg}");
}

#[test]
fn too_few_points() {
    let msg = err(
        &with(SEGMENT),
        &["fracture.0.points=[[0.2, 0.5]]"],
        "fracture.0.points",
    );
    assert!(msg.contains("at least 2"), "{msg}");
    err(
        &with(SEGMENT),
        &["fracture.0.points=[]"],
        "fracture.0.points",
    );
}

#[test]
fn zero_length_segment_names_the_point() {
    let msg = err(
        &with(SEGMENT),
        &["fracture.0.points=[[0.2, 0.5], [0.5, 0.5], [0.5, 0.5]]"],
        "fracture.0.points.2",
    );
    assert!(msg.contains("zero length"), "{msg}");
}

#[test]
fn non_finite_coordinates() {
    let msg = err(
        &with(SEGMENT),
        &["fracture.0.points.1.1=nan"],
        "fracture.0.points.1.1",
    );
    assert!(msg.contains("finite"), "{msg}");
    err(
        &with(SEGMENT),
        &["fracture.0.points.0.0=inf"],
        "fracture.0.points.0.0",
    );
}

#[test]
fn points_outside_the_domain() {
    let msg = err(
        &with(SEGMENT),
        &["fracture.0.points.1=[1.5, 0.5]"],
        "fracture.0.points.1",
    );
    assert!(msg.contains("outside"), "{msg}");
    let msg = err(
        &with(SEGMENT),
        &["fracture.0.points=[[2.0, 2.0], [3.0, 2.0]]"],
        "fracture.0.points",
    );
    assert!(msg.contains("`f1` lies entirely outside"), "{msg}");
}

#[test]
fn segment_leaving_a_non_convex_domain() {
    // An L-shaped domain: the segment's ends are inside, its middle is in the notch.
    let text = with(SEGMENT)
        .replace(
            "vertices = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]",
            "vertices = [[0.0, 0.0], [1.0, 0.0], [1.0, 0.5], [0.5, 0.5], [0.5, 1.0], [0.0, 1.0]]",
        )
        .replace("top = [2]", "top = [4]");
    let msg = err(
        &text,
        &["fracture.0.points=[[0.9, 0.3], [0.3, 0.9]]"],
        "fracture.0.points",
    );
    assert!(msg.contains("leaves the [domain] polygon"), "{msg}");
    // Through the reflex corner, staying inside, is fine.
    ok(
        &text,
        &["fracture.0.points=[[0.9, 0.1], [0.5, 0.5], [0.1, 0.9]]"],
    );
}

#[test]
fn segment_along_the_boundary() {
    let msg = err(
        &with(SEGMENT),
        &["fracture.0.points=[[0.2, 0.0], [0.8, 0.0]]"],
        "fracture.0.points",
    );
    assert!(msg.contains("runs along the domain boundary"), "{msg}");
}

#[test]
fn overlapping_collinear_fractures_name_both() {
    let text = with(&format!(
        "{SEGMENT}{}{}",
        SEGMENT
            .replace("\"f1\"", "\"f2\"")
            .replace("[[0.2, 0.5], [0.8, 0.5]]", "[[0.5, 0.2], [0.5, 0.8]]"),
        SEGMENT
            .replace("\"f1\"", "\"f3\"")
            .replace("[[0.2, 0.5], [0.8, 0.5]]", "[[0.9, 0.5], [0.6, 0.5]]"),
    ));
    let msg = err(&text, &[], "fracture.2.points");
    assert!(msg.contains("fracture.0"), "{msg}");
    assert!(msg.contains("fracture.2"), "{msg}");
    assert!(
        msg.contains("overlap from (0.6, 0.5) to (0.8, 0.5)"),
        "{msg}"
    );
}

#[test]
fn polyline_folding_back_onto_itself() {
    let msg = err(
        &with(SEGMENT),
        &["fracture.0.points=[[0.2, 0.5], [0.8, 0.5], [0.4, 0.5]]"],
        "fracture.0.points",
    );
    assert!(msg.contains("segments 0 and 1 of fracture.0"), "{msg}");
}

#[test]
fn property_ranges() {
    let t = with(SEGMENT);
    for (ov, key) in [
        ("fracture.0.aperture=0", "fracture.0.aperture"),
        ("fracture.0.aperture=-1e-4", "fracture.0.aperture"),
        ("fracture.0.permeability=0", "fracture.0.permeability"),
        ("fracture.0.permeability=-1e-8", "fracture.0.permeability"),
        (
            "fracture.0.permeability=quadratic",
            "fracture.0.permeability",
        ),
        (
            "fracture.0.normal_stiffness=-1",
            "fracture.0.normal_stiffness",
        ),
        (
            "fracture.0.normal_stiffness=inf",
            "fracture.0.normal_stiffness",
        ),
        (
            "fracture.0.shear_stiffness=-1",
            "fracture.0.shear_stiffness",
        ),
        (
            "fracture.0.biot_coefficient=1.5",
            "fracture.0.biot_coefficient",
        ),
        (
            "fracture.0.biot_coefficient=-0.1",
            "fracture.0.biot_coefficient",
        ),
    ] {
        err(&t, &[ov], key);
    }
    // Both ends of the ranges are allowed.
    ok(
        &t,
        &[
            "fracture.0.normal_stiffness=0",
            "fracture.0.biot_coefficient=0",
        ],
    );
    ok(&t, &["fracture.0.biot_coefficient=1"]);
}

#[test]
fn storage_needs_flow() {
    let text = with(SEGMENT)
        .replace("flow = true", "flow = false")
        .replace("pressure = 0.0\n", "");
    err(&text, &["fracture.0.storage=true"], "fracture.0.storage");
}

/// With mesh.file a fracture names a physical curve of the file: no `points` (they are an error),
/// the properties as usual; the curve itself is matched when the mesh is read.
#[test]
fn with_a_mesh_file_a_fracture_names_a_curve() {
    let base = BASE.replace(
        "[domain]\nvertices = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]\n[domain.parts]\nbottom = [0]\ntop = [2]\n[mesh]\nsize = 0.1\n",
        "[mesh]\nfile = \"block.msh\"\n",
    );
    assert_ne!(base, BASE);
    let msg = err(&format!("{base}\n{SEGMENT}"), &[], "fracture.0.points");
    assert!(msg.contains("physical curve"), "{msg}");
    let curve = "[[fracture]]\nname = \"f1\"\naperture = 1.0e-4\npermeability = 1.0e-8\n";
    let c = ok(&format!("{base}\n{curve}"), &[]);
    assert_eq!(c.fractures.len(), 1);
    assert!(c.fractures[0].points.is_empty());
    assert_eq!(c.fractures[0].aperture, 1.0e-4);
    // Written back without points, it loads to the same case.
    let again = ok(&c.to_toml_string(), &[]);
    assert_eq!(again.fractures, c.fractures);
    // Names stay unique, properties are checked.
    err(&format!("{base}\n{curve}\n{curve}"), &[], "fracture.1.name");
    err(
        &format!("{base}\n{curve}"),
        &["fracture.0.aperture=-1"],
        "fracture.0.aperture",
    );
    // With a [domain], points stay required.
    let msg = err(&with(curve), &[], "fracture.0.points");
    assert!(msg.contains("missing required key"), "{msg}");
}

#[test]
fn overrides_set_and_append() {
    let c = ok(&with(SEGMENT), &["fracture.0.aperture=2e-4"]);
    assert_eq!(c.fractures[0].aperture, 2e-4);
    let c = ok(&with(SEGMENT), &["fracture.0.permeability=cubic"]);
    assert_eq!(c.fractures[0].permeability, FracturePermeability::CubicLaw);
    // Append a second fracture from the command line.
    let c = ok(
        &with(SEGMENT),
        &[
            "fracture.1.name=f2",
            "fracture.1.points=[[0.5, 0.1], [0.5, 0.9]]",
            "fracture.1.aperture=1e-5",
        ],
    );
    assert_eq!(c.fractures[1].name, "f2");
    // A fracture created from nothing.
    let c = ok(
        BASE,
        &[
            "fracture.0.name=g",
            "fracture.0.points=[[0.1, 0.1], [0.9, 0.9]]",
            "fracture.0.aperture=1e-4",
        ],
    );
    assert_eq!(c.fractures.len(), 1);
    // The override is named in the error.
    let msg = err(
        &with(SEGMENT),
        &["fracture.0.aperture=-1"],
        "fracture.0.aperture",
    );
    assert!(
        msg.contains("(from --set `fracture.0.aperture=-1`)"),
        "{msg}"
    );
}

#[test]
fn round_trip() {
    let text = with(&format!(
        "{SEGMENT}{}",
        r#"
[[fracture]]
name = "zig"
points = [[0.1, 0.1], [0.5, 0.4], [0.9, 0.2]]
aperture = 2.0e-4
permeability = "cubic"
normal_stiffness = 1.0e10
shear_stiffness = 5.0e9
biot_coefficient = 0.5
storage = true
"#
    ));
    let c = ok(&text, &[]);
    let written = c.to_toml_string();
    let again = ok(&written, &[]);
    assert_eq!(c, again, "written text:\n{written}");
    for key in [
        "normal_stiffness",
        "shear_stiffness",
        "biot_coefficient",
        "storage",
        "\"cubic\"",
    ] {
        assert!(written.contains(key), "`{key}` missing from:\n{written}");
    }
}

#[test]
fn line_numbers_in_messages() {
    let text = with(SEGMENT).replace("aperture = 1.0e-4", "aperture = 0.0");
    let line = text
        .lines()
        .position(|l| l.starts_with("aperture"))
        .unwrap()
        + 1;
    let msg = err(&text, &[], "fracture.0.aperture");
    assert!(msg.contains(&format!("{FILE}:{line}")), "{msg}");
}

#[test]
fn documented_example_loads() {
    let doc = std::fs::read_to_string("docs/case-format.md").unwrap();
    let start = doc
        .find("```toml\n[[fracture]]")
        .expect("fracture example in the docs")
        + 8;
    let end = start + doc[start..].find("```").unwrap();
    let c = ok(&with(&doc[start..end]), &[]);
    assert_eq!(c.fractures.len(), 2);
    assert_eq!(c.fractures[1].segments().len(), 2);
}
