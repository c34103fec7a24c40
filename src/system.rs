//! Discrete residual and Jacobian, written through sink traits so they run (and are tested against
//! finite differences) without PETSc. Residual and Jacobian mirror each other term by term.
//!
//! This file holds the mechanics part (P1 plane strain on the replicated mesh); each rank evaluates
//! only the cells it owns, adding into global rows (possibly owned by other ranks).

use crate::dof::DofMap;
use crate::mesh::Mesh;
use crate::physics::interface;
use crate::physics::mechanics;
use nalgebra::Matrix3;

/// Receives additions to global vector rows (negative rows are ignored).
pub trait VecSink {
    fn add(&mut self, rows: &[i32], vals: &[f64]);

    /// Whether the sink takes the displacement rows. One that reads the flow rows alone (the
    /// terms of the mass balance, [`crate::solver::local_mass_balance`]) says no, and the residual
    /// then skips the mechanics: the element forces, tractions, fracture faces and point forces,
    /// most of its cost in a coupled scene. The flow rows are the same either way.
    fn takes_displacement_rows(&self) -> bool {
        true
    }
}

/// Receives additions of dense blocks (row-major) to a global matrix (negative indices are ignored).
pub trait MatSink {
    fn add(&mut self, rows: &[i32], cols: &[i32], vals: &[f64]);

    /// Whether the sink reads the values of a call with these rows. One that takes the index
    /// arguments only (the passes that make a pattern), or keeps some rows as they are (the
    /// displacement rows of a coupled scene after its first assembly), says no, and a kernel may
    /// then skip computing those values and pass zeros of the right length instead, making the
    /// same calls.
    fn wants_values(&self, _rows: &[i32]) -> bool {
        true
    }

    /// Whether the sink takes a call with these rows at all. One that keeps those rows and makes
    /// nothing of the call (a direct assembly of the flow rows alone: the displacement rows of a
    /// coupled scene without contact) says no, and a kernel may then skip the call. The sinks
    /// that make a pattern or record calls take every call.
    fn wants_call(&self, _rows: &[i32]) -> bool {
        true
    }
}

/// A dense sink for tests and small problems.
#[derive(Clone, Debug)]
pub struct DenseSink {
    pub n: usize,
    pub data: Vec<f64>,
}

impl DenseSink {
    pub fn new_matrix(n: usize) -> DenseSink {
        DenseSink {
            n,
            data: vec![0.0; n * n],
        }
    }
    pub fn new_vector(n: usize) -> DenseSink {
        DenseSink {
            n,
            data: vec![0.0; n],
        }
    }
    pub fn at(&self, i: usize, j: usize) -> f64 {
        self.data[i * self.n + j]
    }
}

impl VecSink for DenseSink {
    fn add(&mut self, rows: &[i32], vals: &[f64]) {
        for (r, v) in rows.iter().zip(vals) {
            if *r >= 0 {
                self.data[*r as usize] += v;
            }
        }
    }
}

impl MatSink for DenseSink {
    fn add(&mut self, rows: &[i32], cols: &[i32], vals: &[f64]) {
        for (a, r) in rows.iter().enumerate() {
            if *r < 0 {
                continue;
            }
            for (b, c) in cols.iter().enumerate() {
                if *c >= 0 {
                    self.data[*r as usize * self.n + *c as usize] += vals[a * cols.len() + b];
                }
            }
        }
    }
}

/// Body force density (N/m^3).
pub enum BodyForce {
    Constant([f64; 2]),
    /// A field of position and time.
    Field(Box<dyn Fn([f64; 2], f64) -> [f64; 2] + Sync>),
}

/// A time-dependent scalar field of position (for sources and boundary values).
pub type ScalarField = Box<dyn Fn([f64; 2], f64) -> f64 + Sync>;

/// Mechanics data of a scene (P1 plane strain).
pub struct MechanicsData {
    /// Plane-strain elasticity matrix (Voigt, engineering shear), Pa.
    pub d: Matrix3<f64>,
    pub body_force: BodyForce,
    /// (boundary edge index, traction in Pa) for every loaded boundary edge.
    pub tractions: Vec<(usize, [f64; 2])>,
    /// Prescribed value of each constrained component, indexed `2 * node + comp` (all nodes).
    pub dirichlet: Vec<Option<f64>>,
    /// Whether that value comes from the exact solution (re-evaluated each step when it is time-dependent).
    pub dirichlet_exact: Vec<bool>,
    /// External forces on single DOFs (rigid plates): (global DOF, force N/m).
    pub point_forces: Vec<(i32, f64)>,
}

/// A well in a cell.
#[derive(Clone, Copy, Debug)]
pub enum WellKind {
    /// Injection rate (m^2/s, + = injection).
    Rate(f64),
    /// Bottom-hole pressure (Pa) with a well index WI (m^2, Peaceman).
    Pressure { pressure: f64, index: f64 },
}

impl WellKind {
    /// The well's outflow term (m^2/s, the negative of its injection rate) at the pressure `p` of
    /// its cell, mobility `mobility`: `-Q` for a rate, `WI mobility (p - p_bh)` for a bottom-hole
    /// pressure.
    pub fn outflow(self, mobility: f64, p: f64) -> Result<f64, crate::physics::flow::FlowError> {
        match self {
            WellKind::Rate(q) => crate::physics::flow::rate_well_flux(q),
            WellKind::Pressure { pressure, index } => {
                crate::physics::flow::bhp_well_flux(index, mobility, p, pressure).map(|r| r.0)
            }
        }
    }
}

#[derive(Clone, Copy, Debug)]
pub struct WellData {
    pub cell: u32,
    pub kind: WellKind,
}

/// Fracture cells of the flow problem (discrete fracture model).
pub struct FractureFlow {
    pub dfm: crate::physics::flow::dfm::Dfm,
    /// Storage coefficient of each fracture cell (m^2/Pa): w L c_f with fracture storage, else 0.
    pub storage: Vec<f64>,
    /// Prescribed-pressure fracture ends: (fracture cell, alpha (m^2), boundary pressure (Pa), end point).
    pub boundary: Vec<(u32, f64, f64, [f64; 2])>,
    /// Wells in fracture cells: (fracture cell, control). `WellKind::Pressure` carries the fracture
    /// well index of `physics::flow::wells::fracture_well_index` (m^2).
    pub wells: Vec<(u32, WellKind)>,
    /// The case names of `wells` (same order), for output.
    pub well_names: Vec<String>,
    /// Owning rank of each fracture cell.
    pub owner: Vec<u32>,
}

/// Split-node fracture mechanics (see [`crate::physics::interface`]). With it, [`System::mesh`] is the
/// split mesh ([`crate::fracture::split_mesh`]): its nodes are the node copies.
pub struct FractureMechanics {
    /// Per fracture cell: the copies of its ends on the `+` and `-` sides, `[[+0, +1], [-0, -1]]`.
    pub faces: Vec<[[u32; 2]; 2]>,
    pub geometry: Vec<crate::physics::interface::FaceGeometry>,
    pub law: Vec<crate::physics::interface::FaceLaw>,
    /// Scenes without flow: the pressure change `pf - p0` (Pa) on each fracture cell's faces.
    pub prescribed: Vec<f64>,
    /// Owning rank of each fracture cell.
    pub owner: Vec<u32>,
    /// Coupled scenes: how the fracture flow depends on the opening.
    pub coupling: Option<ApertureCoupling>,
}

