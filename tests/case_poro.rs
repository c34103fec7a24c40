//! Poroelastic case keys: material, [fluid], [flow], [[well]], pressure/flux/plate conditions,
//! poroelastic exact solutions and the time schedule.

mod case_common;
use fracporo::case::{
    self, Case, CaseError, CellCentre, ExactSolution, PressureValue, Value, WellControl,
};

const FILE: &str = "cases/poro.toml";

/// The Terzaghi column of docs/case-format.md.
const TERZAGHI: &str = r#"
title = "Terzaghi column"
[physics]
mechanics = true
flow = true
[domain]
vertices = [[0.0, 0.0], [1.0, 0.0], [1.0, 10.0], [0.0, 10.0]]
[domain.parts]
bottom = [0]
right = [1]
top = [2]
left = [3]
[mesh]
size = 0.5
[material]
young_modulus = 1.0e8
poisson_ratio = 0.25
porosity = 0.3
biot_coefficient = 1.0
permeability = 1.0e-14
[fluid]
viscosity = 1.0e-3
compressibility = 4.4e-10
[[boundary]]
part = "bottom"
uy = 0.0
[[boundary]]
part = "right"
ux = 0.0
[[boundary]]
part = "top"
traction = [0.0, -1.0e4]
pressure = 0.0
[[boundary]]
part = "left"
ux = 0.0
[exact]
solution = "terzaghi"
load = 1.0e4
[time]
end = 1.0e5
first_step = 1.0
growth = 1.5
output_times = [10.0, 100.0, 1000.0, 1.0e4, 1.0e5]
"#;

/// A flow-only square with a well.
const FLOW_ONLY: &str = r#"
[physics]
mechanics = false
flow = true
[domain]
vertices = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
[domain.parts]
bottom = [0]
right = [1]
top = [2]
left = [3]
[mesh]
size = 0.1
[material]
porosity = 0.2
permeability = [[1.0e-13, 0.0], [0.0, 1.0e-14]]
[fluid]
viscosity = 1.0e-3
compressibility = 1.0e-9
[[well]]
name = "injector"
point = [0.25, 0.25]
rate = 1.0e-4
[[well]]
name = "producer"
point = [0.75, 0.75]
bottom_hole_pressure = 1.0e5
"#;

fn load(text: &str, overrides: &[&str]) -> Result<Case, CaseError> {
    case_common::load(text, FILE, overrides)
}

fn ok(text: &str, overrides: &[&str]) -> Case {
    load(text, overrides).unwrap_or_else(|e| panic!("{e}"))
}

/// Expect an error that is one line and names the file and `key`.
fn err(text: &str, overrides: &[&str], key: &str) -> String {
    case_common::expect_key_error(text, FILE, overrides, key)
}

fn with(text: &str, old: &str, new: &str) -> String {
    assert!(text.contains(old), "{old}");
    text.replacen(old, new, 1)
}

#[test]
fn terzaghi_parses() {
    let c = ok(TERZAGHI, &[]);
    assert!(c.physics.mechanics && c.physics.flow);
    let m = &c.material;
    assert_eq!(m.porosity, 0.3);
    assert_eq!(m.biot_coefficient, 1.0);
    assert_eq!(m.biot_modulus, None);
    assert_eq!(m.grain_bulk_modulus, None);
    assert_eq!(m.permeability, Some([[1e-14, 0.0], [0.0, 1e-14]]));
    let f = c.fluid.as_ref().unwrap();
    assert_eq!(f.viscosity, 1e-3);
    assert_eq!(f.compressibility, 4.4e-10);
    assert_eq!(f.density, case::DEFAULT_FLUID_DENSITY);
    assert!((m.inverse_biot_modulus(f.compressibility) - 0.3 * 4.4e-10).abs() < 1e-25);
    // [flow] absent: defaults.
    assert_eq!(c.flow, case::FlowControls::default());
    assert_eq!(c.flow.cell_centre, CellCentre::Circumcentre);
    assert_eq!(c.flow.stabilization, 1.0);
    assert_eq!(c.flow.initial_pressure, 0.0);
    assert!(!c.flow.gravity);
    assert!(c.wells.is_empty());
    let top = c.boundary.iter().find(|b| b.part == "top").unwrap();
    assert_eq!(top.pressure, Some(PressureValue::Fixed(0.0)));
    assert_eq!(top.traction, Some([0.0, -1e4]));
    assert_eq!(top.flux, None);
    assert_eq!(top.plate_force, None);
    let e = c.exact.as_ref().unwrap();
    assert_eq!(e.solution, ExactSolution::Terzaghi);
    assert_eq!(e.solution.name(), "terzaghi");
    assert_eq!(e.load, Some(1e4));
    assert_eq!(c.time.first_step, Some(1.0));
    assert_eq!(c.time.growth, 1.5);
    assert_eq!(c.time.max_step, None);
    assert_eq!(c.time.output_times.len(), 5);
    let s = c.time.schedule();
    assert_eq!(*s.last().unwrap(), 1e5);
    for t in &c.time.output_times {
        assert!(s.contains(t), "{t} not in {s:?}");
    }
    assert!(s.windows(2).all(|w| w[0] < w[1]));
}

