//! Case files: the TOML description of one simulation's physics (geometry, mesh controls,
//! material, loads, boundary conditions, exact solution, time, output).
//!
//! Solver choices are *not* part of a case; they live in PETSc options files. The format is
//! documented in `docs/case-format.md`. Entry points: [`load`] and [`from_str`]; both apply
//! `--set key=value` overrides before decoding and validating.
//!
//! Every error is a [`CaseError`] whose `Display` is one line naming the file (and line, when
//! the key is in the file), the dotted key, the problem and the fix.

mod fracture;
pub(crate) mod locate;
mod overrides;
mod raw;
mod schedule;
pub(crate) mod schema;
mod validate;
mod write;

use std::collections::HashMap;
use std::fmt;
use std::path::{Path, PathBuf};

/// Name of the implicit boundary part that holds every polygon edge not listed in `[domain.parts]`.
pub const IMPLICIT_PART: &str = "boundary";
/// Default minimum triangle angle (degrees).
pub const DEFAULT_MIN_ANGLE: f64 = 28.0;
/// Allowed range of `mesh.min_angle` (degrees, inclusive).
pub const MIN_ANGLE_RANGE: (f64, f64) = (20.0, 33.0);
/// Default `exact.amplitude` (m).
pub const DEFAULT_AMPLITUDE: f64 = 1.0e-3;
/// Default `well.N.radius` (m) for bottom-hole-pressure wells.
pub const DEFAULT_WELL_RADIUS: f64 = 0.1;
/// Default `fluid.density` (kg/m^3).
pub const DEFAULT_FLUID_DENSITY: f64 = 1000.0;
/// Default `material.biot_coefficient`.
pub const DEFAULT_BIOT_COEFFICIENT: f64 = 1.0;
/// Default `flow.stabilization`.
pub const DEFAULT_STABILIZATION: f64 = 1.0;
/// Default `fracture.N.biot_coefficient` (b_f).
pub const DEFAULT_FRACTURE_BIOT_COEFFICIENT: f64 = 1.0;
/// Largest number of time steps a case may ask for (checked at load time).
pub const MAX_STEPS: usize = 1_000_000;

/// A loaded, validated case.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    pub title: Option<String>,
    pub description: Option<String>,
    pub physics: Physics,
    pub geometry: Geometry,
    pub mesh: MeshControls,
    pub material: Material,
    pub loads: Loads,
    pub boundary: Vec<BoundaryCondition>,
    pub exact: Option<Exact>,
    pub time: Time,
    pub output: Output,
    /// `[fluid]`: required (and `Some`) when `physics.flow`; may be given (and is then kept) otherwise.
    pub fluid: Option<Fluid>,
    /// `[flow]`: flow discretization controls (defaults when absent).
    pub flow: FlowControls,
    /// `[[well]]` entries (only with `physics.flow`).
    pub wells: Vec<Well>,
    /// `[[fracture]]` entries (polygon domains only), in file order.
    pub fractures: Vec<Fracture>,
    /// The case file (the `origin` given to [`from_str`]).
    pub source: PathBuf,
}

/// Which physics the case builds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Physics {
    pub mechanics: bool,
    pub flow: bool,
}

/// Where the domain comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum Geometry {
    /// A polygon meshed by fracporo. Edge `i` joins `vertices[i]` and `vertices[(i + 1) % n]`;
    /// `edge_parts[i]` indexes `part_names`. Part names are sorted, with the implicit part
    /// [`IMPLICIT_PART`] last when some edge is not listed (or when it is named explicitly).
    Polygon {
        vertices: Vec<[f64; 2]>,
        edge_parts: Vec<u32>,
        part_names: Vec<String>,
    },
    /// A Gmsh MSH 4.1 file, resolved against the case file's directory (not checked to exist by
    /// [`from_str`]; [`load`] checks it). Its physical curves name the boundary parts.
    MeshFile(PathBuf),
}

/// Mesh generation controls.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshControls {
    /// Target edge length (m); `Some` for polygon domains, `None` with a mesh file.
    pub size: Option<f64>,
    /// Minimum triangle angle (degrees), in [`MIN_ANGLE_RANGE`].
    pub min_angle: f64,
    pub refine: Vec<Refine>,
}