/// Dependence of the fracture flow on the opening (coupled scenes with fractures).
pub struct ApertureCoupling {
    /// Per fracture cell: the cubic law `kf = w^2/12` is evaluated at the current hydraulic aperture
    /// ([`crate::physics::interface::hydraulic_aperture`]).
    pub cubic: Vec<bool>,
    /// Per fracture cell: the mass balance has the volume change `L (w - w^n)`.
    pub volume_change: Vec<bool>,
    /// Per fracture cell: the fixed permeability (m^2) of the cells without the cubic law.
    pub permeability: Vec<f64>,
    /// Per DFM connection: its law when it involves a cubic-law cell, else `None` (constant).
    pub connections: Vec<Option<ConnLaw>>,
}

/// Aperture-dependent transmissibility of one DFM connection.
#[derive(Clone, Debug)]
pub enum ConnLaw {
    /// Matrix-fracture: `T = 1 / (1/alpha_m + 1/alpha_f)`, with `alpha_f = 2 L kf / w` of the fracture
    /// cell and the matrix half-transmissibility stored as `1/alpha_m`.
    MatrixFracture { inv_alpha_matrix: f64 },
    /// Fracture-fracture by star-delta at a node shared by the fracture cells `group`:
    /// `T_ab = alpha_a alpha_b / sum_k alpha_k` with `alpha_k = 2 w_k kf_k / L_k`.
    FractureFracture { group: Vec<u32> },
}

/// Flow data of a scene (cell-centred TPFA).
pub struct FlowData {
    pub tpfa: crate::physics::flow::Tpfa,
    /// 1/mu (1/(Pa s)).
    pub mobility: f64,
    /// 1/M (1/Pa).
    pub inv_biot_modulus: f64,
    /// Biot coefficient b (used only with mechanics).
    pub biot_coefficient: f64,
    /// rho_f (kg/m^3) and gravity (m/s^2) acting on the fluid (zero gravity when off).
    pub fluid_density: f64,
    pub gravity: [f64; 2],
    /// Reference (initial) pressure p0 (Pa): stresses see p - p0.
    pub initial_pressure: f64,
    /// Per boundary face (order of mesh.boundary_edges): prescribed pressure (Pa).
    pub bc_pressure: Vec<Option<f64>>,
    /// Per boundary face: prescribed inflow velocity (m/s, + = into the domain).
    pub bc_flux: Vec<Option<f64>>,
    /// Time-dependent prescribed pressure (Pa) for the faces flagged in `bc_pressure_exact`.
    pub bc_pressure_field: Option<ScalarField>,
    pub bc_pressure_exact: Vec<bool>,
    /// Distributed fluid source (1/s: volume per volume per time, + = injection).
    pub source: Option<ScalarField>,
    /// Fracture cells (their pressures are DOFs after the matrix pressures of each rank).
    pub fractures: Option<FractureFlow>,
    pub wells: Vec<WellData>,
    /// Row scaling of the mass balance (Pa): the flow residual and its Jacobian rows are multiplied by
    /// it so that they are of the size of the momentum rows; (lambda + 2 mu)/b when coupled, else 1.
    pub row_scale: f64,
    /// Per interior face: stabilization coefficient S (m^2/Pa) of the P1-P0 term
    /// `S [(p_i - p_j) - (p_i^n - p_j^n)]` (Rodrigo, Gaspar, Hu, Zikatanov 2016); zeros when off.
    pub stabilization: Vec<f64>,
}

/// The discrete system of one rank: residual and Jacobian of the owned cells/faces, written into
/// global rows. Values come in a local (ghosted) array laid out by [`LocalLayout`].
pub struct System<'a> {
    pub mesh: &'a Mesh,
    pub dofs: &'a DofMap,
    pub mech: Option<MechanicsData>,
    pub flow: Option<FlowData>,
    /// Cells this rank evaluates (owned).
    pub cells: Vec<u32>,
    /// Interior TPFA faces this rank evaluates (those whose first cell it owns).
    pub faces: Vec<u32>,
    /// Boundary faces this rank evaluates (those of its cells).
    pub boundary_faces: Vec<u32>,
    /// Boundary edges with tractions that this rank evaluates.
    tractions: Vec<(usize, [f64; 2])>,
    /// Fracture cells, DFM connections and prescribed fracture ends this rank evaluates.
    pub fracture_cells: Vec<u32>,
    pub fracture_connections: Vec<u32>,
    pub fracture_boundary: Vec<u32>,
    /// Split-node fracture mechanics, and the fracture cells whose faces this rank evaluates.
    pub fmech: Option<FractureMechanics>,
    pub fracture_faces: Vec<u32>,
    pub layout: LocalLayout,
    /// Owned global DOF range.
    pub range: (usize, usize),
    /// Field loads of `cells` at the time of the last residual ([`FieldLoads`]).
    loads: std::sync::Mutex<FieldLoads>,
}

/// The loads that depend on position and time only, per owned cell, at one time: the element
/// vectors of a body-force field and the quadrature of a source field (7-point rules of an
/// arbitrary function, the most expensive part of the residual of a manufactured solution: 1.4 s of
/// a 1.1M-triangle poroelastic residual evaluation). Every Newton iteration, line search and mass
/// balance of a step evaluates the residual at the same time: these are computed once per time
/// and give the same bits.
#[derive(Default)]
struct FieldLoads {
    body: PerTime<[f64; 6]>,
    /// (area, mean of the source over the cell).
    source: PerTime<(f64, f64)>,
}

/// Values per owned cell at one time, computed again only for another time.
struct PerTime<T> {
    /// `f64::to_bits` of the time of `values`, if computed.
    time: Option<u64>,
    values: Vec<T>,
}

impl<T> Default for PerTime<T> {
    fn default() -> Self {
        PerTime {
            time: None,
            values: Vec::new(),
        }
    }
}

impl<T> PerTime<T> {
    /// The value of every cell of `cells` at `time`, from `f` unless they are those of `time`.
    fn at(&mut self, time: f64, cells: &[u32], f: impl FnMut(u32) -> T) -> &[T] {
        if self.time != Some(time.to_bits()) {
            self.values.clear();
            self.values.extend(cells.iter().copied().map(f));
            self.time = Some(time.to_bits());
        }
        &self.values
    }
}

/// Local (ghosted) value layout: the global DOFs a rank reads, and where each node/cell lives.
#[derive(Clone, Debug, Default)]
pub struct LocalLayout {
    /// Global DOF of each local slot (the ghost-gather list).
    pub global: Vec<i32>,
    /// Local slot of each node's (ux, uy), u32::MAX when absent.
    pub node_slot: Vec<[u32; 2]>,
    /// Local slot of each cell's pressure, u32::MAX when absent.
    pub cell_slot: Vec<u32>,
    /// Local slot of each fracture cell's pressure, u32::MAX when absent.
    pub frac_slot: Vec<u32>,
}