#[test]
fn flow_only_parses() {
    let c = ok(FLOW_ONLY, &[]);
    assert!(!c.physics.mechanics);
    assert_eq!(c.material.young_modulus, 0.0);
    assert_eq!(c.material.poisson_ratio, 0.0);
    assert_eq!(c.material.permeability, Some([[1e-13, 0.0], [0.0, 1e-14]]));
    assert!(c.boundary.is_empty());
    assert_eq!(c.wells.len(), 2);
    assert_eq!(c.wells[0].name, "injector");
    assert_eq!(c.wells[0].point, [0.25, 0.25]);
    assert_eq!(c.wells[0].control, WellControl::Rate(1e-4));
    assert_eq!(
        c.wells[1].control,
        WellControl::BottomHolePressure {
            pressure: 1e5,
            radius: case::DEFAULT_WELL_RADIUS
        }
    );
}

#[test]
fn more_keys_parse() {
    let text = with(
        TERZAGHI,
        "permeability = 1.0e-14",
        "permeability = [[2, 1], [1, 3]]\nbiot_modulus = 1e10\ngrain_bulk_modulus = 3.6e10\ndensity = 2000",
    );
    let text = format!(
        "{text}\n[flow]\ncell_centre = \"centroid\"\nstabilization = 0\ninitial_pressure = 1e5\ngravity = true\n"
    );
    let text = with(
        &text,
        "compressibility = 4.4e-10",
        "compressibility = 0\ndensity = 900",
    );
    let text = with(&text, "output_times", "max_step = 5e3\noutput_times");
    let c = ok(&text, &[]);
    assert_eq!(c.material.permeability, Some([[2.0, 1.0], [1.0, 3.0]]));
    assert_eq!(c.material.biot_modulus, Some(1e10));
    assert_eq!(c.material.grain_bulk_modulus, Some(3.6e10));
    assert_eq!(c.material.inverse_biot_modulus(0.0), 1e-10);
    assert_eq!(c.fluid.as_ref().unwrap().density, 900.0);
    assert_eq!(c.fluid.as_ref().unwrap().compressibility, 0.0);
    assert_eq!(c.flow.cell_centre, CellCentre::Centroid);
    assert_eq!(c.flow.stabilization, 0.0);
    assert_eq!(c.flow.initial_pressure, 1e5);
    assert!(c.flow.gravity);
    assert_eq!(c.time.max_step, Some(5e3));
    let s = c.time.schedule();
    let mut prev = 0.0;
    for &t in &s {
        assert!(t - prev <= 5e3 * (1.0 + 1e-12));
        prev = t;
    }

    // Plate, flux, exact pressure, mandel.
    let text = with(
        TERZAGHI,
        "traction = [0.0, -1.0e4]\npressure = 0.0",
        "uy = \"plate\"\nplate_force = -1.0e4\nflux = 1e-6",
    );
    let text = with(
        &text,
        "part = \"right\"\nux = 0.0",
        "part = \"right\"\npressure = \"exact\"",
    );
    let text = with(&text, "\"terzaghi\"", "\"mandel\"");
    let c = ok(&text, &[]);
    let top = c.boundary.iter().find(|b| b.part == "top").unwrap();
    assert_eq!(top.uy, Some(Value::Plate));
    assert_eq!(top.plate_force, Some(-1e4));
    assert_eq!(top.flux, Some(1e-6));
    let right = c.boundary.iter().find(|b| b.part == "right").unwrap();
    assert_eq!(right.pressure, Some(PressureValue::Exact));
    assert_eq!(c.exact.as_ref().unwrap().solution, ExactSolution::Mandel);
}

