//! The field loads of the residual (body-force field, source field), computed once per time.

/// The loads that depend on position and time only, per owned cell, at one time: the element
/// vectors of a body-force field and the quadrature of a source field (7-point rules of an
/// arbitrary function, the most expensive part of the residual of a manufactured solution: 1.4 s of
/// a 1.1M-triangle poroelastic residual evaluation). Every Newton iteration, line search and mass
/// balance of a step evaluates the residual at the same time: these are computed once per time
/// and give the same bits.
#[derive(Default)]
pub(super) struct FieldLoads {
    pub(super) body: PerTime<[f64; 6]>,
    /// (area, mean of the source over the cell).
    pub(super) source: PerTime<(f64, f64)>,
}

/// Values per owned cell at one time, computed again only for another time.
pub(super) struct PerTime<T> {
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
    pub(super) fn at(&mut self, time: f64, cells: &[u32], f: impl FnMut(u32) -> T) -> &[T] {
        if self.time != Some(time.to_bits()) {
            self.values.clear();
            self.values.extend(cells.iter().copied().map(f));
            self.time = Some(time.to_bits());
        }
        &self.values
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::{coupled_on_one_rank, system};
    use super::super::{DenseSink, StepInfo, System};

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
}