impl LocalLayout {
    fn build(
        mesh: &Mesh,
        dofs: &DofMap,
        nodes: &[bool],
        cells: &[bool],
        fracs: &[bool],
    ) -> LocalLayout {
        let mut slot_of = std::collections::BTreeMap::new();
        let mut global = Vec::new();
        let mut slot = |g: i32, global: &mut Vec<i32>| -> u32 {
            *slot_of.entry(g).or_insert_with(|| {
                global.push(g);
                (global.len() - 1) as u32
            })
        };
        let mut node_slot = vec![[u32::MAX; 2]; mesh.num_nodes()];
        if dofs.fields.displacement {
            for v in 0..mesh.num_nodes() {
                if nodes[v] {
                    for (c, s) in node_slot[v].iter_mut().enumerate() {
                        *s = slot(dofs.u(v as u32, c), &mut global);
                    }
                }
            }
        }
        let mut cell_slot = vec![u32::MAX; mesh.num_cells()];
        if dofs.fields.pressure {
            for c in 0..mesh.num_cells() {
                if cells[c] {
                    cell_slot[c] = slot(dofs.p(c as u32), &mut global);
                }
            }
        }
        let mut frac_slot = vec![u32::MAX; fracs.len()];
        for (f, &need) in fracs.iter().enumerate() {
            if need {
                frac_slot[f] = slot(dofs.pf(f as u32), &mut global);
            }
        }
        LocalLayout {
            global,
            node_slot,
            cell_slot,
            frac_slot,
        }
    }
}

/// A scalar evaluation problem a callback reports instead of panicking (NaN input, bad kernel data).
#[derive(Debug, Clone)]
pub struct DomainError(pub String);

fn dom(e: crate::physics::flow::FlowError) -> DomainError {
    DomainError(e.to_string())
}

/// Time-step data for one evaluation.
#[derive(Clone, Copy, Debug)]
pub struct StepInfo {
    /// Step length (s); 0 for the undrained response to a load applied at t = 0.
    pub dt: f64,
    /// Time at the end of the step (s), where time-dependent loads are evaluated.
    pub time: f64,
}