#[test]
fn round_trip_keeps_new_keys() {
    for text in [
        TERZAGHI.to_string(),
        FLOW_ONLY.to_string(),
        with(
            &with(
                TERZAGHI,
                "traction = [0.0, -1.0e4]\npressure = 0.0",
                "uy = \"plate\"\nplate_force = -1.0e4\nflux = 1e-6",
            ),
            "permeability = 1.0e-14",
            "permeability = [[2e-14, 1e-15], [1e-15, 3e-14]]\ngrain_bulk_modulus = 3.6e10\nbiot_modulus = 1e10",
        ) + "[flow]\ncell_centre = \"centroid\"\ngravity = true\n",
    ] {
        let a = ok(&text, &[]);
        let written = a.to_toml_string();
        for key in ["porosity", "biot_coefficient", "[fluid]", "[flow]", "cell_centre", "growth", "output_times"] {
            assert!(written.contains(key), "{key} missing in\n{written}");
        }
        let b = case::from_str(&written, FILE, &[]).unwrap_or_else(|e| panic!("{e}\n{written}"));
        assert_eq!(a, b, "{written}");
    }
    let written = ok(FLOW_ONLY, &[]).to_toml_string();
    assert!(written.contains("[[well]]") && written.contains("bottom_hole_pressure"));
    assert!(!written.contains("young_modulus"), "{written}");
}

#[test]
fn overrides_on_new_keys() {
    let c = ok(
        TERZAGHI,
        &[
            "time.first_step=1e-3",
            "flow.cell_centre=centroid",
            "material.permeability=[[1e-14, 0], [0, 2e-14]]",
            "fluid.viscosity=2e-3",
            "exact.load=2e4",
            "boundary.2.pressure=1e3",
            "time.output_times=[5e4, 1e5]",
        ],
    );
    assert_eq!(c.time.first_step, Some(1e-3));
    assert_eq!(c.flow.cell_centre, CellCentre::Centroid);
    assert_eq!(c.material.permeability, Some([[1e-14, 0.0], [0.0, 2e-14]]));
    assert_eq!(c.fluid.as_ref().unwrap().viscosity, 2e-3);
    assert_eq!(c.exact.as_ref().unwrap().load, Some(2e4));
    assert_eq!(c.boundary[2].pressure, Some(PressureValue::Fixed(1e3)));
    assert_eq!(c.time.output_times, [5e4, 1e5]);

    let c = ok(FLOW_ONLY, &["well.0.rate=2e-4", "well.1.radius=0.05"]);
    assert_eq!(c.wells[0].control, WellControl::Rate(2e-4));
    assert_eq!(
        c.wells[1].control,
        WellControl::BottomHolePressure {
            pressure: 1e5,
            radius: 0.05
        }
    );
    // Appending a well by index.
    let c = ok(
        FLOW_ONLY,
        &[
            "well.2.name=obs",
            "well.2.point=[0.5, 0.5]",
            "well.2.rate=0",
        ],
    );
    assert_eq!(c.wells.len(), 3);

    // An override error names the override.
    let msg = err(FLOW_ONLY, &["well.0.rate=fast"], "well.0.rate");
    assert!(msg.contains("--set `well.0.rate=fast`"), "{msg}");
    let msg = err(TERZAGHI, &["flow.cell_centre=vertex"], "flow.cell_centre");
    assert!(msg.contains("centroid"), "{msg}");
}