/// A local mesh size: `size` within `radius` of `point`, graded back to `mesh.size`.
#[derive(Debug, Clone, PartialEq)]
pub struct Refine {
    pub point: [f64; 2],
    pub size: f64,
    pub radius: f64,
}

/// Linear (poro)elastic solid.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    /// Pa, > 0. Required with `physics.mechanics`; `0.0` (unused) without.
    pub young_modulus: f64,
    /// In (-1, 0.5). Required with `physics.mechanics`; `0.0` (unused) without.
    pub poisson_ratio: f64,
    /// kg/m^3, >= 0.
    pub density: f64,
    /// In [0, 1); default 0. Required with `physics.flow`.
    pub porosity: f64,
    /// Biot coefficient b, in [0, 1], default 1; in [porosity, 1] with mechanics and flow.
    pub biot_coefficient: f64,
    /// Biot modulus M (Pa), > 0; when given it is used directly (else
    /// `1/M = porosity * c_f + (b - porosity) / K_s`).
    pub biot_modulus: Option<f64>,
    /// Grain bulk modulus K_s (Pa), > 0; `None` = incompressible grains.
    pub grain_bulk_modulus: Option<f64>,
    /// Permeability tensor (m^2), symmetric positive definite. Required with `physics.flow`.
    /// TOML: a number (isotropic) or `[[kxx, kxy], [kyx, kyy]]`.
    pub permeability: Option<[[f64; 2]; 2]>,
}

impl Material {
    /// The storage coefficient `1/M` (1/Pa) for fluid compressibility `c_f`: `1/biot_modulus`
    /// when given, else `porosity * c_f + (b - porosity) / K_s` (the last term 0 without K_s).
    pub fn inverse_biot_modulus(&self, fluid_compressibility: f64) -> f64 {
        match self.biot_modulus {
            Some(m) => 1.0 / m,
            None => {
                self.porosity * fluid_compressibility
                    + self
                        .grain_bulk_modulus
                        .map_or(0.0, |ks| (self.biot_coefficient - self.porosity) / ks)
            }
        }
    }
}

/// The pore fluid (`[fluid]`).
#[derive(Debug, Clone, PartialEq)]
pub struct Fluid {
    /// Pa s, > 0.
    pub viscosity: f64,
    /// 1/Pa, >= 0 (default 0).
    pub compressibility: f64,
    /// kg/m^3, >= 0 (default [`DEFAULT_FLUID_DENSITY`]).
    pub density: f64,
}

/// Which point of a triangle is its cell centre for two-point fluxes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CellCentre {
    /// `"circumcentre"` (default): consistent TPFA on Delaunay meshes, isotropic permeability.
    Circumcentre,
    /// `"centroid"`.
    Centroid,
}

impl CellCentre {
    /// Every choice.
    pub const ALL: &'static [CellCentre] = &[CellCentre::Circumcentre, CellCentre::Centroid];

    /// The name used in case files.
    pub fn name(self) -> &'static str {
        match self {
            CellCentre::Circumcentre => "circumcentre",
            CellCentre::Centroid => "centroid",
        }
    }

    /// Look up a choice by its case-file name.
    pub fn from_name(name: &str) -> Option<CellCentre> {
        Self::ALL.iter().copied().find(|c| c.name() == name)
    }
}

/// Flow discretization controls (`[flow]`, optional).
#[derive(Debug, Clone, PartialEq)]
pub struct FlowControls {
    /// Default [`CellCentre::Circumcentre`].
    pub cell_centre: CellCentre,
    /// Multiplier (at least 0, default 1) of the Rodrigo-Gaspar-Hu-Zikatanov P1-P0
    /// stabilization term; 0 turns it off.
    pub stabilization: f64,
    /// Pa, default 0.
    pub initial_pressure: f64,
    /// Default false: whether `loads.gravity` acts on the fluid (`rho_f g` in the fluxes).
    pub gravity: bool,
}

impl Default for FlowControls {
    fn default() -> Self {
        FlowControls {
            cell_centre: CellCentre::Circumcentre,
            stabilization: DEFAULT_STABILIZATION,
            initial_pressure: 0.0,
            gravity: false,
        }
    }
}

/// A well (`[[well]]`): a source in the cell containing `point`.
#[derive(Debug, Clone, PartialEq)]
pub struct Well {
    /// Unique, non-empty.
    pub name: String,
    /// m.
    pub point: [f64; 2],
    pub control: WellControl,
}