impl<'a> System<'a> {
    /// Builds the per-rank evaluation lists for `rank`.
    pub fn new(
        mesh: &'a Mesh,
        dofs: &'a DofMap,
        part: &crate::partition::Partition,
        rank: usize,
        mech: Option<MechanicsData>,
        flow: Option<FlowData>,
    ) -> System<'a> {
        Self::with_fracture_mechanics(mesh, dofs, part, rank, mech, flow, None)
    }

    /// [`System::new`] with split-node fracture mechanics (`mesh` is then the split mesh).
    pub fn with_fracture_mechanics(
        mesh: &'a Mesh,
        dofs: &'a DofMap,
        part: &crate::partition::Partition,
        rank: usize,
        mech: Option<MechanicsData>,
        mut flow: Option<FlowData>,
        fmech: Option<FractureMechanics>,
    ) -> System<'a> {
        let cells = part.owned_cells(rank);
        let mut own = vec![false; mesh.num_cells()];
        for &c in &cells {
            own[c as usize] = true;
        }
        let mut need_cell = own.clone();
        let mut faces = Vec::new();
        let mut boundary_faces = Vec::new();
        if let Some(f) = &mut flow {
            f.wells.retain(|w| own[w.cell as usize]);
            for (k, face) in f.tpfa.faces.iter().enumerate() {
                if own[face.cells[0] as usize] {
                    faces.push(k as u32);
                    need_cell[face.cells[1] as usize] = true;
                }
            }
            for (k, bf) in f.tpfa.boundary_faces.iter().enumerate() {
                if own[bf.cell as usize] {
                    boundary_faces.push(k as u32);
                }
            }
        }
        let mut need_node = vec![false; mesh.num_nodes()];
        for &c in &cells {
            for &v in &mesh.triangles[c as usize] {
                need_node[v as usize] = true;
            }
        }
        let tractions = match &mech {
            Some(m) => m
                .tractions
                .iter()
                .copied()
                .filter(|(e, _)| own[mesh.boundary_edges[*e].cell as usize])
                .collect(),
            None => Vec::new(),
        };
        let mut fracture_cells = Vec::new();
        let mut fracture_connections = Vec::new();
        let mut fracture_boundary = Vec::new();
        let mut need_frac = Vec::new();
        if let Some(fr) = flow.as_ref().and_then(|f| f.fractures.as_ref()) {
            use crate::physics::flow::dfm::ConnKind;
            need_frac = vec![false; fr.owner.len()];
            for (k, &o) in fr.owner.iter().enumerate() {
                if o as usize == rank {
                    fracture_cells.push(k as u32);
                    need_frac[k] = true;
                }
            }
            for (k, c) in fr.dfm.connections.iter().enumerate() {
                let mine = match c.kind {
                    ConnKind::MatrixFracture => own[c.a as usize],
                    ConnKind::FractureFracture => fr.owner[c.a as usize] as usize == rank,
                };
                if mine {
                    fracture_connections.push(k as u32);
                    match c.kind {
                        ConnKind::MatrixFracture => need_frac[c.b as usize] = true,
                        ConnKind::FractureFracture => {
                            need_frac[c.a as usize] = true;
                            need_frac[c.b as usize] = true;
                        }
                    }
                }
            }
            for (k, b) in fr.boundary.iter().enumerate() {
                if fr.owner[b.0 as usize] as usize == rank {
                    fracture_boundary.push(k as u32);
                }
            }
        }
        let mut fracture_faces = Vec::new();
        if let Some(fm) = &fmech {
            let with_pf = !need_frac.is_empty();
            for (k, &o) in fm.owner.iter().enumerate() {
                if o as usize == rank {
                    fracture_faces.push(k as u32);
                    if with_pf {
                        need_frac[k] = true;
                    }
                }
            }
            // Every fracture cell whose pressure is read also has its opening read (volume change,
            // aperture-dependent transmissibilities); groups of owned star-delta connections too.
            if let Some(c) = &fm.coupling {
                for &k in &fracture_connections {
                    if let Some(ConnLaw::FractureFracture { group }) = &c.connections[k as usize] {
                        for &g in group {
                            need_frac[g as usize] = true;
                        }
                    }
                }
            }
            let mut need_face = vec![false; fm.faces.len()];
            for &k in &fracture_faces {
                need_face[k as usize] = true;
            }
            if fm.coupling.is_some() {
                for (k, &n) in need_frac.iter().enumerate() {
                    need_face[k] |= n;
                }
            }
            for (k, face) in fm.faces.iter().enumerate() {
                if need_face[k] {
                    for side in face {
                        for &v in side {
                            need_node[v as usize] = true;
                        }
                    }
                }
            }
        }
        let layout = LocalLayout::build(mesh, dofs, &need_node, &need_cell, &need_frac);
        let range = dofs.range(rank);
        System {
            mesh,
            dofs,
            mech,
            flow,
            cells,
            faces,
            boundary_faces,
            tractions,
            fracture_cells,
            fracture_connections,
            fracture_boundary,
            fmech,
            fracture_faces,
            layout,
            range,
            loads: Default::default(),
        }
    }

    /// (area, mean of `src` at `time`) of cell `c`.
    fn source_integral(&self, src: &ScalarField, c: u32, time: f64) -> (f64, f64) {
        let xc = self.mesh.cell_coords(c);
        let (area, _) = crate::geometry::p1_gradients(&xc);
        let q: f64 = crate::physics::quadrature::triangle_rule(5)
            .iter()
            .map(|&(l, w)| {
                w * src(
                    crate::physics::quadrature::barycentric_to_point(&xc, l),
                    time,
                )
            })
            .sum();
        (area, q)
    }

    fn u_rows(&self, t: &[u32; 3]) -> [i32; 6] {
        let dir = &self.mech.as_ref().expect("mechanics").dirichlet;
        let mut rows = [0i32; 6];
        for a in 0..3 {
            for c in 0..2 {
                rows[2 * a + c] = if dir[2 * t[a] as usize + c].is_some() {
                    -1
                } else {
                    self.dofs.u(t[a], c)
                };
            }
        }
        rows
    }

    fn u_values(&self, t: &[u32; 3], x: &[f64]) -> [f64; 6] {
        let mut u = [0.0; 6];
        for a in 0..3 {
            let s = self.layout.node_slot[t[a] as usize];
            u[2 * a] = x[s[0] as usize];
            u[2 * a + 1] = x[s[1] as usize];
        }
        u
    }

    #[inline]
    fn p_value(&self, c: u32, x: &[f64]) -> f64 {
        x[self.layout.cell_slot[c as usize] as usize]
    }

    /// Gradient-of-shape-function vector `area * [dN_a/dx, dN_a/dy]` (the Biot coupling row of a
    /// cell) from the cell's area and P1 gradients.
    fn biot_vector(area: f64, g: &[[f64; 2]; 3]) -> [f64; 6] {
        [
            area * g[0][0],
            area * g[0][1],
            area * g[1][0],
            area * g[1][1],
            area * g[2][0],
            area * g[2][1],
        ]
    }

    /// Residual at `x` (local layout) for a step from `x_old` of length `step.dt`. Dirichlet u rows are
    /// skipped (the caller sets them to u - g).
    pub fn residual(
        &self,
        x: &[f64],
        x_old: &[f64],
        step: StepInfo,
        sink: &mut dyn VecSink,
    ) -> Result<(), DomainError> {
        let coupled = self.mech.is_some() && self.flow.is_some();
        let mut guard = self
            .loads
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let loads = &mut *guard;
        let mech = self
            .mech
            .as_ref()
            .filter(|_| sink.takes_displacement_rows());
        if let Some(m) = mech {
            let (b, p0) = match &self.flow {
                Some(f) => (f.biot_coefficient, f.initial_pressure),
                None => (0.0, 0.0),
            };
            let body = match &m.body_force {
                BodyForce::Field(f) => loads.body.at(step.time, &self.cells, |c| {
                    mechanics::element_body_force_fn(&self.mesh.cell_coords(c), |p| f(p, step.time))
                }),
                BodyForce::Constant(_) => &[],
            };
            for (k, &c) in self.cells.iter().enumerate() {
                let t = &self.mesh.triangles[c as usize];
                // One set of P1 gradients per cell for the stress, the body force and the Biot
                // term (as in the Jacobian).
                let (area, g) = crate::geometry::p1_gradients(&self.mesh.cell_coords(c));
                let ue = self.u_values(t, x);
                let mut re = mechanics::element_internal_force(area, &g, &m.d, &ue);
                let fe = match &m.body_force {
                    BodyForce::Constant(f) => mechanics::body_force_of_area(area, *f),
                    BodyForce::Field(_) => body[k],
                };
                for (r, f) in re.iter_mut().zip(fe) {
                    *r -= f;
                }
                if coupled {
                    let dp = self.p_value(c, x) - p0;
                    for (r, v) in re.iter_mut().zip(Self::biot_vector(area, &g)) {
                        *r -= b * dp * v;
                    }
                }
                sink.add(&self.u_rows(t), &re);
            }
            for &(e, tr) in &self.tractions {
                let be = &self.mesh.boundary_edges[e];
                let (a, bb) = (be.nodes[0], be.nodes[1]);
                let fe = mechanics::edge_traction(
                    self.mesh.points[a as usize],
                    self.mesh.points[bb as usize],
                    tr,
                );
                let mut rows = [0i32; 4];
                for (k, &v) in [a, bb].iter().enumerate() {
                    for comp in 0..2 {
                        rows[2 * k + comp] = if m.dirichlet[2 * v as usize + comp].is_some() {
                            -1
                        } else {
                            self.dofs.u(v, comp)
                        };
                    }
                }
                let neg = [-fe[0], -fe[1], -fe[2], -fe[3]];
                sink.add(&rows, &neg);
            }
        }
        if let Some(f) = &self.flow {
            let dt = step.dt;
            let sc = f.row_scale;
            for &c in &self.cells {
                let vol = f.tpfa.cell_volumes[c as usize];
                let (p, po) = (self.p_value(c, x), self.p_value(c, x_old));
                let (ev, evo, b) = if coupled {
                    // One set of P1 gradients for the strain now and at the step's start.
                    let t = &self.mesh.triangles[c as usize];
                    let (_, g) = crate::geometry::p1_gradients(&self.mesh.cell_coords(c));
                    let ev = |u: &[f64]| {
                        let e = mechanics::strain_of_gradients(&g, &self.u_values(t, u));
                        e[0] + e[1]
                    };
                    (ev(x), ev(x_old), f.biot_coefficient)
                } else {
                    (0.0, 0.0, 0.0)
                };
                // Storage and Biot change as two terms (the mass balance scale sees both).
                let ([rs, rb], _, _) = crate::physics::flow::accumulation_parts(
                    vol,
                    f.inv_biot_modulus,
                    p,
                    po,
                    b,
                    ev,
                    evo,
                )
                .map_err(dom)?;
                let row = self.dofs.p(c);
                sink.add(&[row, row], &[sc * rs, sc * rb]);
            }
            if dt > 0.0 {
                for &k in &self.faces {
                    let face = &f.tpfa.faces[k as usize];
                    let [i, j] = face.cells;
                    let (flux, _, _) = crate::physics::flow::face_flux(
                        face.transmissibility,
                        f.mobility,
                        self.p_value(i, x),
                        self.p_value(j, x),
                        f.fluid_density,
                        f.gravity,
                        f.tpfa.cell_centres[i as usize],
                        f.tpfa.cell_centres[j as usize],
                    )
                    .map_err(dom)?;
                    sink.add(
                        &[self.dofs.p(i), self.dofs.p(j)],
                        &[sc * dt * flux, -sc * dt * flux],
                    );
                }
                for &k in &self.boundary_faces {
                    let bf = &f.tpfa.boundary_faces[k as usize];
                    let c = bf.cell;
                    let pb = match (&f.bc_pressure_field, f.bc_pressure_exact.get(k as usize)) {
                        (Some(field), Some(true)) => {
                            Some(f.initial_pressure + field(bf.midpoint, step.time))
                        }
                        _ => f.bc_pressure[k as usize],
                    };
                    let r = if let Some(pb) = pb {
                        crate::physics::flow::boundary_pressure_flux(
                            bf.half_transmissibility,
                            f.mobility,
                            self.p_value(c, x),
                            pb,
                            f.fluid_density,
                            f.gravity,
                            f.tpfa.cell_centres[c as usize],
                            bf.midpoint,
                        )
                        .map_err(dom)?
                        .0
                    } else if let Some(v) = f.bc_flux[k as usize] {
                        crate::physics::flow::prescribed_boundary_flux(bf.length, v).map_err(dom)?
                    } else {
                        continue;
                    };
                    sink.add(&[self.dofs.p(c)], &[sc * dt * r]);
                }
                for w in &f.wells {
                    let r = w
                        .kind
                        .outflow(f.mobility, self.p_value(w.cell, x))
                        .map_err(dom)?;
                    sink.add(&[self.dofs.p(w.cell)], &[sc * dt * r]);
                }
            }
            if let (Some(src), true) = (&f.source, dt > 0.0) {
                let source = loads.source.at(step.time, &self.cells, |c| {
                    self.source_integral(src, c, step.time)
                });
                for (&c, &(area, q)) in self.cells.iter().zip(source) {
                    sink.add(&[self.dofs.p(c)], &[-sc * dt * area * q]);
                }
            }
            // Stabilization acts on the pressure increment, so it vanishes at steady state.
            for &k in &self.faces {
                let s = f.stabilization[k as usize];
                if s == 0.0 {
                    continue;
                }
                let [i, j] = f.tpfa.faces[k as usize].cells;
                let d = (self.p_value(i, x) - self.p_value(j, x))
                    - (self.p_value(i, x_old) - self.p_value(j, x_old));
                sink.add(
                    &[self.dofs.p(i), self.dofs.p(j)],
                    &[sc * s * d, -sc * s * d],
                );
            }
        }
        self.fracture_residual(x, x_old, step, sink)?;
        let Some(m) = mech else { return Ok(()) };
        self.face_residual(x, sink);
        for &(g, fval) in &m.point_forces {
            if g >= self.range.0 as i32 && g < self.range.1 as i32 {
                sink.add(&[g], &[-fval]);
            }
        }
        Ok(())
    }

    /// Whether the Jacobian's displacement rows (u-u and u-p blocks) are the same at every step
    /// length and in every state: in a coupled scene without contact. Only the flow rows depend
    /// on dt (backward Euler on the mass balance, quasi-static mechanics), and without contact the
    /// displacement rows are linear (the cubic law enters the flow rows). Tested:
    /// `tests::displacement_rows_do_not_depend_on_the_step`,
    /// `fracture::mechanics::tests::displacement_block_depends_on_the_state_only_through_contact`.
    pub fn displacement_rows_constant(&self) -> bool {
        self.mech.is_some() && self.flow.is_some() && !self.has_contact()
    }

    /// Whether some fracture face has penalty contact (nonlinear in the displacements).
    pub fn has_contact(&self) -> bool {
        self.fmech
            .as_ref()
            .is_some_and(|fm| fm.law.iter().any(|l| l.contact > 0.0))
    }

    /// Jacobian d(residual)/dx for a step of length `step.dt`, mirroring [`System::residual`] term by
    /// term. Dirichlet u rows and columns are dropped (the caller adds a unit diagonal).
    pub fn jacobian(&self, x: &[f64], step: StepInfo, sink: &mut dyn MatSink) {
        let coupled = self.mech.is_some() && self.flow.is_some();
        if let Some(m) = &self.mech {
            let b = self
                .flow
                .as_ref()
                .map(|f| f.biot_coefficient)
                .unwrap_or(0.0);
            for &c in &self.cells {
                let t = &self.mesh.triangles[c as usize];
                let rows = self.u_rows(t);
                let pc = [if coupled { self.dofs.p(c) } else { -1 }];
                // No displacement-row calls for a sink that keeps those rows.
                let whole = sink.wants_call(&rows);
                // The same calls without the values a sink does not read (the stiffness is
                // about a third of an evaluation's time at a million cells).
                let stiffness = whole && sink.wants_values(&rows);
                // One set of P1 gradients per cell for the stiffness and the Biot term.
                let (area, g) = if stiffness || (coupled && sink.wants_values(&pc)) {
                    crate::geometry::p1_gradients(&self.mesh.cell_coords(c))
                } else {
                    (0.0, [[0.0; 2]; 3])
                };
                let k = if stiffness {
                    mechanics::stiffness_entries(area, &g, &m.d)
                } else {
                    [0.0; 36]
                };
                if whole {
                    sink.add(&rows, &rows, &k);
                }
                if coupled {
                    let bv = Self::biot_vector(area, &g);
                    // dR_u/dp = -b area gradN (-L^T); dR_p/du = b area gradN (L).
                    if whole {
                        sink.add(&rows, &pc, &bv.map(|v| -b * v));
                    }
                    let sc = self.flow.as_ref().map(|f| f.row_scale).unwrap_or(1.0);
                    sink.add(&pc, &rows, &bv.map(|v| sc * b * v));
                }
            }
        }
        if let Some(f) = &self.flow {
            let dt = step.dt;
            let sc = f.row_scale;
            for &c in &self.cells {
                let vol = f.tpfa.cell_volumes[c as usize];
                sink.add(
                    &[self.dofs.p(c)],
                    &[self.dofs.p(c)],
                    &[sc * vol * f.inv_biot_modulus],
                );
            }
            for &k in &self.faces {
                let face = &f.tpfa.faces[k as usize];
                let [i, j] = face.cells;
                // Inserted even when zero (undrained step without stabilization): AIJ assembly would
                // squeeze out never-set preallocated entries and a later step would need a malloc.
                let tt =
                    sc * (dt * f.mobility * face.transmissibility + f.stabilization[k as usize]);
                let idx = [self.dofs.p(i), self.dofs.p(j)];
                sink.add(&idx, &idx, &[tt, -tt, -tt, tt]);
            }
            // Also at dt = 0 (zeros then): the sequence of sink calls must not depend on the step,
            // so that a recorded COO pattern stays valid (`solver::coo`).
            for &k in &self.boundary_faces {
                if f.bc_pressure[k as usize].is_some() {
                    let bf = &f.tpfa.boundary_faces[k as usize];
                    let g = self.dofs.p(bf.cell);
                    sink.add(
                        &[g],
                        &[g],
                        &[sc * dt * f.mobility * bf.half_transmissibility],
                    );
                }
            }
            for w in &f.wells {
                if let WellKind::Pressure { index, .. } = w.kind {
                    let g = self.dofs.p(w.cell);
                    sink.add(&[g], &[g], &[sc * dt * f.mobility * index]);
                }
            }
        }
        self.fracture_jacobian(x, step, sink);
        self.face_jacobian(x, sink);
        self.aperture_jacobian(x, step, sink);
    }
}