#[test]
fn material_errors() {
    let t = TERZAGHI;
    let msg = err(&with(t, "porosity = 0.3\n", ""), &[], "material.porosity");
    assert!(
        msg.contains("missing") && msg.contains("physics.flow"),
        "{msg}"
    );
    for bad in ["1.0", "-0.1", "nan"] {
        err(
            t,
            &[&format!("material.porosity={bad}")],
            "material.porosity",
        );
    }
    let msg = err(
        t,
        &["material.biot_coefficient=0.2"],
        "material.biot_coefficient",
    );
    assert!(msg.contains("porosity"), "{msg}");
    err(
        t,
        &["material.biot_coefficient=1.1"],
        "material.biot_coefficient",
    );
    err(t, &["material.biot_modulus=0"], "material.biot_modulus");
    err(
        t,
        &["material.grain_bulk_modulus=-1"],
        "material.grain_bulk_modulus",
    );
    err(
        &with(t, "permeability = 1.0e-14\n", ""),
        &[],
        "material.permeability",
    );
    err(t, &["material.permeability=0"], "material.permeability");
    let msg = err(
        t,
        &["material.permeability=[[1, 0.5], [0.4, 1]]"],
        "material.permeability",
    );
    assert!(msg.contains("symmetric"), "{msg}");
    let msg = err(
        t,
        &["material.permeability=[[1, 2], [2, 1]]"],
        "material.permeability",
    );
    assert!(msg.contains("positive definite"), "{msg}");
    err(
        t,
        &["material.permeability=[[1, 0], [0, nan]]"],
        "material.permeability.1.1",
    );
    err(
        t,
        &["material.permeability=[1, 2]"],
        "material.permeability",
    );
    // Mechanics needs the elastic constants.
    let msg = err(
        &with(t, "young_modulus = 1.0e8\n", ""),
        &[],
        "material.young_modulus",
    );
    assert!(msg.contains("physics.mechanics"), "{msg}");
}

#[test]
fn fluid_and_flow_errors() {
    let t = TERZAGHI;
    let no_fluid = with(
        t,
        "[fluid]\nviscosity = 1.0e-3\ncompressibility = 4.4e-10\n",
        "",
    );
    let msg = err(&no_fluid, &[], "fluid");
    assert!(msg.contains("physics.flow"), "{msg}");
    err(t, &["fluid.viscosity=0"], "fluid.viscosity");
    err(&with(t, "viscosity = 1.0e-3\n", ""), &[], "fluid.viscosity");
    err(
        t,
        &["fluid.compressibility=-1e-10"],
        "fluid.compressibility",
    );
    err(t, &["fluid.density=-1"], "fluid.density");
    err(t, &["flow.stabilization=-1"], "flow.stabilization");
    err(t, &["flow.initial_pressure=inf"], "flow.initial_pressure");
    err(t, &["flow.gravity=1"], "flow.gravity");
    err(t, &["fluid.viscosty=1"], "fluid.viscosty");
}

#[test]
fn well_errors() {
    let t = FLOW_ONLY;
    err(t, &["well.0.bottom_hole_pressure=1e5"], "well.0");
    err(&with(t, "rate = 1.0e-4\n", ""), &[], "well.0.rate");
    err(t, &["well.1.name=injector"], "well.1.name");
    err(t, &["well.1.name=\" \""], "well.1.name");
    err(t, &["well.1.radius=0"], "well.1.radius");
    err(t, &["well.0.radius=0.1"], "well.0.radius");
    err(t, &["well.0.rate=nan"], "well.0.rate");
    let msg = err(t, &["well.0.point=[2, 0.5]"], "well.0.point");
    assert!(msg.contains("inside"), "{msg}");
    err(t, &["well.0.point=[1, 0.5]"], "well.0.point");
    err(t, &["well.0.point=[nan, 0.5]"], "well.0.point.0");
    err(t, &["well.0.pressure=1"], "well.0.pressure");
    let with_well = format!("{TERZAGHI}\n[[well]]\nname = \"w\"\npoint = [0.5, 5]\nrate = 1e-5\n");
    ok(&with_well, &[]);
    let no_exact = with(
        &with_well,
        "[exact]\nsolution = \"terzaghi\"\nload = 1.0e4\n",
        "",
    );
    let no_exact = with(&no_exact, "pressure = 0.0\n", "");
    let msg = err(&no_exact, &["physics.flow=false"], "well");
    assert!(msg.contains("physics.flow is false"), "{msg}");
}

