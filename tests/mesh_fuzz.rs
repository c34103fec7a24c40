//! Mesher fuzz: random simple polygons (3 to 40 vertices, convex and not, stretched, rotated,
//! scaled from 1e-3 to 1e4 m, shifted up to 1e6 m) with 0 to 30 random fractures (free, touching
//! the boundary, T junctions, crossings, near-parallel crossings down to 1 degree), from fixed
//! seeds. Each domain either meshes (and the mesh is checked: angles, conformity, Euler
//! characteristic, boundary edges on the polygon, fractures as chains of mesh edges) or is refused
//! with a one-line message that names the input feature responsible.
//!
//! `cargo test --release --test mesh_fuzz` runs 600 domains; the ignored test runs 20,000 and
//! prints the counts and the worst cases.

use fracporo::mesh::mesher::{mesh_polygon_with_angles, Feature, InputAngle, MeshSpec};
use fracporo::mesh::Mesh;
use std::collections::{BTreeMap, HashMap};
use std::time::Instant;

/// SplitMix64: a small deterministic generator.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    fn int(&mut self, lo: usize, hi_incl: usize) -> usize {
        lo + (self.next() % (hi_incl - lo + 1) as u64) as usize
    }
}

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}
fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}
fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = sub(a, b);
    (d[0] * d[0] + d[1] * d[1]).sqrt()
}
fn lerp(a: [f64; 2], b: [f64; 2], t: f64) -> [f64; 2] {
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
}
fn dist_to_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = sub(b, a);
    let t = (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / (d[0] * d[0] + d[1] * d[1]))
        .clamp(0.0, 1.0);
    dist(p, lerp(a, b, t))
}
fn point_in_polygon(p: [f64; 2], v: &[[f64; 2]]) -> bool {
    let mut inside = false;
    let n = v.len();
    for i in 0..n {
        let (a, b) = (v[i], v[(i + 1) % n]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            if p[0] < x {
                inside = !inside;
            }
        }
    }
    inside
}
/// Whether the open segments (a, b) and (c, d) cross properly.
fn crosses(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let o1 = cross(sub(b, a), sub(c, a));
    let o2 = cross(sub(b, a), sub(d, a));
    let o3 = cross(sub(d, c), sub(a, c));
    let o4 = cross(sub(d, c), sub(b, c));
    o1 * o2 < 0.0 && o3 * o4 < 0.0
}

/// One random domain: polygon (in spec order), fractures, mesh size, min angle.
struct Domain {
    spec: MeshSpec,
    diam: f64,
}

fn polygon(rng: &mut Rng) -> Vec<[f64; 2]> {
    let n = rng.int(3, 40);
    let convex = rng.unit() < 0.3;
    // Sorted angles with a minimum gap, radii 1 (convex) or random (star-shaped).
    let gap = std::f64::consts::TAU / (3.0 * n as f64);
    let free = std::f64::consts::TAU - gap * n as f64;
    let mut cuts: Vec<f64> = (0..n).map(|_| rng.unit() * free).collect();
    cuts.sort_by(f64::total_cmp);
    let (sx, sy) = (1.0, rng.range(0.3, 1.0));
    let (rot, scale) = (
        rng.range(0.0, std::f64::consts::TAU),
        10f64.powf(rng.range(-3.0, 4.0)),
    );
    let shift = if rng.unit() < 0.5 {
        [rng.range(-1e6, 1e6), rng.range(-1e6, 1e6)]
    } else {
        [0.0, 0.0]
    };
    let (c, s) = (rot.cos(), rot.sin());
    let mut v: Vec<[f64; 2]> = cuts
        .iter()
        .enumerate()
        .map(|(k, &t)| {
            let a = t + gap * k as f64;
            let r = if convex { 1.0 } else { rng.range(0.35, 1.0) };
            let (x, y) = (r * a.cos() * sx, r * a.sin() * sy);
            [
                shift[0] + scale * (c * x - s * y),
                shift[1] + scale * (s * x + c * y),
            ]
        })
        .collect();
    if rng.unit() < 0.5 {
        v.reverse(); // clockwise
    }
    v
}