impl System<'_> {
    /// The `a` end of a DFM connection: its pressure at `x`, its centre and its global DOF (a
    /// matrix cell or a fracture cell).
    fn connection_end_a(
        &self,
        f: &FlowData,
        fr: &FractureFlow,
        c: &crate::physics::flow::dfm::DfmConnection,
        x: &[f64],
    ) -> (f64, [f64; 2], i32) {
        use crate::physics::flow::dfm::ConnKind;
        match c.kind {
            ConnKind::MatrixFracture => (
                self.p_value(c.a, x),
                f.tpfa.cell_centres[c.a as usize],
                self.dofs.p(c.a),
            ),
            ConnKind::FractureFracture => (
                self.pf_value(c.a, x),
                fr.dfm.fracture_centres[c.a as usize],
                self.dofs.pf(c.a),
            ),
        }
    }

    #[inline]
    fn pf_value(&self, f: u32, x: &[f64]) -> f64 {
        x[self.layout.frac_slot[f as usize] as usize]
    }

    /// Fracture terms of the mass balance: storage (or, at the undrained step without storage,
    /// `pf - pf^n`), matrix-fracture and fracture-fracture fluxes, prescribed fracture ends.
    fn fracture_residual(
        &self,
        x: &[f64],
        x_old: &[f64],
        step: StepInfo,
        sink: &mut dyn VecSink,
    ) -> Result<(), DomainError> {
        let Some(f) = &self.flow else { return Ok(()) };
        let Some(fr) = &f.fractures else {
            return Ok(());
        };
        let (dt, sc) = (step.dt, f.row_scale);
        for &k in &self.fracture_cells {
            let (p, po) = (self.pf_value(k, x), self.pf_value(k, x_old));
            let r = if dt == 0.0 && fr.storage[k as usize] == 0.0 {
                p - po
            } else {
                fr.storage[k as usize] * (p - po)
            };
            // The volume change joins the storage; at the undrained step a fracture without storage
            // keeps its pressure (pf = pf^n) and its opening is free.
            let r = if dt == 0.0 && fr.storage[k as usize] == 0.0 {
                r
            } else {
                r + self.volume_change(k, x, x_old).0
            };
            sink.add(&[self.dofs.pf(k)], &[sc * r]);
        }
        if dt > 0.0 {
            for &k in &self.fracture_connections {
                let c = &fr.dfm.connections[k as usize];
                let (pa, xa, ga) = self.connection_end_a(f, fr, c, x);
                let (pb, xb, gb) = (
                    self.pf_value(c.b, x),
                    fr.dfm.fracture_centres[c.b as usize],
                    self.dofs.pf(c.b),
                );
                let (flux, _, _) = crate::physics::flow::face_flux(
                    self.conn_transmissibility(k, x).0,
                    f.mobility,
                    pa,
                    pb,
                    f.fluid_density,
                    f.gravity,
                    xa,
                    xb,
                )
                .map_err(dom)?;
                sink.add(&[ga, gb], &[sc * dt * flux, -sc * dt * flux]);
            }
            for &(fc, kind) in &fr.wells {
                let g = self.dofs.pf(fc);
                if g >= self.range.0 as i32 && g < self.range.1 as i32 {
                    let r = kind
                        .outflow(f.mobility, self.pf_value(fc, x))
                        .map_err(dom)?;
                    sink.add(&[g], &[sc * dt * r]);
                }
            }
            for &k in &self.fracture_boundary {
                let (fc, alpha, pb, xe) = fr.boundary[k as usize];
                let (flux, _) = crate::physics::flow::boundary_pressure_flux(
                    self.boundary_alpha(fc, alpha, x).0,
                    f.mobility,
                    self.pf_value(fc, x),
                    pb,
                    f.fluid_density,
                    f.gravity,
                    fr.dfm.fracture_centres[fc as usize],
                    xe,
                )
                .map_err(dom)?;
                sink.add(&[self.dofs.pf(fc)], &[sc * dt * flux]);
            }
        }
        Ok(())
    }

    /// Jacobian of [`System::fracture_residual`]. Connection entries are inserted even when zero
    /// (undrained step) so that the assembled pattern never changes.
    fn fracture_jacobian(&self, x: &[f64], step: StepInfo, sink: &mut dyn MatSink) {
        use crate::physics::flow::dfm::ConnKind;
        let Some(f) = &self.flow else { return };
        let Some(fr) = &f.fractures else { return };
        let (dt, sc) = (step.dt, f.row_scale);
        for &k in &self.fracture_cells {
            let d = if dt == 0.0 && fr.storage[k as usize] == 0.0 {
                1.0
            } else {
                fr.storage[k as usize]
            };
            let g = self.dofs.pf(k);
            sink.add(&[g], &[g], &[sc * d]);
        }
        for &k in &self.fracture_connections {
            let c = &fr.dfm.connections[k as usize];
            let ga = match c.kind {
                ConnKind::MatrixFracture => self.dofs.p(c.a),
                ConnKind::FractureFracture => self.dofs.pf(c.a),
            };
            let idx = [ga, self.dofs.pf(c.b)];
            let t = sc * dt * f.mobility * self.conn_transmissibility(k, x).0;
            sink.add(&idx, &idx, &[t, -t, -t, t]);
        }
        for &k in &self.fracture_boundary {
            let (fc, alpha, _, _) = fr.boundary[k as usize];
            let g = self.dofs.pf(fc);
            let alpha = self.boundary_alpha(fc, alpha, x).0;
            sink.add(&[g], &[g], &[sc * dt * f.mobility * alpha]);
        }
        for &(fc, kind) in &fr.wells {
            let g = self.dofs.pf(fc);
            if let (WellKind::Pressure { index, .. }, true) =
                (kind, g >= self.range.0 as i32 && g < self.range.1 as i32)
            {
                sink.add(&[g], &[g], &[sc * dt * f.mobility * index]);
            }
        }
    }
}