#[test]
fn boundary_errors() {
    let t = TERZAGHI;
    // Flow conditions need flow; a mechanics-only Terzaghi would be rejected anyway.
    let mech = with(t, "[exact]\nsolution = \"terzaghi\"\nload = 1.0e4\n", "");
    let msg = err(&mech, &["physics.flow=false"], "boundary.2.pressure");
    assert!(msg.contains("physics.flow is false"), "{msg}");
    err(t, &["boundary.2.pressure=\"high\""], "boundary.2.pressure");
    err(t, &["boundary.2.pressure=nan"], "boundary.2.pressure");
    err(t, &["boundary.2.flux=1e-6"], "boundary.2.flux");
    err(t, &["boundary.1.flux=nan"], "boundary.1.flux");
    // "exact" pressure needs a pressure-carrying exact solution.
    err(&mech, &["boundary.1.pressure=exact"], "boundary.1.pressure");
    let mms = with(
        &mech,
        "[time]",
        "[exact]\nsolution = \"elastic-mms\"\n[time]",
    );
    let msg = err(&mms, &["boundary.1.pressure=exact"], "boundary.1.pressure");
    assert!(msg.contains("terzaghi"), "{msg}");
    // Plates.
    let msg = err(
        t,
        &["boundary.2.uy=plate", "boundary.2.traction=[0, 0]"],
        "boundary.2.plate_force",
    );
    assert!(msg.contains("missing"), "{msg}");
    err(t, &["boundary.3.plate_force=1"], "boundary.3.plate_force");
    err(
        t,
        &[
            "boundary.2.ux=plate",
            "boundary.2.uy=plate",
            "boundary.2.plate_force=1",
            "boundary.2.traction=[0,0]",
        ],
        "boundary.2.uy",
    );
    err(
        t,
        &["boundary.2.uy=plate", "boundary.2.plate_force=1"],
        "boundary.2.traction",
    );
    err(
        t,
        &[
            "boundary.2.uy=plate",
            "boundary.2.plate_force=nan",
            "boundary.2.traction=[0,0]",
        ],
        "boundary.2.plate_force",
    );
    err(t, &["boundary.0.uy=rigid"], "boundary.0.uy");
    // A plate does not fix the body.
    let plates = [
        "boundary.0.uy=plate",
        "boundary.0.plate_force=0",
        "boundary.1.ux=plate",
        "boundary.1.plate_force=0",
        "boundary.3.ux=plate",
        "boundary.3.plate_force=0",
    ];
    let msg = err(t, &plates, "boundary");
    assert!(msg.contains("plate"), "{msg}");
    // Flow-only cases reject mechanics keys.
    for (key, arg) in [
        ("boundary.0.ux", "boundary.0.ux=0"),
        ("boundary.0.uy", "boundary.0.uy=plate"),
        ("boundary.0.traction", "boundary.0.traction=[0, 1]"),
        ("boundary.0.plate_force", "boundary.0.plate_force=1"),
        ("boundary.0.displacement", "boundary.0.displacement=exact"),
    ] {
        let msg = err(FLOW_ONLY, &["boundary.0.part=bottom", arg], key);
        assert!(msg.contains("physics.mechanics is false"), "{msg}");
    }
    ok(
        FLOW_ONLY,
        &["boundary.0.part=bottom", "boundary.0.flux=1e-6"],
    );
}

#[test]
fn singular_flow_only_case() {
    // No storage (incompressible fluid and grains), no mechanics, no pressure anchor.
    let text = with(FLOW_ONLY, "bottom_hole_pressure = 1.0e5", "rate = -1.0e-4");
    ok(&text, &[]);
    let msg = err(&text, &["fluid.compressibility=0"], "fluid.compressibility");
    assert!(msg.contains("singular"), "{msg}");
    err(
        &text,
        &["fluid.compressibility=0", "material.porosity=0"],
        "fluid.compressibility",
    );
    // Any anchor or storage makes it fine.
    ok(
        &text,
        &[
            "fluid.compressibility=0",
            "boundary.0.part=left",
            "boundary.0.pressure=0",
        ],
    );
    ok(
        &text,
        &["fluid.compressibility=0", "material.biot_modulus=1e10"],
    );
    ok(
        &text,
        &[
            "fluid.compressibility=0",
            "material.grain_bulk_modulus=1e10",
        ],
    );
    ok(FLOW_ONLY, &["fluid.compressibility=0"]);
}