/// How a well is driven: exactly one of `rate` and `bottom_hole_pressure`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WellControl {
    /// Key `rate`: m^2/s (m^3/s per m thickness), + = injection.
    Rate(f64),
    /// Key `bottom_hole_pressure` (Pa), with key `radius` (m, > 0, default
    /// [`DEFAULT_WELL_RADIUS`]) for the Peaceman well index.
    BottomHolePressure { pressure: f64, radius: f64 },
}

/// A fracture (`[[fracture]]`): a segment or polyline that the mesh follows edge by edge.
#[derive(Debug, Clone, PartialEq)]
pub struct Fracture {
    /// Unique among fractures, non-empty.
    pub name: String,
    /// At least 2 points (m), finite, consecutive points distinct; inside the domain or on its
    /// boundary. Segment `k` joins `points[k]` and `points[k + 1]`. Empty with `mesh.file`: the
    /// fracture is then the mesh file's physical curve called `name`.
    pub points: Vec<[f64; 2]>,
    /// Initial hydraulic aperture w0 (m), > 0.
    pub aperture: f64,
    /// Permeability along the fracture; default [`FracturePermeability::CubicLaw`].
    pub permeability: FracturePermeability,
    /// Normal stiffness kn (Pa/m), >= 0, default 0.
    pub normal_stiffness: f64,
    /// Shear stiffness ks (Pa/m), >= 0, default 0.
    pub shear_stiffness: f64,
    /// Fracture Biot coefficient b_f, in [0, 1], default [`DEFAULT_FRACTURE_BIOT_COEFFICIENT`].
    pub biot_coefficient: f64,
    /// Whether the fracture storage `w c_f (p - p^n)` is included (default false; needs flow).
    pub storage: bool,
    /// Fluid pressure (Pa) acting on the faces in scenes without flow (the faces see
    /// `b_f (pressure - flow.initial_pressure)`); `None` without it. Refused with flow (then the
    /// pressure is the unknown pf).
    pub pressure: Option<f64>,
    /// Penalty stiffness kc (Pa/m) of the normal contact: faces that would interpenetrate
    /// (`w0 + opening < 0`) are pushed apart with `kc (w0 + opening)`; 0 = no contact (default).
    pub contact_stiffness: f64,
    /// Whether the fracture mass balance includes the volume change `L (w - w^n)` (needs
    /// mechanics and flow; default false, as in the report).
    pub volume_change: bool,
}

impl Fracture {
    /// The segments: consecutive point pairs (`points.len() - 1` of them).
    pub fn segments(&self) -> Vec<[[f64; 2]; 2]> {
        self.points.windows(2).map(|w| [w[0], w[1]]).collect()
    }

    /// Total length (m).
    pub fn length(&self) -> f64 {
        self.segments()
            .iter()
            .map(|[a, b]| (b[0] - a[0]).hypot(b[1] - a[1]))
            .sum()
    }
}

/// Fracture permeability (key `permeability`): a number (m^2, > 0) or the string `"cubic"`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FracturePermeability {
    /// A fixed permeability (m^2).
    Given(f64),
    /// `"cubic"`: the cubic law `k = w^2 / 12` from the current aperture w.
    CubicLaw,
}

impl FracturePermeability {
    /// The permeability (m^2) at aperture `aperture` (m): `k` for `Given(k)`, `w^2/12` for the
    /// cubic law.
    pub fn value(&self, aperture: f64) -> f64 {
        match *self {
            FracturePermeability::Given(k) => k,
            FracturePermeability::CubicLaw => aperture * aperture / 12.0,
        }
    }

    /// Derivative of [`value`](Self::value) with respect to the aperture (1/m * m^2).
    pub fn derivative(&self, aperture: f64) -> f64 {
        match *self {
            FracturePermeability::Given(_) => 0.0,
            FracturePermeability::CubicLaw => aperture / 6.0,
        }
    }
}

/// Volume loads: the body force density is `density * gravity + body_force` (N/m^3).
#[derive(Debug, Clone, PartialEq)]
pub struct Loads {
    /// m/s^2.
    pub gravity: [f64; 2],
    /// N/m^3.
    pub body_force: [f64; 2],
}