/// Split-node fracture faces and the aperture coupling.
impl System<'_> {
    /// Global rows of the 8 face DOFs of fracture cell `k` (-1 for prescribed components).
    fn face_rows(&self, fm: &FractureMechanics, k: u32) -> [i32; 8] {
        let dir = &self.mech.as_ref().expect("mechanics").dirichlet;
        let f = &fm.faces[k as usize];
        let mut rows = [0i32; 8];
        for side in 0..2 {
            for e in 0..2 {
                let v = f[side][e];
                for c in 0..2 {
                    rows[4 * side + 2 * e + c] = if dir[2 * v as usize + c].is_some() {
                        -1
                    } else {
                        self.dofs.u(v, c)
                    };
                }
            }
        }
        rows
    }

    /// The 8 face displacements of fracture cell `k` in the local array `x`.
    fn face_values(&self, fm: &FractureMechanics, k: u32, x: &[f64]) -> [f64; 8] {
        let f = &fm.faces[k as usize];
        let mut u = [0.0; 8];
        for side in 0..2 {
            for e in 0..2 {
                let s = self.layout.node_slot[f[side][e] as usize];
                u[4 * side + 2 * e] = x[s[0] as usize];
                u[4 * side + 2 * e + 1] = x[s[1] as usize];
            }
        }
        u
    }

    /// Pressure change `pf - p0` acting on the faces of fracture cell `k`.
    fn face_pressure_change(&self, fm: &FractureMechanics, k: u32, x: &[f64]) -> f64 {
        match &self.flow {
            Some(f) if f.fractures.is_some() => self.pf_value(k, x) - f.initial_pressure,
            _ => fm.prescribed.get(k as usize).copied().unwrap_or(0.0),
        }
    }

    /// Face tractions of the owned fracture cells (pressure, springs, contact).
    fn face_residual(&self, x: &[f64], sink: &mut dyn VecSink) {
        let Some(fm) = &self.fmech else { return };
        for &k in &self.fracture_faces {
            let u = self.face_values(fm, k, x);
            let dp = self.face_pressure_change(fm, k, x);
            let r = interface::face_residual(&u, dp, &fm.geometry[k as usize], &fm.law[k as usize]);
            sink.add(&self.face_rows(fm, k), &r);
        }
    }

    /// Jacobian of [`System::face_residual`]: the spring/contact stiffness and the F block.
    fn face_jacobian(&self, x: &[f64], sink: &mut dyn MatSink) {
        let Some(fm) = &self.fmech else { return };
        let with_pf = self.flow.as_ref().is_some_and(|f| f.fractures.is_some());
        for &k in &self.fracture_faces {
            let (g, law) = (&fm.geometry[k as usize], &fm.law[k as usize]);
            let rows = self.face_rows(fm, k);
            let u = self.face_values(fm, k, x);
            sink.add(&rows, &rows, &interface::face_stiffness(&u, g, law));
            if with_pf {
                sink.add(
                    &rows,
                    &[self.dofs.pf(k)],
                    &interface::face_pressure_column(g, law),
                );
            }
        }
    }

    /// Hydraulic aperture of fracture cell `k` at `x` and its derivative with respect to the mean
    /// opening: the current one for cubic-law cells of a coupled scene, else `(w0, 0)`.
    pub fn aperture(&self, k: u32, x: &[f64]) -> (f64, f64) {
        match &self.fmech {
            Some(fm) if fm.coupling.as_ref().is_some_and(|c| c.cubic[k as usize]) => {
                let u = self.face_values(fm, k, x);
                let w0 = fm.law[k as usize].aperture;
                interface::hydraulic_aperture(
                    w0,
                    interface::mean_opening(&u, &fm.geometry[k as usize]),
                )
            }
            Some(fm) => (fm.law[k as usize].aperture, 0.0),
            None => (0.0, 0.0),
        }
    }

    /// Half-transmissibilities of fracture cell `k` at hydraulic aperture `w`, with their
    /// derivatives in `w`: across (`2 L kf / w`, toward a matrix cell) and along (`2 w kf / L`).
    fn fracture_alphas(&self, fm: &FractureMechanics, k: u32, w: f64) -> [(f64, f64); 2] {
        let c = fm.coupling.as_ref().expect("aperture coupling");
        let l = fm.geometry[k as usize].length;
        if c.cubic[k as usize] {
            // kf = w^2/12: across 2 L (w^2/12) / w = L w / 6; along 2 w (w^2/12) / L = w^3 / (6 L).
            [
                (l * w / 6.0, l / 6.0),
                (w * w * w / (6.0 * l), w * w / (2.0 * l)),
            ]
        } else {
            let (w0, kf) = (fm.law[k as usize].aperture, c.permeability[k as usize]);
            [(2.0 * l * kf / w0, 0.0), (2.0 * w0 * kf / l, 0.0)]
        }
    }

    /// Transmissibility of DFM connection `k` with the apertures `ap(cell) = (w, dw/dopening)`,
    /// and its derivatives with respect to the mean openings of the fracture cells it depends on.
    pub fn connection_transmissibility(
        &self,
        k: u32,
        ap: &dyn Fn(u32) -> (f64, f64),
    ) -> (f64, Vec<(u32, f64)>) {
        let fr = self
            .flow
            .as_ref()
            .and_then(|f| f.fractures.as_ref())
            .expect("fractures");
        let c = &fr.dfm.connections[k as usize];
        let law = self
            .fmech
            .as_ref()
            .and_then(|fm| fm.coupling.as_ref().map(|cp| (fm, cp)))
            .and_then(|(fm, cp)| cp.connections[k as usize].as_ref().map(|l| (fm, l)));
        let Some((fm, law)) = law else {
            return (c.transmissibility, Vec::new());
        };
        match law {
            ConnLaw::MatrixFracture { inv_alpha_matrix } => {
                let (w, dw) = ap(c.b);
                let (a, da) = self.fracture_alphas(fm, c.b, w)[0];
                let t = 1.0 / (inv_alpha_matrix + 1.0 / a);
                (t, vec![(c.b, t * t / (a * a) * da * dw)])
            }
            ConnLaw::FractureFracture { group } => {
                let al: Vec<(f64, f64)> = group
                    .iter()
                    .map(|&g| {
                        let (w, dw) = ap(g);
                        let (a, da) = self.fracture_alphas(fm, g, w)[1];
                        (a, da * dw)
                    })
                    .collect();
                let sum: f64 = al.iter().map(|a| a.0).sum();
                let pos = |cell: u32| group.iter().position(|&g| g == cell).expect("in group");
                let (aa, ab) = (al[pos(c.a)].0, al[pos(c.b)].0);
                let t = aa * ab / sum;
                let d = group
                    .iter()
                    .zip(&al)
                    .map(|(&g, &(_, da))| {
                        let mut dt = -t / sum;
                        if g == c.a {
                            dt += ab / sum;
                        }
                        if g == c.b {
                            dt += aa / sum;
                        }
                        (g, dt * da)
                    })
                    .collect();
                (t, d)
            }
        }
    }

    /// [`System::connection_transmissibility`] at the state `x`.
    fn conn_transmissibility(&self, k: u32, x: &[f64]) -> (f64, Vec<(u32, f64)>) {
        self.connection_transmissibility(k, &|c| self.aperture(c, x))
    }

    /// Half-transmissibility of a prescribed-pressure fracture end of cell `fc` (given `alpha0` at
    /// w0) at `x`, and its derivative with respect to the cell's mean opening.
    fn boundary_alpha(&self, fc: u32, alpha0: f64, x: &[f64]) -> (f64, f64) {
        match &self.fmech {
            Some(fm) if fm.coupling.as_ref().is_some_and(|c| c.cubic[fc as usize]) => {
                let (w, dw) = self.aperture(fc, x);
                let (a, da) = self.fracture_alphas(fm, fc, w)[1];
                (a, da * dw)
            }
            _ => (alpha0, 0.0),
        }
    }

    /// Volume change `L (w - w^n)` of fracture cell `k` (0 without it) and `L`.
    fn volume_change(&self, k: u32, x: &[f64], x_old: &[f64]) -> (f64, f64) {
        match &self.fmech {
            Some(fm)
                if fm
                    .coupling
                    .as_ref()
                    .is_some_and(|c| c.volume_change[k as usize]) =>
            {
                let g = &fm.geometry[k as usize];
                let dw = interface::mean_opening(&self.face_values(fm, k, x), g)
                    - interface::mean_opening(&self.face_values(fm, k, x_old), g);
                (g.length * dw, g.length)
            }
            _ => (0.0, 0.0),
        }
    }

    /// The u columns of the fracture mass balance: volume change and aperture-dependent
    /// transmissibilities (`L_f` and the derivative of `T(w)`).
    fn aperture_jacobian(&self, x: &[f64], step: StepInfo, sink: &mut dyn MatSink) {
        let (Some(fm), Some(f)) = (&self.fmech, &self.flow) else {
            return;
        };
        let (Some(cp), Some(fr)) = (&fm.coupling, &f.fractures) else {
            return;
        };
        let sc = f.row_scale;
        let grad_cols = |g: u32, scale: f64| {
            let gr = interface::mean_opening_gradient(&fm.geometry[g as usize]);
            (self.face_rows(fm, g), gr.map(|v| v * scale))
        };
        for &k in &self.fracture_cells {
            let undrained_fixed = step.dt == 0.0 && fr.storage[k as usize] == 0.0;
            if cp.volume_change[k as usize] {
                // Zeros when the undrained step keeps pf = pf^n: a pattern independent of the step.
                let l = if undrained_fixed {
                    0.0
                } else {
                    fm.geometry[k as usize].length
                };
                let (cols, vals) = grad_cols(k, sc * l);
                sink.add(&[self.dofs.pf(k)], &cols, &vals);
            }
        }
        let dt = step.dt;
        for &k in &self.fracture_connections {
            let (_, derivs) = self.conn_transmissibility(k, x);
            let c = &fr.dfm.connections[k as usize];
            let (pa, xa, ga) = self.connection_end_a(f, fr, c, x);
            let gb = self.dofs.pf(c.b);
            // Flux per unit transmissibility (inserted even when zero: a fixed pattern).
            let unit = crate::physics::flow::face_flux(
                1.0,
                f.mobility,
                pa,
                self.pf_value(c.b, x),
                f.fluid_density,
                f.gravity,
                xa,
                fr.dfm.fracture_centres[c.b as usize],
            )
            .map(|r| r.0)
            .unwrap_or(0.0);
            for (g, dt_dw) in derivs {
                let (cols, vals) = grad_cols(g, sc * dt * unit * dt_dw);
                sink.add(&[ga], &cols, &vals);
                sink.add(&[gb], &cols, &vals.map(|v| -v));
            }
        }
        for &k in &self.fracture_boundary {
            let (fc, alpha0, pb, xe) = fr.boundary[k as usize];
            if !cp.cubic[fc as usize] {
                continue;
            }
            let (_, da) = self.boundary_alpha(fc, alpha0, x);
            let unit = crate::physics::flow::boundary_pressure_flux(
                1.0,
                f.mobility,
                self.pf_value(fc, x),
                pb,
                f.fluid_density,
                f.gravity,
                fr.dfm.fracture_centres[fc as usize],
                xe,
            )
            .map(|r| r.0)
            .unwrap_or(0.0);
            let (cols, vals) = grad_cols(fc, sc * dt * unit * da);
            sink.add(&[self.dofs.pf(fc)], &cols, &vals);
        }
    }
}

