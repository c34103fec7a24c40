//! Errors of mesh generation and mesh import.

use std::path::PathBuf;

/// Errors of mesh generation and mesh import. Messages say what is wrong and how to fix it.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    #[error("domain polygon has {0} vertices; at least 3 are needed")]
    TooFewVertices(usize),
    #[error("edge_parts has {got} entries but the polygon has {expected} edges (one part id per edge i: vertex i -> vertex i+1)")]
    EdgePartsLength { expected: usize, got: usize },
    #[error("polygon edge {edge} has part id {part} but only {num_parts} part names are given")]
    UnknownPart {
        edge: usize,
        part: u32,
        num_parts: usize,
    },
    #[error("{what} is not finite: {value}")]
    NotFinite { what: String, value: String },
    #[error("polygon vertices {i} and {j} coincide at ({x}, {y}); remove the repeated vertex")]
    RepeatedVertex { i: usize, j: usize, x: f64, y: f64 },
    #[error("domain polygon has zero area (all vertices on one line?)")]
    ZeroArea,
    #[error("domain polygon is self-intersecting: edge {e1} (({a1x},{a1y})-({b1x},{b1y})) {how} edge {e2} (({a2x},{a2y})-({b2x},{b2y})); list the vertices in order around the boundary")]
    SelfIntersecting {
        e1: usize,
        a1x: f64,
        a1y: f64,
        b1x: f64,
        b1y: f64,
        e2: usize,
        a2x: f64,
        a2y: f64,
        b2x: f64,
        b2y: f64,
        how: &'static str,
    },
    #[error("mesh size must be positive and finite, got {0}")]
    BadSize(f64),
    #[error("min_angle_deg must be in [0, 33] degrees (above about 30 the refinement may not terminate), got {0}")]
    BadAngle(f64),
    #[error("refine point {index}: {reason}")]
    BadSizePoint { index: usize, reason: String },
    #[error("extra segment {index} (({ax},{ay})-({bx},{by})): {reason}")]
    BadSegment {
        index: usize,
        ax: f64,
        ay: f64,
        bx: f64,
        by: f64,
        reason: String,
    },
    #[error("the requested sizes would create about {estimate:.3e} triangles (limit {limit:.1e}); increase `size` or the refine sizes")]
    TooManyCells { estimate: f64, limit: f64 },
    #[error("triangulation failed: {0}")]
    Triangulation(String),
    #[error("mesh refinement cannot finish near ({x}, {y}): {cause}; {fix}")]
    Refinement {
        x: f64,
        y: f64,
        cause: String,
        fix: String,
    },
    /// Refinement stuck at a point; [`mesh_polygon`](super::mesh_polygon) turns it into
    /// [`MeshError::Refinement`], naming the input feature responsible.
    #[error("internal mesher error at ({x}, {y}): {what}")]
    Stuck { x: f64, y: f64, what: String },
    #[error("internal mesher error: {0}")]
    Internal(String),
    #[error("{path}: cannot read file: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: not a valid Gmsh MSH 4.1 file: {msg}")]
    MshParse { path: PathBuf, msg: String },
    #[error("{path}: {msg}")]
    Msh { path: PathBuf, msg: String },
}