/// One prescribed displacement component.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    /// A fixed value (m).
    Fixed(f64),
    /// Taken from the case's exact solution.
    Exact,
    /// `"plate"`: a rigid plate, one common unknown for this component on the whole part, loaded
    /// by the part's `plate_force`. Does not count as fixing the body.
    Plate,
}

/// A prescribed pressure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PressureValue {
    /// Pa.
    Fixed(f64),
    /// Taken from the case's exact solution (one with a pressure field).
    Exact,
}

/// Conditions on one boundary part. A component with a prescribed displacement has a zero
/// traction component (a non-zero one is rejected at load time).
#[derive(Debug, Clone, PartialEq)]
pub struct BoundaryCondition {
    pub part: String,
    pub ux: Option<Value>,
    pub uy: Option<Value>,
    /// Pa.
    pub traction: Option<[f64; 2]>,
    /// Prescribed pressure (needs `physics.flow`).
    pub pressure: Option<PressureValue>,
    /// Prescribed inflow velocity normal to the part (m/s, + = into the domain); never with
    /// `pressure` (needs `physics.flow`).
    pub flux: Option<f64>,
    /// Total force (N per m thickness) on the rigid plate, along the plate component, + = along
    /// the + axis. `Some` iff `ux` or `uy` is [`Value::Plate`] (at most one of them is).
    pub plate_force: Option<f64>,
}

/// Known analytic or manufactured solutions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExactSolution {
    /// Manufactured elasticity solution (`analytic::elastic_mms`).
    ElasticMms,
    /// Linear displacement field (patch test): exactly representable by P1, zero body force.
    LinearPatch,
    /// Terzaghi consolidation column (`exact.load` = q, Pa, compressive positive).
    Terzaghi,
    /// Mandel's problem (`exact.load` = F on the half-width, N/m).
    Mandel,
    /// Manufactured poroelastic solution, linear in time (`analytic::poro_mms`; `exact.load` = the
    /// pressure amplitude P0 in Pa, `exact.amplitude` = the displacement amplitude in m, time scale =
    /// `time.end`): backward Euler is exact, so errors are purely spatial.
    PoroMmsLinear,
    /// The same, quadratic in time: for the temporal order.
    PoroMmsQuadratic,
    /// Flow only: the first fracture runs along the pressure drop between the parts `left` and
    /// `right` of a rectangle; exact inflow `(k_m H + k_f a) dp / (mu L)`; `errors.flux_rel`.
    FractureParallelFlow,
    /// Flow only: the first fracture blocks the drop; exact inflow
    /// `dp / (mu (L / (k_m H) + a / (k_f H)))`; `errors.flux_rel`.
    FractureBarrierFlow,
    /// Mechanics only: the first fracture is a straight crack of half-length a under the uniform
    /// pressure `fracture.0.pressure` (Sneddon): opening `4 (1 - nu^2) p / E sqrt(a^2 - s^2)`;
    /// `errors.opening_l2_rel` over the crack without the 10% of its length nearest each tip.
    Sneddon,
}

impl ExactSolution {
    /// Every known solution.
    pub const ALL: &'static [ExactSolution] = &[
        ExactSolution::ElasticMms,
        ExactSolution::LinearPatch,
        ExactSolution::Terzaghi,
        ExactSolution::Mandel,
        ExactSolution::PoroMmsLinear,
        ExactSolution::PoroMmsQuadratic,
        ExactSolution::FractureParallelFlow,
        ExactSolution::FractureBarrierFlow,
        ExactSolution::Sneddon,
    ];

    /// The name used in case files.
    pub fn name(self) -> &'static str {
        match self {
            ExactSolution::ElasticMms => "elastic-mms",
            ExactSolution::LinearPatch => "linear-patch",
            ExactSolution::Terzaghi => "terzaghi",
            ExactSolution::Mandel => "mandel",
            ExactSolution::PoroMmsLinear => "poro-mms-linear",
            ExactSolution::PoroMmsQuadratic => "poro-mms-quadratic",
            ExactSolution::FractureParallelFlow => "fracture-parallel-flow",
            ExactSolution::FractureBarrierFlow => "fracture-barrier-flow",
            ExactSolution::Sneddon => "sneddon",
        }
    }

    /// Poroelastic solutions: need mechanics and flow, `exact.load`, and have a pressure field.
    pub fn is_poroelastic(self) -> bool {
        matches!(
            self,
            ExactSolution::Terzaghi
                | ExactSolution::Mandel
                | ExactSolution::PoroMmsLinear
                | ExactSolution::PoroMmsQuadratic
        )
    }

    /// Look up a solution by its case-file name.
    pub fn from_name(name: &str) -> Option<ExactSolution> {
        Self::ALL.iter().copied().find(|s| s.name() == name)
    }
}

