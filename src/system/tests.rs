//! Tests of the whole residual and Jacobian on a small scene (and the scene they share).

use super::*;
use crate::dof::{DofMap, Fields};
use crate::mesh::BoundaryEdge;
use crate::partition::Partition;
use crate::physics::flow::{build_tpfa, CellCentre};
use crate::physics::mechanics;

/// A small irregular mesh of 6 nodes and 4 triangles with all boundary edges tagged (part 0 =
/// bottom edges, part 1 = the rest).
#[allow(clippy::field_reassign_with_default)]
pub(super) fn small_mesh() -> Mesh {
    let mut mesh = Mesh::default();
    mesh.points = vec![
        [0.0, 0.0],
        [1.0, 0.1],
        [2.1, 0.0],
        [0.1, 1.0],
        [1.2, 0.9],
        [2.0, 1.1],
    ];
    mesh.triangles = vec![[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]];
    let be = |a, b, part, cell| BoundaryEdge {
        nodes: [a, b],
        part,
        cell,
    };
    mesh.boundary_edges = vec![
        be(0, 1, 0, 0),
        be(1, 2, 0, 2),
        be(2, 5, 1, 2),
        be(5, 4, 1, 3),
        be(4, 3, 1, 1),
        be(3, 0, 1, 1),
    ];
    mesh.part_names = vec!["bottom".into(), "rest".into()];
    mesh
}

pub(super) fn system(
    mesh: &Mesh,
    dofs: &DofMap,
    part: &Partition,
    mech_on: bool,
    flow_on: bool,
) -> System<'static> {
    // The test leaks the mesh-borrowing pieces for a 'static system; fine in a test.
    let mesh: &'static Mesh = Box::leak(Box::new(mesh.clone()));
    let dofs: &'static DofMap = Box::leak(Box::new(dofs.clone()));
    let mech = mech_on.then(|| {
        let mut dirichlet = vec![None; 12];
        dirichlet[0] = Some(0.0);
        dirichlet[1] = Some(0.0);
        dirichlet[3] = Some(1e-3);
        MechanicsData {
            d: mechanics::plane_strain_d(2e9, 0.3),
            body_force: BodyForce::Field(Box::new(|x, t| [1e4 * x[1] + t, -2e4 + 3e3 * x[0]])),
            tractions: vec![(3, [1e5, -2e5])],
            dirichlet,
            dirichlet_exact: vec![false; 12],
            point_forces: vec![],
        }
    });
    let flow = flow_on.then(|| {
        let k = [[2e-12, 3e-13], [3e-13, 1e-12]];
        let mut tpfa = build_tpfa(mesh, &|_| k, CellCentre::Centroid).unwrap();
        // Flow-only: one fracture cell on the interior edge 1-4, reaching the bottom at node 1.
        let fractures = (!mech_on).then(|| {
            let props = [crate::physics::flow::dfm::FractureProps {
                aperture: 1e-3,
                permeability: 1e-8,
            }];
            let dfm =
                crate::physics::flow::dfm::build_dfm(mesh, &tpfa, &|_| k, &[([1, 4], 0)], &props)
                    .unwrap();
            tpfa.faces = dfm.matrix_faces.clone();
            FractureFlow {
                dfm,
                wells: vec![
                    (0, WellKind::Rate(1e-7)),
                    (
                        0,
                        WellKind::Pressure {
                            pressure: 2.5e5,
                            index: 7e-10,
                        },
                    ),
                ],
                storage: vec![1e-12],
                well_names: vec!["rate".into(), "bhp".into()],
                boundary: vec![(0, 2e-9, 1.5e5, mesh.points[1])],
                owner: vec![0],
            }
        });
        let nf = tpfa.faces.len();
        let nb = tpfa.boundary_faces.len();
        let mut bc_pressure = vec![None; nb];
        bc_pressure[0] = Some(1e5);
        let mut bc_flux = vec![None; nb];
        bc_flux[2] = Some(1e-6);
        FlowData {
            tpfa,
            mobility: 1e3,
            inv_biot_modulus: 1e-9,
            biot_coefficient: if mech_on { 0.8 } else { 0.0 },
            fluid_density: 1000.0,
            gravity: [0.0, -9.81],
            initial_pressure: 2e5,
            bc_pressure,
            bc_flux,
            bc_pressure_field: None,
            bc_pressure_exact: vec![],
            source: Some(Box::new(|x, t| 1e-6 * (x[0] + t))),
            wells: vec![
                WellData {
                    cell: 1,
                    kind: WellKind::Rate(1e-5),
                },
                WellData {
                    cell: 3,
                    kind: WellKind::Pressure {
                        pressure: 3e5,
                        index: 2e-12,
                    },
                },
            ],
            row_scale: if mech_on { 3e9 } else { 1.0 },
            stabilization: (0..nf).map(|i| 1e-11 * (1.0 + i as f64)).collect(),
            fractures,
        }
    });
    System::new(mesh, dofs, part, 0, mech, flow)
}

