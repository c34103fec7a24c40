//! Tests of the constrained Delaunay mesher.

use fracporo::mesh::mesher::{mesh_polygon, quality, MeshError, MeshSpec, SizePoint};
use fracporo::mesh::Mesh;
use std::collections::BTreeMap;

fn spec(vertices: Vec<[f64; 2]>, size: f64) -> MeshSpec {
    let n = vertices.len();
    MeshSpec {
        vertices,
        edge_parts: (0..n as u32).collect(),
        part_names: (0..n).map(|i| format!("edge{i}")).collect(),
        size,
        min_angle_deg: 28.0,
        refine: vec![],
        extra_segments: vec![],
    }
}

fn unit_square() -> Vec<[f64; 2]> {
    vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
}

/// Irregular 7-vertex polygon, listed clockwise (so the mesher must reorient it).
fn irregular_cw() -> Vec<[f64; 2]> {
    let mut v = vec![
        [0.0, 0.0],
        [1.2, -0.1],
        [1.5, 0.6],
        [0.9, 0.8],
        [1.0, 1.4],
        [0.1, 1.2],
        [-0.3, 0.5],
    ];
    v.reverse();
    v
}

fn l_shape() -> Vec<[f64; 2]> {
    vec![
        [0.0, 0.0],
        [2.0, 0.0],
        [2.0, 1.0],
        [1.0, 1.0],
        [1.0, 2.0],
        [0.0, 2.0],
    ]
}

fn poly_area(v: &[[f64; 2]]) -> f64 {
    let n = v.len();
    (0..n)
        .map(|i| v[i][0] * v[(i + 1) % n][1] - v[(i + 1) % n][0] * v[i][1])
        .sum::<f64>()
        .abs()
        * 0.5
}

fn area(m: &Mesh, c: usize) -> f64 {
    let x = m.cell_coords(c as u32);
    fracporo::geometry::signed_area(x[0], x[1], x[2])
}

fn dist_to_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let t = (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / (d[0] * d[0] + d[1] * d[1]))
        .clamp(0.0, 1.0);
    let q = [a[0] + t * d[0], a[1] + t * d[1]];
    ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt()
}

/// All the structural checks of a mesh of polygon `v` (in the spec's vertex order) with parts
/// `edge_parts[i] = i`.
fn check_mesh(m: &Mesh, v: &[[f64; 2]], min_angle: f64) {
    let q = quality(m);
    println!(
        "cells {} nodes {} min angle {:.3} deg, max angle {:.3}, max edge {:.4}",
        q.num_cells,
        m.num_nodes(),
        q.min_angle_deg,
        q.max_angle_deg,
        q.max_edge
    );
    assert!(
        q.min_angle_deg >= min_angle,
        "min angle {}",
        q.min_angle_deg
    );
    // Areas positive (CCW) and summing to the polygon area.
    let mut total = 0.0;
    for c in 0..m.num_cells() {
        let a = area(m, c);
        assert!(a > 0.0, "cell {c} has area {a}");
        total += a;
    }
    let pa = poly_area(v);
    assert!(
        ((total - pa) / pa).abs() < 1e-12,
        "area {total} vs polygon {pa}"
    );
    // Each boundary edge lies on the polygon edge its part names, and the domain is on its left.
    let n = v.len();
    let diag = 10.0;
    let mut covered = vec![0.0; n];
    for e in &m.boundary_edges {
        let i = e.part as usize;
        let (a, b) = (v[i], v[(i + 1) % n]);
        let p = m.points[e.nodes[0] as usize];
        let r = m.points[e.nodes[1] as usize];
        assert!(dist_to_segment(p, a, b) < 1e-12 * diag, "node off its edge");
        assert!(dist_to_segment(r, a, b) < 1e-12 * diag, "node off its edge");
        covered[i] += ((r[0] - p[0]).powi(2) + (r[1] - p[1]).powi(2)).sqrt();
        // The cell contains both nodes and the edge is CCW within it.
        let t = m.triangles[e.cell as usize];
        let k = t
            .iter()
            .position(|&x| x == e.nodes[0])
            .expect("cell has node");
        assert_eq!(
            t[(k + 1) % 3],
            e.nodes[1],
            "boundary edge not CCW in its cell"
        );
    }
    for i in 0..n {
        let (a, b) = (v[i], v[(i + 1) % n]);
        let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        assert!(
            (covered[i] - len).abs() < 1e-12 * len,
            "edge {i} covered {} of {len}",
            covered[i]
        );
    }
    // Edge-triangle incidence; Euler characteristic.
    let mut edges: BTreeMap<(u32, u32), usize> = BTreeMap::new();
    for t in &m.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *edges.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    let mut nb = 0;
    for (&e, &c) in &edges {
        assert!(c == 1 || c == 2, "edge {e:?} has {c} triangles");
        if c == 1 {
            nb += 1;
        }
    }
    assert_eq!(nb, m.boundary_edges.len());
    let euler = m.num_nodes() as i64 - edges.len() as i64 + m.num_cells() as i64;
    assert_eq!(euler, 1);
    // Every node used.
    let mut used = vec![false; m.num_nodes()];
    for t in &m.triangles {
        for &x in t {
            used[x as usize] = true;
        }
    }
    assert!(used.iter().all(|&u| u));
}