/// An exact solution to compare against.
#[derive(Debug, Clone, PartialEq)]
pub struct Exact {
    pub solution: ExactSolution,
    /// m.
    pub amplitude: f64,
    /// Terzaghi: q (Pa, compressive positive); Mandel: F on the half-width (N/m). `Some` (> 0)
    /// exactly for the poroelastic solutions.
    pub load: Option<f64>,
}

/// Time stepping up to `end`: `steps` equal steps, or a geometric schedule from `first_step`;
/// steps are capped by `max_step` and shortened to land on every output time. See
/// [`Time::schedule`].
#[derive(Debug, Clone, PartialEq)]
pub struct Time {
    /// s, > 0.
    pub end: f64,
    /// >= 1; ignored when `first_step` is given.
    pub steps: usize,
    /// s, > 0: geometric schedule `dt_0 = first_step`, `dt_{k+1} = growth * dt_k`.
    pub first_step: Option<f64>,
    /// >= 1, default 1 (only meaningful with `first_step`).
    pub growth: f64,
    /// s, > 0: cap on every step.
    pub max_step: Option<f64>,
    /// s, strictly increasing, in (0, end]; empty = output every step.
    pub output_times: Vec<f64>,
    /// Adaptive step control (`time.adaptive = true`); `None` = the fixed schedule.
    pub adaptive: Option<Adaptive>,
}

/// Adaptive time-step control: the first step is the schedule's first step; a step that fails
/// (Newton or Krylov failure, domain error) is retried with `cut` times its length, and after an
/// easy step (at most `easy_newton` Newton and `easy_krylov` Krylov iterations, no cut) the next
/// step is `grow` times longer, within `[dt_min, dt_max]`. Output times are hit exactly. A step
/// that would have to be shorter than `dt_min` stops the run.
#[derive(Debug, Clone, PartialEq)]
pub struct Adaptive {
    /// s, > 0, <= dt_max.
    pub dt_min: f64,
    /// s, > 0 (default `max_step` when given, else `end`).
    pub dt_max: f64,
    /// > 1.
    pub grow: f64,
    /// In (0, 1).
    pub cut: f64,
    /// >= 1.
    pub easy_newton: usize,
    /// >= 1; `None` = no Krylov limit.
    pub easy_krylov: Option<usize>,
}

/// Defaults of the adaptive controller.
pub const DEFAULT_GROW: f64 = 1.5;
pub const DEFAULT_CUT: f64 = 0.5;
pub const DEFAULT_EASY_NEWTON: usize = 3;
/// Default `dt_min` as a fraction of the first step.
pub const DEFAULT_DT_MIN_FRACTION: f64 = 1e-6;

/// A line along which the pressure is sampled (`[[output.line]]`).
#[derive(Debug, Clone, PartialEq)]
pub struct SampleLine {
    /// Names the CSV and PNG files (`<case>_line_<name>_<index>.csv`).
    pub name: String,
    /// m.
    pub from: [f64; 2],
    pub to: [f64; 2],
    /// Sample points, >= 2, default 201, evenly spaced from `from` to `to`.
    pub points: usize,
}

/// Where results go.
#[derive(Debug, Clone, PartialEq)]
pub struct Output {
    /// Pressure sampled along these lines at every output time (CSV and PNG).
    pub lines: Vec<SampleLine>,
    /// Relative to the current working directory.
    pub dir: PathBuf,
    pub vtu: bool,
}

/// Where an error is: the file, the line of the key in the file when known, and the override
/// that set the key when it came from `--set`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    pub file: String,
    pub line: Option<usize>,
    pub set_by: Option<String>,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(arg) = &self.set_by {
            write!(f, " (from --set `{arg}`)")
        } else if let Some(line) = self.line {
            write!(f, ":{line}")
        } else {
            Ok(())
        }
    }
}