/// Every block of the Jacobian (u-u, u-p, p-u, p-p) against central finite differences of the
/// residual, for an undrained (dt = 0) and a regular step, for each choice of physics.
#[test]
#[allow(clippy::needless_range_loop)]
fn jacobian_matches_finite_differences_in_every_block() {
    let mesh = small_mesh();
    let part = Partition::from_cell_owner(&mesh, 1, vec![0; 4]);
    for (mech_on, flow_on) in [(true, false), (false, true), (true, true)] {
        let fracture_owner: &[u32] = if flow_on && !mech_on { &[0] } else { &[] };
        let dofs = DofMap::with_fractures(
            &part,
            Fields {
                displacement: mech_on,
                pressure: flow_on,
            },
            &[],
            fracture_owner,
        );
        let sys = system(&mesh, &dofs, &part, mech_on, flow_on);
        let n = dofs.global_size();
        let slots = sys.layout.global.clone();
        let is_p = |g: usize| flow_on && g >= dofs.p_range(0).0;
        // Values of a realistic size per field.
        let x0: Vec<f64> = slots
            .iter()
            .enumerate()
            .map(|(i, &g)| {
                if is_p(g as usize) {
                    2e5 + 1e4 * ((i * 7 % 5) as f64)
                } else {
                    1e-4 * ((i * 3 % 7) as f64 - 3.0)
                }
            })
            .collect();
        let xold: Vec<f64> = x0
            .iter()
            .enumerate()
            .map(|(i, v)| v * (0.9 + 0.01 * i as f64))
            .collect();
        for dt in [0.0, 10.0] {
            let step = StepInfo { dt, time: 1.0 + dt };
            let mut jac = DenseSink::new_matrix(n);
            sys.jacobian(&x0, step, &mut jac);
            let res = |x: &[f64]| {
                let mut r = DenseSink::new_vector(n);
                sys.residual(x, &xold, step, &mut r).unwrap();
                r.data
            };
            let dir = sys.mech.as_ref().map(|m| m.dirichlet.clone());
            let is_dirichlet = |g: usize| -> bool {
                match &dir {
                    Some(d) => (0..6u32).any(|v| {
                        (0..2)
                            .any(|c| dofs.u(v, c) as usize == g && d[2 * v as usize + c].is_some())
                    }),
                    None => false,
                }
            };
            // Finite-difference Jacobian, then each block compared relative to its own largest entry.
            let mut fdj = vec![vec![0.0; n]; n];
            for (s, &g) in slots.iter().enumerate() {
                let g = g as usize;
                let h = 1e-6 * x0[s].abs().max(if is_p(g) { 1e3 } else { 1e-4 });
                let mut xp = x0.clone();
                let mut xm = x0.clone();
                xp[s] += h;
                xm[s] -= h;
                let (rp, rm) = (res(&xp), res(&xm));
                for row in 0..n {
                    fdj[row][g] = if is_dirichlet(row) || is_dirichlet(g) {
                        0.0
                    } else {
                        (rp[row] - rm[row]) / (2.0 * h)
                    };
                }
            }
            let block = |r: usize, c: usize| 2 * usize::from(is_p(r)) + usize::from(is_p(c));
            let mut bscale = [0.0f64; 4];
            for r in 0..n {
                for c in 0..n {
                    bscale[block(r, c)] = bscale[block(r, c)].max(fdj[r][c].abs());
                }
            }
            // Each entry relative to the largest entry of its row in the same block, so that small
            // couplings (matrix-fracture) are checked as strictly as the large ones.
            let mut worst = [0.0f64; 4];
            for r in 0..n {
                for c in 0..n {
                    let b = block(r, c);
                    let row_scale = (0..n)
                        .filter(|&k| block(r, k) == b)
                        .map(|k| fdj[r][k].abs())
                        .fold(0.0, f64::max);
                    if row_scale > 0.0 {
                        worst[b] = worst[b].max((jac.at(r, c) - fdj[r][c]).abs() / row_scale);
                    } else {
                        assert_eq!(jac.at(r, c), 0.0);
                    }
                }
            }
            let _ = bscale;
            println!("mech={mech_on} flow={flow_on} dt={dt}: worst relative FD difference per block (uu, up, pu, pp) = {worst:?}");
            for (b, w) in worst.iter().enumerate() {
                assert!(*w < 1e-6, "mech={mech_on} flow={flow_on} dt={dt}: block {b} (0 uu, 1 up, 2 pu, 3 pp) differs from FD by {w:e}");
            }
        }
    }
}