#[test]
fn unit_square_size_005() {
    let s = spec(unit_square(), 0.05);
    let m = mesh_polygon(&s).expect("mesh");
    check_mesh(&m, &s.vertices, 25.0);
    // Resolution: about sqrt(3)/4 h² per cell, so several hundred cells; edges not much longer than h.
    assert!(m.num_cells() > 400, "{} cells", m.num_cells());
    assert!(quality(&m).max_edge < 2.0 * 0.05);
}

#[test]
fn l_shape_size_005() {
    let s = spec(l_shape(), 0.05);
    let m = mesh_polygon(&s).expect("mesh");
    check_mesh(&m, &s.vertices, 25.0);
}

#[test]
fn irregular_clockwise_polygon() {
    let v = irregular_cw();
    let s = spec(v.clone(), 0.05);
    let m = mesh_polygon(&s).expect("mesh");
    check_mesh(&m, &v, 25.0);
}

#[test]
fn grading_makes_cells_smaller_near_the_point() {
    let mut s = spec(unit_square(), 0.1);
    s.refine.push(SizePoint {
        point: [0.2, 0.3],
        size: 0.01,
        radius: 0.05,
    });
    let m = mesh_polygon(&s).expect("mesh");
    check_mesh(&m, &s.vertices, 25.0);
    let (mut near, mut nn, mut far, mut nf) = (0.0, 0, 0.0, 0);
    for c in 0..m.num_cells() {
        let x = m.cell_coords(c as u32);
        let g = fracporo::geometry::centroid(&x);
        let d = ((g[0] - 0.2).powi(2) + (g[1] - 0.3).powi(2)).sqrt();
        if d < 0.05 {
            near += area(&m, c);
            nn += 1;
        } else if d > 0.5 {
            far += area(&m, c);
            nf += 1;
        }
    }
    let (near, far) = (near / nn as f64, far / nf as f64);
    println!("mean area near {near:.3e} ({nn} cells), far {far:.3e} ({nf} cells)");
    // Local area limit sqrt(3)/4 * 0.01^2 = 4.3e-5.
    assert!(near <= 4.4e-5, "near mean area {near}");
    assert!(far > 20.0 * near);
}

#[test]
fn deterministic() {
    let mut s = spec(l_shape(), 0.03);
    s.refine.push(SizePoint {
        point: [1.0, 1.0],
        size: 0.005,
        radius: 0.05,
    });
    s.extra_segments.push([[0.2, 0.2], [1.5, 0.7]]);
    let a = mesh_polygon(&s).expect("mesh");
    let b = mesh_polygon(&s).expect("mesh");
    assert_eq!(a.triangles, b.triangles);
    assert_eq!(a.boundary_edges, b.boundary_edges);
    assert_eq!(a.constraint_edges, b.constraint_edges);
    assert_eq!(a.points.len(), b.points.len());
    for (p, q) in a.points.iter().zip(&b.points) {
        assert_eq!(p[0].to_bits(), q[0].to_bits());
        assert_eq!(p[1].to_bits(), q[1].to_bits());
    }
}

fn err_of(s: &MeshSpec) -> String {
    match mesh_polygon(s) {
        Ok(_) => panic!("expected an error"),
        Err(e) => {
            let m = e.to_string();
            println!("{m}");
            m
        }
    }
}

#[test]
fn bow_tie_is_rejected_naming_the_edges() {
    let s = spec(vec![[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]], 0.1);
    let e = mesh_polygon(&s).unwrap_err();
    assert!(matches!(e, MeshError::SelfIntersecting { .. }));
    let m = e.to_string();
    println!("{m}");
    assert!(m.contains("self-intersecting"));
    assert!(m.contains("edge 0") && m.contains("edge 2"), "{m}");
}