fn inside_point(rng: &mut Rng, v: &[[f64; 2]]) -> [f64; 2] {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in v {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    loop {
        let p = [rng.range(lo[0], hi[0]), rng.range(lo[1], hi[1])];
        if point_in_polygon(p, v) {
            return p;
        }
    }
}

/// Whether segment (p, q) stays inside the polygon: no proper crossing of a polygon edge, and
/// points along it inside (or, for an end point chosen on the boundary, on it).
fn segment_inside(p: [f64; 2], q: [f64; 2], v: &[[f64; 2]]) -> bool {
    let n = v.len();
    if (0..n).any(|i| crosses(p, q, v[i], v[(i + 1) % n])) {
        return false;
    }
    (1..16).all(|k| point_in_polygon(lerp(p, q, k as f64 / 16.0), v))
}

fn fractures(rng: &mut Rng, v: &[[f64; 2]], diam: f64) -> Vec<[[f64; 2]; 2]> {
    // 0 to 30 fractures, fewer more often (each near-parallel crossing grades the mesh down).
    let nf = if rng.unit() < 0.15 {
        0
    } else {
        (30.0 * rng.unit().powi(2)).ceil() as usize
    };
    let n = v.len();
    let mut out: Vec<[[f64; 2]; 2]> = Vec::new();
    for _ in 0..nf {
        for _attempt in 0..20 {
            // 0 free, 1 touching the boundary, 2 T junction, 3 near-parallel crossing.
            let kind = [0, 0, 0, 1, 1, 2, 2, 3][rng.int(0, 7)];
            let len = diam * rng.range(0.05, 0.6);
            let (p, q) = match kind {
                // Touching the boundary: one end on a polygon edge, going inward.
                1 => {
                    let i = rng.int(0, n - 1);
                    let (a, b) = (v[i], v[(i + 1) % n]);
                    let p = lerp(a, b, rng.range(0.1, 0.9));
                    (p, inside_point(rng, v))
                }
                // T junction or near-parallel crossing on an existing fracture.
                2 | 3 if !out.is_empty() => {
                    let f = out[rng.int(0, out.len() - 1)];
                    let m = lerp(f[0], f[1], rng.range(0.15, 0.85));
                    let dir = sub(f[1], f[0]);
                    let base = dir[1].atan2(dir[0]);
                    if kind == 2 {
                        let a = base + rng.range(0.2, std::f64::consts::PI - 0.2);
                        (m, [m[0] + len * a.cos(), m[1] + len * a.sin()])
                    } else {
                        let da = rng.range(1.0, 6.0).to_radians()
                            * if rng.unit() < 0.5 { 1.0 } else { -1.0 };
                        let a = base + da;
                        let (l0, l1) = (len * rng.range(0.2, 0.8), len * rng.range(0.2, 0.8));
                        (
                            [m[0] - l0 * a.cos(), m[1] - l0 * a.sin()],
                            [m[0] + l1 * a.cos(), m[1] + l1 * a.sin()],
                        )
                    }
                }
                // Free (may cross others).
                _ => {
                    let p = inside_point(rng, v);
                    let a = rng.range(0.0, std::f64::consts::TAU);
                    (p, [p[0] + len * a.cos(), p[1] + len * a.sin()])
                }
            };
            if dist(p, q) > 1e-3 * diam && segment_inside(p, q, v) {
                out.push([p, q]);
                break;
            }
        }
    }
    out
}

fn domain(seed: u64) -> Domain {
    let mut rng = Rng(seed.wrapping_mul(0x2545_F491_4F6C_DD1D) ^ 0x5DEE_CE66);
    let v = polygon(&mut rng);
    let n = v.len();
    let mut diam: f64 = 0.0;
    for a in &v {
        for b in &v {
            diam = diam.max(dist(*a, *b));
        }
    }
    let segs = fractures(&mut rng, &v, diam);
    let size = diam / rng.range(4.0, 12.0);
    let min_angle = [20.0, 25.0, 28.0, 30.0][rng.int(0, 3)];
    Domain {
        spec: MeshSpec {
            vertices: v,
            edge_parts: (0..n as u32).collect(),
            part_names: (0..n).map(|i| format!("e{i}")).collect(),
            size,
            min_angle_deg: min_angle,
            refine: Vec::new(),
            extra_segments: segs,
        },
        diam,
    }
}

/// The two input lines of a feature.
fn feature_segment(spec: &MeshSpec, f: Feature) -> [[f64; 2]; 2] {
    let n = spec.vertices.len();
    match f {
        Feature::Boundary(i) => [spec.vertices[i], spec.vertices[(i + 1) % n]],
        Feature::Segment(k) => spec.extra_segments[k],
    }
}

/// Whether the small angles of triangle `t` are explained by a reported input angle: two of its
/// corners lie on the two features of that angle.
fn forced(spec: &MeshSpec, x: &[[f64; 2]; 3], angles: &[InputAngle], tol: f64) -> bool {
    angles.iter().any(|a| {
        let [s0, s1] = a.between.map(|f| feature_segment(spec, f));
        let on0: Vec<bool> = x
            .iter()
            .map(|&p| dist_to_segment(p, s0[0], s0[1]) <= tol)
            .collect();
        let on1: Vec<bool> = x
            .iter()
            .map(|&p| dist_to_segment(p, s1[0], s1[1]) <= tol)
            .collect();
        (0..3).any(|i| (0..3).any(|j| i != j && on0[i] && on1[j]))
    })
}

fn corner_angles(x: &[[f64; 2]; 3]) -> [f64; 3] {
    let mut out = [0.0; 3];
    for i in 0..3 {
        let (a, b, c) = (x[i], x[(i + 1) % 3], x[(i + 2) % 3]);
        let (u, w) = (sub(b, a), sub(c, a));
        out[i] = cross(u, w)
            .abs()
            .atan2(u[0] * w[0] + u[1] * w[1])
            .to_degrees();
    }
    out
}

/// Every check of a mesh of `spec`; returns the smallest angle not forced by the input.
fn check(d: &Domain, m: &Mesh, angles: &[InputAngle]) -> Result<f64, String> {
    let spec = &d.spec;
    let v = &spec.vertices;
    let scale = v
        .iter()
        .fold(0.0f64, |s, p| s.max(p[0].abs()).max(p[1].abs()));
    let tol = 1e-9 * d.diam + 1e-13 * scale;
    let n = v.len();
    let mut free_min = f64::INFINITY;
    for (c, t) in m.triangles.iter().enumerate() {
        let x = t.map(|k| m.points[k as usize]);
        if cross(sub(x[1], x[0]), sub(x[2], x[0])) <= 0.0 {
            return Err(format!("cell {c} is not counter-clockwise"));
        }
        let amin = corner_angles(&x).into_iter().fold(f64::INFINITY, f64::min);
        if amin < spec.min_angle_deg - 1e-6 && !forced(spec, &x, angles, tol) {
            return Err(format!(
                "cell {c} at ({}, {}) has an angle of {amin:.3} deg < {} not forced by the input",
                x[0][0], x[0][1], spec.min_angle_deg
            ));
        }
        if !forced(spec, &x, angles, tol) {
            free_min = free_min.min(amin);
        }
    }
    // Conformity: each edge in 1 or 2 triangles; Euler characteristic 1.
    let mut edges: BTreeMap<(u32, u32), usize> = BTreeMap::new();
    for t in &m.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *edges.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    let mut open = 0;
    for (&e, &c) in &edges {
        match c {
            1 => open += 1,
            2 => {}
            _ => return Err(format!("edge {e:?} is shared by {c} triangles")),
        }
    }
    if open != m.boundary_edges.len() {
        return Err(format!(
            "{open} edges with one triangle but {} boundary edges",
            m.boundary_edges.len()
        ));
    }
    let euler = m.num_nodes() as i64 - edges.len() as i64 + m.num_cells() as i64;
    if euler != 1 {
        return Err(format!("V - E + F = {euler}, not 1"));
    }
    // Boundary edges on their polygon edge, covering it.
    let mut covered = vec![0.0; n];
    for e in &m.boundary_edges {
        let i = e.part as usize;
        let (a, b) = (v[i], v[(i + 1) % n]);
        let (p, q) = (m.points[e.nodes[0] as usize], m.points[e.nodes[1] as usize]);
        if dist_to_segment(p, a, b) > tol || dist_to_segment(q, a, b) > tol {
            return Err(format!("boundary edge off polygon edge {i}"));
        }
        covered[i] += dist(p, q);
    }
    for i in 0..n {
        let len = dist(v[i], v[(i + 1) % n]);
        if (covered[i] - len).abs() > 1e-9 * len + 4.0 * tol {
            return Err(format!("polygon edge {i} covered {} of {len}", covered[i]));
        }
    }
    // Every fracture a chain of mesh edges from its first to its second point.
    let mut by_seg: HashMap<u32, Vec<[u32; 2]>> = HashMap::new();
    for &(e, k) in &m.constraint_edges {
        by_seg.entry(k).or_default().push(e);
    }
    for (k, s) in spec.extra_segments.iter().enumerate() {
        let pieces = by_seg.remove(&(k as u32)).unwrap_or_default();
        let (Some(first), Some(last)) = (pieces.first(), pieces.last()) else {
            return Err(format!("segment {k} has no mesh edges"));
        };
        if dist(m.points[first[0] as usize], s[0]) > tol
            || dist(m.points[last[1] as usize], s[1]) > tol
        {
            return Err(format!("segment {k}: chain does not run end to end"));
        }
        let mut len = 0.0;
        for (w, e) in pieces.iter().enumerate() {
            if w > 0 && pieces[w - 1][1] != e[0] {
                return Err(format!("segment {k}: chain broken at piece {w}"));
            }
            let (p, q) = (m.points[e[0] as usize], m.points[e[1] as usize]);
            if dist_to_segment(p, s[0], s[1]) > tol || dist_to_segment(q, s[0], s[1]) > tol {
                return Err(format!("segment {k}: piece {w} off the segment"));
            }
            if !edges.contains_key(&(e[0].min(e[1]), e[0].max(e[1]))) {
                return Err(format!("segment {k}: piece {w} is not a mesh edge"));
            }
            len += dist(p, q);
        }
        if (len - dist(s[0], s[1])).abs() > 1e-9 * dist(s[0], s[1]) + pieces.len() as f64 * tol {
            return Err(format!(
                "segment {k}: chain length {len} differs from {}",
                dist(s[0], s[1])
            ));
        }
    }
    Ok(free_min)
}

/// A refusal must be one line and name an input feature (an edge, segment or vertex with its
/// index, or a coordinate).
fn refusal_reason(msg: &str) -> Result<String, String> {
    if msg.contains('\n') {
        return Err(format!("multi-line message: {msg}"));
    }
    let names_feature = ["segment ", "edge ", "vertex ", "vertices "]
        .iter()
        .any(|w| msg.contains(w))
        && msg.contains('(');
    if !names_feature {
        return Err(format!("message names no input feature: {msg}"));
    }
    // Reason: the message with its numbers left out, so that counts group similar refusals.
    let mut r = String::new();
    for w in msg.split_whitespace() {
        if !w.contains(|c: char| c.is_ascii_digit()) {
            r.push_str(w);
            r.push(' ');
        }
    }
    Ok(r.trim().to_string())
}

#[derive(Default)]
struct Tally {
    meshed: usize,
    /// Count and first seed per reason.
    refused: BTreeMap<String, (usize, u64)>,
    failures: Vec<String>,
    worst_angle: (f64, u64),
    slowest: (f64, u64, usize),
    cells: usize,
}

fn run(seeds: std::ops::Range<u64>) -> Tally {
    let mut t = Tally {
        worst_angle: (f64::INFINITY, 0),
        ..Default::default()
    };
    for seed in seeds {
        let d = domain(seed);
        let t0 = Instant::now();
        let res = mesh_polygon_with_angles(&d.spec);
        let secs = t0.elapsed().as_secs_f64();
        match res {
            Ok((m, angles)) => {
                if secs > t.slowest.0 {
                    t.slowest = (secs, seed, m.num_cells());
                }
                t.cells += m.num_cells();
                match check(&d, &m, &angles) {
                    Ok(a) => {
                        t.meshed += 1;
                        if a < t.worst_angle.0 {
                            t.worst_angle = (a, seed);
                        }
                    }
                    Err(e) => t.failures.push(format!("seed {seed}: {e}")),
                }
            }
            Err(e) => match refusal_reason(&e.to_string()) {
                Ok(r) => t.refused.entry(r).or_insert((0, seed)).0 += 1,
                Err(e) => t.failures.push(format!("seed {seed}: {e}")),
            },
        }
    }
    t
}

fn report(t: &Tally) {
    println!(
        "meshed {} ({} cells in all), refused {}, failures {}",
        t.meshed,
        t.cells,
        t.refused.values().map(|r| r.0).sum::<usize>(),
        t.failures.len()
    );
    for (r, (c, seed)) in &t.refused {
        println!("  refused {c} (first seed {seed}): {r}");
    }
    println!(
        "smallest angle not forced by the input {:.3} deg (seed {}); slowest {:.3} s (seed {}, {} cells)",
        t.worst_angle.0, t.worst_angle.1, t.slowest.0, t.slowest.1, t.slowest.2
    );
    for f in t.failures.iter().take(20) {
        println!("  FAIL {f}");
    }
}

/// One domain in detail: `SEED=N cargo test --release --test mesh_fuzz one_seed -- --ignored --nocapture`.
#[test]
#[ignore = "needs SEED"]
fn one_seed() {
    let seed: u64 = std::env::var("SEED").map_or(0, |s| s.parse().expect("SEED is a number"));
    let d = domain(seed);
    println!(
        "n {} segs {} size {} min_angle {} diam {}",
        d.spec.vertices.len(),
        d.spec.extra_segments.len(),
        d.spec.size,
        d.spec.min_angle_deg,
        d.diam
    );
    println!("{:?}", d.spec.vertices);
    println!("{:?}", d.spec.extra_segments);
    match mesh_polygon_with_angles(&d.spec) {
        Ok((m, a)) => {
            println!("cells {} angles {:?}", m.num_cells(), a);
            println!("{:?}", check(&d, &m, &a));
        }
        Err(e) => println!("ERR {e}"),
    }
}

#[test]
fn fuzz_600_domains() {
    let t = run(0..600);
    report(&t);
    assert!(t.failures.is_empty(), "{} failures", t.failures.len());
    // Most random domains mesh; refusals are for genuinely tiny input features.
    assert!(t.meshed >= 500, "only {} of 600 meshed", t.meshed);
}

#[test]
#[ignore = "20,000 domains, about 20 minutes"]
fn fuzz_20000_domains() {
    let t = run(1_000_000..1_020_000);
    report(&t);
    assert!(t.failures.is_empty(), "{} failures", t.failures.len());
}