/// The small mesh on one rank with displacement and pressure DOFs.
pub(super) fn coupled_on_one_rank() -> (Mesh, Partition, DofMap) {
    let mesh = small_mesh();
    let part = Partition::from_cell_owner(&mesh, 1, vec![0; 4]);
    let dofs = DofMap::new(
        &part,
        Fields {
            displacement: true,
            pressure: true,
        },
    );
    (mesh, part, dofs)
}

/// The rows of the displacements (u-u and u-p blocks) are the same at every step length, the
/// undrained step (dt = 0) included: only flow rows depend on dt. A linear coupled run keeps
/// its "u" preconditioner across step lengths on this (`app::keep_u_preconditioner`).
#[test]
fn displacement_rows_do_not_depend_on_the_step() {
    let (mesh, part, dofs) = coupled_on_one_rank();
    let sys = system(&mesh, &dofs, &part, true, true);
    let n = dofs.global_size();
    let m = sys.layout.global.len();
    let x: Vec<f64> = (0..m).map(|i| 1e-3 * (i as f64 - 4.0)).collect();
    let p0 = dofs.p_range(0).0;
    assert!(p0 > 0 && p0 < n);
    let u_rows = |dt: f64| {
        let mut j = DenseSink::new_matrix(n);
        sys.jacobian(&x, StepInfo { dt, time: 1.0 + dt }, &mut j);
        j.data[..p0 * n].to_vec()
    };
    let (a, p_rows_differ) = (u_rows(0.0), {
        let mut j0 = DenseSink::new_matrix(n);
        let mut j1 = DenseSink::new_matrix(n);
        sys.jacobian(&x, StepInfo { dt: 0.0, time: 1.0 }, &mut j0);
        sys.jacobian(
            &x,
            StepInfo {
                dt: 10.0,
                time: 11.0,
            },
            &mut j1,
        );
        j0.data[p0 * n..] != j1.data[p0 * n..]
    });
    assert!(a.iter().any(|&v| v != 0.0));
    assert!(p_rows_differ, "the flow rows do depend on dt");
    for dt in [10.0, 1e6] {
        assert_eq!(u_rows(dt), a, "u rows at dt = {dt} against dt = 0");
    }
}