#[test]
fn bad_sizes_and_vertex_counts_are_rejected() {
    assert!(err_of(&spec(unit_square(), 0.0)).contains("size"));
    assert!(err_of(&spec(unit_square(), f64::NAN)).contains("size"));
    assert!(err_of(&spec(unit_square(), -1.0)).contains("size"));
    assert!(err_of(&spec(vec![[0.0, 0.0], [1.0, 0.0]], 0.1)).contains("at least 3"));
    assert!(err_of(&spec(vec![[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]], 0.1)).contains("zero area"));
    let m = err_of(&spec(
        vec![[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
        0.1,
    ));
    assert!(m.contains("coincide"));
    let mut s = spec(unit_square(), 0.1);
    s.edge_parts.pop();
    assert!(err_of(&s).contains("edge_parts"));
    let mut s = spec(unit_square(), 0.1);
    s.edge_parts[2] = 9;
    assert!(err_of(&s).contains("part id 9"));
    let mut s = spec(unit_square(), 0.1);
    s.min_angle_deg = 45.0;
    assert!(err_of(&s).contains("min_angle_deg"));
    let mut s = spec(unit_square(), 1e-7);
    s.min_angle_deg = 28.0;
    assert!(err_of(&s).contains("triangles"));
    let mut s = spec(unit_square(), 0.1);
    s.refine.push(SizePoint {
        point: [0.5, 0.5],
        size: 0.0,
        radius: 0.1,
    });
    assert!(err_of(&s).contains("refine point 0"));
    let mut s = spec(unit_square(), 0.1);
    s.extra_segments.push([[0.5, 0.5], [1.5, 0.5]]);
    assert!(err_of(&s).contains("extra segment 0"));
}

#[test]
fn interior_segment_becomes_a_chain_of_edges() {
    let mut s = spec(unit_square(), 0.05);
    let (a, b) = ([0.2, 0.3], [0.8, 0.6]);
    s.extra_segments.push([a, b]);
    let m = mesh_polygon(&s).expect("mesh");
    check_mesh(&m, &s.vertices, 25.0);
    let mut edges = std::collections::BTreeSet::new();
    for t in &m.triangles {
        for k in 0..3 {
            let (p, q) = (t[k], t[(k + 1) % 3]);
            edges.insert((p.min(q), p.max(q)));
        }
    }
    let ce = &m.constraint_edges;
    assert!(ce.len() >= 10, "{} pieces", ce.len());
    let mut total = 0.0;
    for (i, &(e, seg)) in ce.iter().enumerate() {
        assert_eq!(seg, 0);
        assert!(
            edges.contains(&(e[0].min(e[1]), e[0].max(e[1]))),
            "not a mesh edge"
        );
        if i > 0 {
            assert_eq!(ce[i - 1].0[1], e[0], "pieces not chained");
        }
        for &n in &e {
            let p = m.points[n as usize];
            assert!(dist_to_segment(p, a, b) < 1e-14, "node off the segment");
        }
        let (p, q) = (m.points[e[0] as usize], m.points[e[1] as usize]);
        total += ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2)).sqrt();
    }
    assert_eq!(m.points[ce[0].0[0] as usize], a);
    assert_eq!(m.points[ce[ce.len() - 1].0[1] as usize], b);
    let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
    assert!((total - len).abs() < 1e-12);
}

#[test]
fn crossing_and_boundary_touching_segments() {
    let mut s = spec(unit_square(), 0.05);
    // An X junction, a T junction, and a segment reaching the boundary.
    s.extra_segments.push([[0.2, 0.2], [0.8, 0.8]]);
    s.extra_segments.push([[0.2, 0.8], [0.8, 0.2]]);
    s.extra_segments.push([[0.5, 0.5], [0.5, 1.0]]);
    s.extra_segments.push([[0.1, 0.5], [0.3, 0.5]]);
    let m = mesh_polygon(&s).expect("mesh");
    check_mesh(&m, &s.vertices, 20.0);
    for k in 0..4u32 {
        let seg = s.extra_segments[k as usize];
        let pieces: Vec<_> = m.constraint_edges.iter().filter(|e| e.1 == k).collect();
        assert!(!pieces.is_empty());
        for (e, _) in pieces {
            for &n in e {
                assert!(dist_to_segment(m.points[n as usize], seg[0], seg[1]) < 1e-12);
            }
        }
    }
    // The centre is one node shared by the four chains (X + T junction).
    let centre = m
        .points
        .iter()
        .position(|p| (p[0] - 0.5).abs() < 1e-12 && (p[1] - 0.5).abs() < 1e-12)
        .expect("junction node");
    let at_centre = m
        .constraint_edges
        .iter()
        .filter(|(e, _)| e.contains(&(centre as u32)))
        .count();
    assert_eq!(at_centre, 5);
}