/// Exact preallocation from the mesh graph: for every owned row (global order within the rank), the
/// number of distinct columns inside / outside the rank's diagonal block. With `block_size` 2 the
/// counts are per 2x2 block row (mechanics-only scenes).
pub fn preallocation(
    mesh: &Mesh,
    dofs: &DofMap,
    tpfa: Option<&crate::physics::flow::Tpfa>,
    rank: usize,
    block_size: usize,
    extra_pairs: &[[i32; 2]],
) -> (Vec<i32>, Vec<i32>) {
    let has_u = dofs.fields.displacement;
    let has_p = dofs.fields.pressure;
    // Every (row, columns) the kernels may set.
    let each = |push: &mut dyn FnMut(i32, &[i32])| {
        for (c, t) in mesh.triangles.iter().enumerate() {
            let mut el = [0i32; 7];
            let mut m = 0;
            if has_u {
                for &v in t {
                    el[m] = dofs.u(v, 0);
                    el[m + 1] = dofs.u(v, 1);
                    m += 2;
                }
            }
            if has_p {
                el[m] = dofs.p(c as u32);
                m += 1;
            }
            for &r in &el[..m] {
                push(r, &el[..m]);
            }
        }
        if let Some(tp) = tpfa {
            for f in &tp.faces {
                let idx = [dofs.p(f.cells[0]), dofs.p(f.cells[1])];
                push(idx[0], &idx);
                push(idx[1], &idx);
            }
        }
        for g in dofs.extra_diagonal(rank) {
            push(g, &[g]);
        }
        for pair in extra_pairs {
            push(pair[0], pair);
            if pair[1] != pair[0] {
                push(pair[1], pair);
            }
        }
    };
    count_pattern(dofs.range(rank), dofs.global_size(), block_size, each)
}