/// A sink that takes no displacement rows gets the flow rows of the residual exactly as one
/// that takes every row does, and no call with a displacement row (the mechanics skipped).
#[test]
fn a_sink_without_displacement_rows_gets_the_same_flow_rows() {
    struct FlowRows {
        r: DenseSink,
        p0: usize,
        u_calls: usize,
    }
    impl VecSink for FlowRows {
        fn add(&mut self, rows: &[i32], vals: &[f64]) {
            if rows.iter().any(|&r| r >= 0 && (r as usize) < self.p0) {
                self.u_calls += 1;
            }
            VecSink::add(&mut self.r, rows, vals);
        }
        fn takes_displacement_rows(&self) -> bool {
            false
        }
    }
    let (mesh, part, dofs) = coupled_on_one_rank();
    let sys = system(&mesh, &dofs, &part, true, true);
    let n = dofs.global_size();
    let m = sys.layout.global.len();
    let x: Vec<f64> = (0..m).map(|i| 1e-3 * (i as f64 - 4.0)).collect();
    let x_old: Vec<f64> = x.iter().map(|v| 0.5 * v).collect();
    let p0 = dofs.p_range(0).0;
    for dt in [0.0, 10.0] {
        let step = StepInfo { dt, time: 1.0 + dt };
        let mut full = DenseSink::new_vector(n);
        sys.residual(&x, &x_old, step, &mut full).unwrap();
        let mut flow = FlowRows {
            r: DenseSink::new_vector(n),
            p0,
            u_calls: 0,
        };
        sys.residual(&x, &x_old, step, &mut flow).unwrap();
        assert_eq!(flow.u_calls, 0, "dt = {dt}");
        assert!(full.data[..p0].iter().any(|&v| v != 0.0));
        assert!(full.data[p0..].iter().any(|&v| v != 0.0));
        assert!(flow.r.data[..p0].iter().all(|&v| v == 0.0));
        assert_eq!(flow.r.data[p0..], full.data[p0..], "dt = {dt}");
    }
}

/// A sink that reads no values gets the same calls (rows and columns, values of the same
/// lengths) as one that does, with the mechanics values left out (zeros), and one that reads
/// none of calls with displacement rows alone gets the flow rows whole, also when it takes
/// none of those calls ([`MatSink::wants_call`]); the coupled test scene has constant
/// displacement rows (no contact).
#[test]
fn a_pattern_only_sink_gets_the_same_calls() {
    struct Calls {
        values: bool,
        calls: Vec<(Vec<i32>, Vec<i32>, usize)>,
        nonzero: usize,
    }
    impl MatSink for Calls {
        fn add(&mut self, rows: &[i32], cols: &[i32], vals: &[f64]) {
            self.calls.push((rows.to_vec(), cols.to_vec(), vals.len()));
            self.nonzero += vals.iter().filter(|&&v| v != 0.0).count();
        }
        fn wants_values(&self, _rows: &[i32]) -> bool {
            self.values
        }
    }
    let (mesh, part, dofs) = coupled_on_one_rank();
    let sys = system(&mesh, &dofs, &part, true, true);
    assert!(sys.displacement_rows_constant());
    let x: Vec<f64> = (0..sys.layout.global.len())
        .map(|i| 1e-3 * i as f64)
        .collect();
    let calls = |values: bool| {
        let mut c = Calls {
            values,
            calls: Vec::new(),
            nonzero: 0,
        };
        sys.jacobian(&x, StepInfo { dt: 2.0, time: 2.0 }, &mut c);
        c
    };
    let (with, without) = (calls(true), calls(false));
    assert!(with.calls.len() > 10);
    assert_eq!(with.calls, without.calls);
    assert!(without.nonzero < with.nonzero, "mechanics values skipped");
    assert!(
        !system(&mesh, &dofs, &part, true, false).displacement_rows_constant(),
        "mechanics only: no flow rows"
    );
    // A sink that reads no values of calls whose rows are all displacements (what the
    // direct assembly keeps) still gets every value of the other rows.
    struct FlowRows {
        dense: DenseSink,
        first_p: i32,
        /// Say no to displacement-only calls ([`MatSink::wants_call`]).
        skip: bool,
        /// Calls whose rows are all displacement rows.
        u_only: usize,
    }
    impl MatSink for FlowRows {
        fn add(&mut self, rows: &[i32], cols: &[i32], vals: &[f64]) {
            self.u_only += !self.wants_values(rows) as usize;
            MatSink::add(&mut self.dense, rows, cols, vals);
        }
        fn wants_values(&self, rows: &[i32]) -> bool {
            rows.iter().any(|&r| r >= self.first_p)
        }
        fn wants_call(&self, rows: &[i32]) -> bool {
            !self.skip || self.wants_values(rows)
        }
    }
    let n = dofs.global_size();
    let p0 = dofs.p_range(0).0;
    let step = StepInfo { dt: 2.0, time: 2.0 };
    let mut full = DenseSink::new_matrix(n);
    sys.jacobian(&x, step, &mut full);
    let flow_rows = |skip: bool| {
        let mut flow = FlowRows {
            dense: DenseSink::new_matrix(n),
            first_p: p0 as i32,
            skip,
            u_only: 0,
        };
        sys.jacobian(&x, step, &mut flow);
        assert_eq!(flow.dense.data[p0 * n..], full.data[p0 * n..]);
        assert_ne!(flow.dense.data[..p0 * n], full.data[..p0 * n]);
        flow.u_only
    };
    // Without the displacement-only calls (two per cell: u-u and u-p), the flow rows are
    // whole too.
    let (with, without) = (flow_rows(false), flow_rows(true));
    assert_eq!(
        with - without,
        2 * sys.cells.len(),
        "{with} and {without} calls"
    );
}