/// Speed probe, not a correctness test: `cargo test --release --test mesh_mesher -- --ignored
/// --nocapture speed` prints the time to mesh the unit square into about 2.3 million triangles
/// (measured: ~7.5 s release), with and without interior segments, and a graded L-shape.
#[test]
#[ignore]
fn speed_two_million_cells() {
    for (size, label) in [(0.00125, "no grading"), (0.00125, "with segments")] {
        let mut s = spec(unit_square(), size);
        if label == "with segments" {
            s.extra_segments.push([[0.1, 0.1], [0.9, 0.7]]);
            s.extra_segments.push([[0.1, 0.9], [0.8, 0.2]]);
        }
        let t = std::time::Instant::now();
        let m = mesh_polygon(&s).expect("mesh");
        let dt = t.elapsed().as_secs_f64();
        let q = quality(&m);
        println!(
            "{label}: {} cells, {} nodes in {dt:.2} s; min angle {:.3}",
            m.num_cells(),
            m.num_nodes(),
            q.min_angle_deg
        );
    }
    let mut s = spec(l_shape(), 0.01);
    s.refine.push(SizePoint {
        point: [1.0, 1.0],
        size: 0.0005,
        radius: 0.05,
    });
    let t = std::time::Instant::now();
    let m = mesh_polygon(&s).expect("mesh");
    println!(
        "graded L: {} cells in {:.2} s; min angle {:.3}",
        m.num_cells(),
        t.elapsed().as_secs_f64(),
        quality(&m).min_angle_deg
    );
}

/// Issue 26: a fracture in a domain that is not an axis-parallel rectangle (a square with one
/// corner moved, the same square rotated by 30 degrees, random quadrilaterals) meshes with every
/// angle at or above the limit.
#[test]
fn fracture_in_skewed_and_rotated_domains() {
    let skew = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.2], [0.0, 1.0]];
    let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
    let rot = |p: [f64; 2]| [c * p[0] - s * p[1], s * p[0] + c * p[1]];
    let mut domains = vec![
        (skew.clone(), [[0.3, 0.5], [0.7, 0.5]]),
        (
            skew.iter().map(|&p| rot(p)).collect(),
            [rot([0.3, 0.5]), rot([0.7, 0.5])],
        ),
    ];
    // Quadrilaterals with corners jittered around the unit square.
    let mut x = 12345u64;
    let mut rnd = || {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..12 {
        let mut q: Vec<[f64; 2]> = unit_square();
        for p in q.iter_mut() {
            p[0] += 0.3 * (rnd() - 0.5);
            p[1] += 0.3 * (rnd() - 0.5);
        }
        domains.push((q, [[0.3, 0.5], [0.7, 0.5]]));
    }
    for min_angle in [20.0, 28.0] {
        for (v, f) in &domains {
            let mut sp = spec(v.clone(), 0.1);
            sp.min_angle_deg = min_angle;
            sp.extra_segments = vec![*f];
            let m = mesh_polygon(&sp).unwrap_or_else(|e| panic!("{v:?}: {e}"));
            check_mesh(&m, v, min_angle);
            assert!(!m.constraint_edges.is_empty());
        }
    }
}

/// A fracture tip 1e-9 m from another fracture: it meshes (graded down to the gap), or the
/// refusal is one line naming both fractures.
#[test]
fn near_touching_fractures_mesh_or_are_refused_naming_them() {
    let mut s = spec(unit_square(), 0.1);
    s.extra_segments = vec![[[0.2, 0.5], [0.8, 0.5]], [[0.5, 0.5 + 1e-9], [0.5, 0.9]]];
    match mesh_polygon(&s) {
        Ok(m) => {
            check_mesh(&m, &unit_square(), 28.0);
            assert!(m.constraint_edges.iter().any(|e| e.1 == 1));
        }
        Err(e) => {
            let e = e.to_string();
            assert!(!e.contains('\n'), "{e}");
            assert!(
                e.contains("extra segment 0") && e.contains("extra segment 1"),
                "{e}"
            );
        }
    }
}