#[test]
fn exact_errors() {
    let t = TERZAGHI;
    let msg = err(&with(t, "load = 1.0e4\n", ""), &[], "exact.load");
    assert!(msg.contains("missing"), "{msg}");
    err(t, &["exact.load=0"], "exact.load");
    err(t, &["exact.load=nan"], "exact.load");
    let msg = err(
        t,
        &["physics.mechanics=false", "exact.solution=mandel"],
        "exact.solution",
    );
    assert!(msg.contains("poroelastic"), "{msg}");
    err(t, &["exact.solution=elastic-mms"], "exact.load");
}

#[test]
fn time_errors() {
    let t = TERZAGHI;
    err(t, &["time.first_step=0"], "time.first_step");
    err(t, &["time.growth=0.9"], "time.growth");
    err(t, &["time.max_step=-1"], "time.max_step");
    err(t, &["time.output_times=[0, 1]"], "time.output_times.0");
    err(t, &["time.output_times=[10, 2e5]"], "time.output_times.1");
    err(t, &["time.output_times=[10, 10]"], "time.output_times.1");
    err(t, &["time.output_times=[10, 5]"], "time.output_times.1");
    err(t, &["time.output_times=1"], "time.output_times");
    let msg = err(
        t,
        &["time.first_step=1e-3", "time.growth=1"],
        "time.first_step",
    );
    assert!(msg.contains("1000000"), "{msg}");
    err(t, &["time.max_step=1e-2"], "time.first_step");
    let fixed = with(t, "first_step = 1.0\ngrowth = 1.5\n", "steps = 10\n");
    err(&fixed, &["time.steps=2000000"], "time.steps");
    err(&fixed, &["time.max_step=1e-2"], "time.max_step");
    err(&fixed, &["time.growth=1.1"], "time.growth");
    let c = ok(&fixed, &[]);
    let s = c.time.schedule();
    // Grid 1e4, 2e4, ..., plus the output times 10, 100, 1000.
    assert_eq!(s.len(), 13);
    assert_eq!(&s[..4], &[10.0, 100.0, 1000.0, 1e4]);
}

#[test]
fn schedule_examples() {
    let base = case::Time {
        end: 1.0,
        steps: 4,
        first_step: None,
        growth: 1.0,
        max_step: None,
        output_times: vec![],
        adaptive: None,
    };
    assert_eq!(base.schedule(), [0.25, 0.5, 0.75, 1.0]);
    let t = case::Time {
        output_times: vec![0.1, 0.5],
        ..base.clone()
    };
    assert_eq!(t.schedule(), [0.1, 0.25, 0.5, 0.75, 1.0]);
    let t = case::Time {
        first_step: Some(0.1),
        growth: 2.0,
        ..base.clone()
    };
    let s = t.schedule();
    assert_eq!(s.len(), 4);
    assert!((s[0] - 0.1).abs() < 1e-15 && (s[1] - 0.3).abs() < 1e-15 && (s[2] - 0.7).abs() < 1e-15);
    assert_eq!(s[3], 1.0);
    let t = case::Time {
        first_step: Some(0.1),
        growth: 2.0,
        max_step: Some(0.25),
        output_times: vec![0.2],
        ..base
    };
    let s = t.schedule();
    // 0.1, 0.2 (cut onto the output time), then capped steps of 0.25 to the end.
    assert_eq!(s.len(), 6);
    assert_eq!(s[1], 0.2);
    assert_eq!(*s.last().unwrap(), 1.0);
    assert!(s
        .windows(2)
        .all(|w| w[1] - w[0] <= 0.25 + 1e-15 && w[1] > w[0]));
}

/// The coupled example in docs/case-format.md loads.
#[test]
fn documented_example_loads() {
    let doc = std::fs::read_to_string("docs/case-format.md").unwrap();
    let start = doc.find("## Complete coupled example").unwrap();
    let block = &doc[start..];
    let a = block.find("```toml\n").unwrap() + 8;
    let b = a + block[a..].find("```").unwrap();
    let c = ok(&block[a..b], &[]);
    assert_eq!(c.exact.as_ref().unwrap().solution, ExactSolution::Terzaghi);
    assert_eq!(c.boundary.len(), 4);
}