/// Distinct columns per (block) row, in the diagonal block and outside it, for PETSc's
/// preallocation: `each` calls its argument with every (row, columns) the matrix may receive.
/// Rows outside `rows` (this rank's, which is also the diagonal block's column range) are
/// ignored; columns are below `ncols`. Two passes over `each` (count, then fill one CSR array)
/// and a marker per column instead of a sorted vector per row.
pub fn count_pattern(
    rows: (usize, usize),
    ncols: usize,
    block_size: usize,
    each: impl Fn(&mut dyn FnMut(i32, &[i32])),
) -> (Vec<i32>, Vec<i32>) {
    let (lo, hi) = rows;
    let n = hi - lo;
    let owned = |r: i32| r >= lo as i32 && r < hi as i32;
    // Columns per row as one CSR array (one allocation instead of one vector per row).
    let mut start = vec![0usize; n + 1];
    each(&mut |r, cs| {
        if owned(r) {
            start[r as usize - lo + 1] += cs.len();
        }
    });
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut cols = vec![0i32; start[n]];
    each(&mut |r, cs| {
        if owned(r) {
            let f = &mut fill[r as usize - lo];
            cols[*f..*f + cs.len()].copy_from_slice(cs);
            *f += cs.len();
        }
    });
    let nb = n / block_size;
    let mut d = vec![0i32; nb];
    let mut o = vec![0i32; nb];
    let (blo, bhi) = ((lo / block_size) as i32, (hi / block_size) as i32);
    // Distinct block columns of a block row: the last block row that counted each block column.
    let nbg = ncols.div_ceil(block_size);
    let mut counted_in = vec![u32::MAX; nbg];
    for br in 0..nb {
        let rows = start[br * block_size]..start[(br + 1) * block_size];
        for &c in &cols[rows] {
            let cb = c / block_size as i32;
            let seen = &mut counted_in[cb as usize];
            if *seen != br as u32 {
                *seen = br as u32;
                if cb >= blo && cb < bhi {
                    d[br] += 1;
                } else {
                    o[br] += 1;
                }
            }
        }
    }
    (d, o)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dof::{DofMap, Fields};
    use crate::mesh::BoundaryEdge;
    use crate::partition::Partition;
    use crate::physics::flow::{build_tpfa, CellCentre};

    /// A small irregular mesh of 6 nodes and 4 triangles with all boundary edges tagged (part 0 =
    /// bottom edges, part 1 = the rest).
    #[allow(clippy::field_reassign_with_default)]
    fn small_mesh() -> Mesh {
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

    fn system(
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
                let dfm = crate::physics::flow::dfm::build_dfm(
                    mesh,
                    &tpfa,
                    &|_| k,
                    &[([1, 4], 0)],
                    &props,
                )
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
                            (0..2).any(|c| {
                                dofs.u(v, c) as usize == g && d[2 * v as usize + c].is_some()
                            })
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
    fn coupled_on_one_rank() -> (Mesh, Partition, DofMap) {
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

    /// The field loads are computed once per time: a residual at a time already seen, after
    /// another time, is bit for bit that of a new system (and so of the loads computed anew).
    #[test]
    fn residual_reuses_its_field_loads_only_at_the_same_time() {
        let (mesh, part, dofs) = coupled_on_one_rank();
        let n = dofs.global_size();
        let r = |sys: &System, time: f64| {
            let m = sys.layout.global.len();
            let x: Vec<f64> = (0..m).map(|i| 1e-3 * (i as f64 - 4.0)).collect();
            let old = vec![0.0; m];
            let mut s = DenseSink::new_vector(n);
            sys.residual(&x, &old, StepInfo { dt: 5.0, time }, &mut s)
                .unwrap();
            s.data
        };
        let sys = system(&mesh, &dofs, &part, true, true);
        let (a, b, a2, b2) = (r(&sys, 5.0), r(&sys, 7.5), r(&sys, 5.0), r(&sys, 7.5));
        let fresh = |time| r(&system(&mesh, &dofs, &part, true, true), time);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a), bits(&fresh(5.0)));
        assert_eq!(bits(&a2), bits(&a));
        assert_eq!(bits(&b), bits(&fresh(7.5)));
        assert_eq!(bits(&b2), bits(&b));
        // Both loads depend on the time here, so the two residuals differ.
        assert_ne!(bits(&a), bits(&b));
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

    /// Rows 2..6 of an 8-column matrix (diagonal block: columns 2..6), with repeated columns,
    /// rows of another rank and, for block size 2, columns merged into blocks.
    #[test]
    fn count_pattern_counts_distinct_columns_inside_and_outside_the_diagonal_block() {
        let each = |push: &mut dyn FnMut(i32, &[i32])| {
            push(2, &[2, 3, 7]);
            push(2, &[3, 2, 0]);
            push(3, &[3]);
            push(4, &[1, 4, 5, 6]);
            push(5, &[5, 5, 5]);
            push(0, &[0, 1, 2]); // another rank's row
            push(7, &[7]);
        };
        let (d, o) = count_pattern((2, 6), 8, 1, each);
        assert_eq!(d, [2, 1, 2, 1]);
        assert_eq!(o, [2, 0, 2, 0]);
        // Blocks of two: block rows 1, 2 (rows 2-3, 4-5), block columns 0..4, diagonal 1..3.
        let (d, o) = count_pattern((2, 6), 8, 2, each);
        assert_eq!(d, [1, 1]);
        assert_eq!(o, [2, 2]);
    }
}