/// The residual is affine in x (linear physics): R(2x) - R(x) = R(x) - R(0).
#[test]
fn residual_is_affine_for_linear_physics() {
    let (mesh, part, dofs) = coupled_on_one_rank();
    let sys = system(&mesh, &dofs, &part, true, true);
    let n = dofs.global_size();
    let m = sys.layout.global.len();
    let x: Vec<f64> = (0..m).map(|i| 1e-3 * (i as f64 - 4.0)).collect();
    let x2: Vec<f64> = x.iter().map(|v| 2.0 * v).collect();
    let zero = vec![0.0; m];
    let old = vec![0.0; m];
    let r = |x: &[f64]| {
        let mut s = DenseSink::new_vector(n);
        sys.residual(x, &old, StepInfo { dt: 5.0, time: 5.0 }, &mut s)
            .unwrap();
        s.data
    };
    let (r0, r1, r2) = (r(&zero), r(&x), r(&x2));
    let scale = r1.iter().chain(&r0).fold(0.0f64, |a, v| a.max(v.abs()));
    for i in 0..n {
        assert!(((r2[i] - r1[i]) - (r1[i] - r0[i])).abs() <= 1e-9 * scale);
    }
}
/// Local conservation by construction: every residual contribution that couples two pressure
/// rows (matrix-matrix, matrix-fracture and fracture-fracture fluxes, stabilization) adds
/// exactly opposite values to them, so what leaves one cell enters the other bit for bit.
/// (The local mass balance of `summary.json` measures the solve; this checks the assembly.)
#[test]
fn every_flux_leaves_one_cell_and_enters_the_other() {
    struct Pairs {
        is_p: Box<dyn Fn(i32) -> bool>,
        pairs: usize,
        bad: Vec<(i32, i32, f64, f64)>,
    }
    impl VecSink for Pairs {
        fn add(&mut self, rows: &[i32], vals: &[f64]) {
            if rows.len() == 2 && rows[0] != rows[1] && rows.iter().all(|&r| (self.is_p)(r)) {
                self.pairs += 1;
                if vals[0] != -vals[1] {
                    self.bad.push((rows[0], rows[1], vals[0], vals[1]));
                }
            }
        }
    }
    let mesh = small_mesh();
    let part = Partition::from_cell_owner(&mesh, 1, vec![0; 4]);
    for mech_on in [false, true] {
        let fracture_owner: &[u32] = if mech_on { &[] } else { &[0] };
        let fields = Fields {
            displacement: mech_on,
            pressure: true,
        };
        let dofs = DofMap::with_fractures(&part, fields, &[], fracture_owner);
        let sys = system(&mesh, &dofs, &part, mech_on, true);
        let m = sys.layout.global.len();
        let x: Vec<f64> = (0..m).map(|i| 2e5 + 1e3 * ((i * 7 % 5) as f64)).collect();
        let old: Vec<f64> = x.iter().map(|v| 0.9 * v).collect();
        let p_lo = dofs.p_range(0).0 as i32;
        let mut sink = Pairs {
            is_p: Box::new(move |r| r >= p_lo),
            pairs: 0,
            bad: Vec::new(),
        };
        sys.residual(
            &x,
            &old,
            StepInfo {
                dt: 10.0,
                time: 11.0,
            },
            &mut sink,
        )
        .unwrap();
        let f = sys.flow.as_ref().unwrap();
        let expected = sys.faces.len()
            + f.stabilization.iter().filter(|&&s| s != 0.0).count()
            + sys.fracture_connections.len();
        assert_eq!(sink.pairs, expected, "mech={mech_on}");
        assert!(sink.bad.is_empty(), "mech={mech_on}: {:?}", sink.bad);
    }
}