/// A case-file error; `Display` is one line.
#[derive(Debug, thiserror::Error)]
pub enum CaseError {
    /// The case file could not be read.
    #[error("cannot read case file `{}`: {reason}", path.display())]
    Read { path: PathBuf, reason: String },
    /// The TOML syntax is invalid.
    #[error("cannot parse case file `{file}`: TOML parse error at line {line}, column {column}: {message}; fix the TOML syntax there")]
    Parse {
        file: String,
        line: usize,
        column: usize,
        message: String,
    },
    /// A `--set` argument is malformed or does not fit the table.
    #[error("bad override `--set {arg}`: {problem}; {fix}")]
    Override {
        arg: String,
        problem: String,
        fix: String,
    },
    /// A key the schema does not know.
    #[error("unknown key `{key}` in {location}; {}valid keys in {table}: {}", suggestion.as_ref().map(|s| format!("did you mean `{s}`? ")).unwrap_or_default(), valid.join(", "))]
    UnknownKey {
        location: Box<Location>,
        key: String,
        suggestion: Option<String>,
        table: String,
        valid: Vec<String>,
    },
    /// A required key is absent.
    #[error("missing required key `{key}` in {location}; {fix}")]
    Missing {
        location: Box<Location>,
        key: String,
        fix: String,
    },
    /// A key holds a value of the wrong type.
    #[error("wrong type for `{key}` in {location}: expected {expected}, found {found}; write e.g. `{example}`")]
    WrongType {
        location: Box<Location>,
        key: String,
        expected: String,
        found: String,
        example: String,
    },
    /// A value is out of range or inconsistent with other keys.
    #[error("invalid `{key}` in {location}: {problem}; {fix}")]
    Invalid {
        location: Box<Location>,
        key: String,
        problem: String,
        fix: String,
    },
}

impl CaseError {
    /// The dotted key the error is about, when there is one.
    pub fn key(&self) -> Option<&str> {
        match self {
            CaseError::UnknownKey { key, .. }
            | CaseError::Missing { key, .. }
            | CaseError::WrongType { key, .. }
            | CaseError::Invalid { key, .. } => Some(key),
            _ => None,
        }
    }

    /// Where the error is, for key errors.
    pub fn location(&self) -> Option<&Location> {
        match self {
            CaseError::UnknownKey { location, .. }
            | CaseError::Missing { location, .. }
            | CaseError::WrongType { location, .. }
            | CaseError::Invalid { location, .. } => Some(location),
            _ => None,
        }
    }
}

/// Context for building error locations.
pub(crate) struct Ctx {
    pub file: String,
    pub lines: HashMap<String, usize>,
    pub overrides: Vec<overrides::Override>,
}

impl Ctx {
    /// The location of dotted key `key`: the override that set it (or a part of it), else its
    /// line in the file, else the line of its closest enclosing key in the file.
    pub fn at(&self, key: &str) -> Box<Location> {
        let related = |a: &str, b: &str| {
            a == b || a.starts_with(&format!("{b}.")) || b.starts_with(&format!("{a}."))
        };
        let set_by = self
            .overrides
            .iter()
            .rev()
            .find(|o| !key.is_empty() && related(key, &o.key))
            .map(|o| o.arg.replace(['\n', '\r'], " "));
        let mut line = None;
        let mut k = key;
        while !k.is_empty() {
            if let Some(l) = self.lines.get(k) {
                line = Some(*l);
                break;
            }
            k = k.rsplit_once('.').map(|(a, _)| a).unwrap_or("");
        }
        Box::new(Location {
            file: self.file.clone(),
            line,
            set_by,
        })
    }

    pub fn invalid(
        &self,
        key: &str,
        problem: impl Into<String>,
        fix: impl Into<String>,
    ) -> CaseError {
        CaseError::Invalid {
            location: self.at(key),
            key: key.to_string(),
            problem: one_line(problem.into()),
            fix: one_line(fix.into()),
        }
    }
}

pub(crate) fn one_line(s: String) -> String {
    if s.contains(['\n', '\r']) {
        s.split(['\n', '\r'])
            .map(str::trim)
            .filter(|p| !p.is_empty())
            .collect::<Vec<_>>()
            .join(" ")
    } else {
        s
    }
}

