//! Serde mirror of the case file, decoded after the structural check; converted and validated
//! into the clean types in `validate`.

use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawCase {
    pub title: Option<String>,
    pub description: Option<String>,
    pub physics: Option<RawPhysics>,
    pub domain: Option<RawDomain>,
    pub mesh: Option<RawMesh>,
    pub material: RawMaterial,
    pub loads: Option<RawLoads>,
    #[serde(default)]
    pub boundary: Vec<RawBoundary>,
    pub exact: Option<RawExact>,
    pub time: Option<RawTime>,
    pub output: Option<RawOutput>,
    pub fluid: Option<RawFluid>,
    pub flow: Option<RawFlow>,
    #[serde(default)]
    pub well: Vec<RawWell>,
    #[serde(default)]
    pub fracture: Vec<RawFracture>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawFracture {
    pub name: String,
    /// Absent for a fracture that is a physical curve of a `mesh.file`.
    pub points: Option<Vec<[f64; 2]>>,
    pub aperture: f64,
    pub permeability: Option<RawValue>,
    pub normal_stiffness: Option<f64>,
    pub shear_stiffness: Option<f64>,
    pub biot_coefficient: Option<f64>,
    pub storage: Option<bool>,
    pub pressure: Option<f64>,
    pub contact_stiffness: Option<f64>,
    pub volume_change: Option<bool>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawPhysics {
    pub mechanics: Option<bool>,
    pub flow: Option<bool>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawDomain {
    pub vertices: Vec<[f64; 2]>,
    #[serde(default)]
    pub parts: std::collections::BTreeMap<String, Vec<i64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawMesh {
    pub size: Option<f64>,
    pub min_angle: Option<f64>,
    pub file: Option<String>,
    pub refine: Option<Vec<RawRefine>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRefine {
    pub point: [f64; 2],
    pub size: f64,
    pub radius: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawMaterial {
    pub young_modulus: Option<f64>,
    pub poisson_ratio: Option<f64>,
    pub density: Option<f64>,
    pub porosity: Option<f64>,
    pub biot_coefficient: Option<f64>,
    pub biot_modulus: Option<f64>,
    pub grain_bulk_modulus: Option<f64>,
    pub permeability: Option<RawPermeability>,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub(crate) enum RawPermeability {
    Isotropic(f64),
    Tensor([[f64; 2]; 2]),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawFluid {
    pub viscosity: f64,
    pub compressibility: Option<f64>,
    pub density: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawFlow {
    pub cell_centre: Option<String>,
    pub stabilization: Option<f64>,
    pub initial_pressure: Option<f64>,
    pub gravity: Option<bool>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawWell {
    pub name: String,
    pub point: [f64; 2],
    pub rate: Option<f64>,
    pub bottom_hole_pressure: Option<f64>,
    pub radius: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawLoads {
    pub gravity: Option<[f64; 2]>,
    pub body_force: Option<[f64; 2]>,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub(crate) enum RawValue {
    Number(f64),
    Text(String),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawBoundary {
    pub part: String,
    pub ux: Option<RawValue>,
    pub uy: Option<RawValue>,
    pub traction: Option<[f64; 2]>,
    pub displacement: Option<String>,
    pub pressure: Option<RawValue>,
    pub flux: Option<f64>,
    pub plate_force: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawExact {
    pub solution: String,
    pub amplitude: Option<f64>,
    pub load: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawTime {
    pub end: Option<f64>,
    pub steps: Option<i64>,
    pub first_step: Option<f64>,
    pub growth: Option<f64>,
    pub max_step: Option<f64>,
    pub output_times: Option<Vec<f64>>,
    pub adaptive: Option<bool>,
    pub dt_min: Option<f64>,
    pub dt_max: Option<f64>,
    pub grow: Option<f64>,
    pub cut: Option<f64>,
    pub easy_newton: Option<i64>,
    pub easy_krylov: Option<i64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawOutput {
    pub dir: Option<String>,
    pub vtu: Option<bool>,
    #[serde(default)]
    pub line: Vec<RawLine>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawLine {
    pub name: String,
    pub from: [f64; 2],
    pub to: [f64; 2],
    pub points: Option<i64>,
}