/// Read, override, decode and validate the case file at `path`. A mesh file named by the case
/// must exist (checked here, not by [`from_str`]).
pub fn load(path: &Path, overrides: &[String]) -> Result<Case, CaseError> {
    let text = std::fs::read_to_string(path).map_err(|e| CaseError::Read {
        path: path.to_path_buf(),
        reason: io_reason(&e),
    })?;
    let case = from_str(&text, &path.to_string_lossy(), overrides)?;
    if let Geometry::MeshFile(file) = &case.geometry {
        if !file.is_file() {
            return Err(CaseError::Invalid {
                location: Box::new(Location {
                    file: path.display().to_string(),
                    line: None,
                    set_by: None,
                }),
                key: "mesh.file".into(),
                problem: format!("the mesh file `{}` does not exist", file.display()),
                fix: "give a Gmsh MSH 4.1 file path relative to the case file's directory".into(),
            });
        }
    }
    Ok(case)
}

fn io_reason(e: &std::io::Error) -> String {
    // `std::io::Error` prints "No such file or directory (os error 2)"; keep the readable part.
    let s = e.to_string();
    match s.find(" (os error") {
        Some(i) => s[..i].to_string(),
        None => s,
    }
}

/// Parse, override, decode and validate case text. `origin` is the case file's path: it names
/// the file in messages, gives the default output directory (`out/<stem>`) and the directory
/// that `mesh.file` is relative to.
pub fn from_str(text: &str, origin: &str, overrides: &[String]) -> Result<Case, CaseError> {
    let file = one_line(origin.to_string());
    let mut table: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| parse_error(&file, text, &e))?;
    let lines = locate::key_lines(text);
    let mut ovs = Vec::with_capacity(overrides.len());
    for arg in overrides {
        let ov = overrides::parse(arg)?;
        overrides::apply(&mut table, &ov)?;
        ovs.push(ov);
    }
    let ctx = Ctx {
        file,
        lines,
        overrides: ovs,
    };
    schema::check_table(&ctx, "", &table, &schema::ROOT)?;
    let raw: raw::RawCase =
        toml::Value::Table(table)
            .try_into()
            .map_err(|e: toml::de::Error| {
                // The structural check should have caught this; report it anyway.
                ctx.invalid("", one_line(e.message().to_string()), "fix the case file")
            })?;
    validate::convert(&ctx, raw, Path::new(origin))
}

fn parse_error(file: &str, text: &str, e: &toml::de::Error) -> CaseError {
    let (line, column) = match e.span() {
        Some(span) => {
            let start = span.start.min(text.len());
            let before = text.get(..start).unwrap_or(text);
            let line = before.matches('\n').count() + 1;
            let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
            (line, column)
        }
        None => (1, 1),
    };
    CaseError::Parse {
        file: file.to_string(),
        line,
        column,
        message: one_line(e.message().to_string()),
    }
}

impl Case {
    /// Check that every `[[boundary]]` part is one of `names` (the physical curve names of a
    /// mesh file; polygon domains are checked at load time).
    pub fn check_parts(&self, names: &[String]) -> Result<(), CaseError> {
        for (i, bc) in self.boundary.iter().enumerate() {
            if !names.iter().any(|n| n == &bc.part) {
                return Err(CaseError::Invalid {
                    location: Box::new(Location {
                        file: self.source.display().to_string(),
                        line: None,
                        set_by: None,
                    }),
                    key: format!("boundary.{i}.part"),
                    problem: format!("there is no boundary part `{}`", one_line(bc.part.clone())),
                    fix: format!("use one of: {}", list_or_none(names)),
                });
            }
        }
        Ok(())
    }

    /// The boundary part names of a polygon domain (`None` for a mesh file).
    pub fn part_names(&self) -> Option<&[String]> {
        match &self.geometry {
            Geometry::Polygon { part_names, .. } => Some(part_names),
            Geometry::MeshFile(_) => None,
        }
    }

    /// The case written back as a complete TOML case file, every default explicit (for
    /// recording what ran). A mesh file path is written absolute so the text loads from anywhere.
    pub fn to_toml_string(&self) -> String {
        write::to_toml_string(self)
    }
}

pub(crate) fn list_or_none(names: &[String]) -> String {
    if names.is_empty() {
        "(none)".to_string()
    } else {
        names
            .iter()
            .map(|n| format!("`{}`", one_line(n.clone())))
            .collect::<Vec<_>>()
            .join(", ")
    }
}
