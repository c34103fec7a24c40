//! The time-step schedule of a [`Time`].

use super::Time;

/// Relative tolerance (of `time.end`) within which a step end snaps onto an output time or the
/// end, and the smallest gap allowed between output times.
pub(crate) const SNAP: f64 = 1e-9;

impl Time {
    /// `steps` equal steps to `end`, no output times, no cap, not adaptive.
    pub fn fixed(end: f64, steps: usize) -> Time {
        Time {
            end,
            steps,
            first_step: None,
            growth: 1.0,
            max_step: None,
            output_times: Vec::new(),
            adaptive: None,
        }
    }

    /// The step end times `t_1 < t_2 < ... < t_N = end` (the first step starts at `t = 0`).
    ///
    /// - Fixed steps (`first_step` absent): the grid `k * end / steps`.
    /// - Geometric (`first_step` given; `steps` ignored): `dt_0 = first_step`,
    ///   `dt_{k+1} = growth * dt_k`; the last step is clipped to `end`.
    ///
    /// Every step is capped by `max_step` (fixed grid intervals are split into equal pieces),
    /// and every output time is included exactly: a step that would pass one is shortened to
    /// end on it (the geometric sequence of nominal sizes carries on regardless). A step end
    /// within `1e-9 * end` of an output time or of `end` snaps onto it.
    ///
    /// A validated case has at most [`super::MAX_STEPS`] steps.
    pub fn schedule(&self) -> Vec<f64> {
        self.schedule_limited(usize::MAX).unwrap_or_default()
    }

    /// The nominal first step: `first_step`, or `end / steps`, capped by `max_step`.
    pub fn initial_step(&self) -> f64 {
        let dt = self
            .first_step
            .unwrap_or(self.end / self.steps.max(1) as f64);
        match self.max_step {
            Some(m) if m > 0.0 => dt.min(m),
            _ => dt,
        }
    }

    /// The schedule, or `None` when it has more than `limit` steps (or `end` is not a positive
    /// finite number).
    pub(crate) fn schedule_limited(&self, limit: usize) -> Option<Vec<f64>> {
        let end = self.end;
        if !(end.is_finite() && end > 0.0) {
            return None;
        }
        let tol = SNAP * end;
        let mut targets: Vec<f64> = self
            .output_times
            .iter()
            .copied()
            .filter(|&t| t > tol && t < end - tol)
            .collect();
        targets.push(end);
        let cap = match self.max_step {
            Some(m) if m > 0.0 => m,
            _ => f64::INFINITY,
        };
        let mut out: Vec<f64> = Vec::new();
        match self.first_step {
            None => {
                let n = self.steps.max(1);
                if n > limit {
                    return None;
                }
                let grid = (1..n)
                    .map(|k| end * k as f64 / n as f64)
                    .chain(std::iter::once(end));
                // Merge the grid with the targets; targets win over grid points next to them.
                let mut knots: Vec<f64> = Vec::with_capacity(n + targets.len());
                let mut ti = 0;
                for g in grid {
                    while ti < targets.len() && targets[ti] <= g + tol {
                        push_after(&mut knots, targets[ti], tol, true);
                        ti += 1;
                    }
                    push_after(&mut knots, g, tol, false);
                }
                let mut count = 0.0;
                let mut t0 = 0.0;
                for &t1 in &knots {
                    let pieces = ((t1 - t0) / cap - SNAP).ceil().max(1.0);
                    count += pieces;
                    if count > limit as f64 {
                        return None;
                    }
                    let m = pieces as usize;
                    for j in 1..m {
                        out.push(t0 + (t1 - t0) * j as f64 / m as f64);
                    }
                    out.push(t1);
                    t0 = t1;
                }
            }
            Some(dt0) => {
                if !(dt0.is_finite() && dt0 > 0.0) {
                    return None;
                }
                let growth = self.growth.max(1.0);
                let mut dt = dt0;
                let mut t = 0.0;
                let mut ti = 0;
                while ti < targets.len() {
                    let target = targets[ti];
                    let step = dt.min(cap);
                    let next = if t + step >= target - tol {
                        ti += 1;
                        target
                    } else {
                        t + step
                    };
                    out.push(next);
                    if out.len() > limit {
                        return None;
                    }
                    t = next;
                    dt *= growth;
                }
            }
        }
        Some(out)
    }
}

/// Append `t` to the increasing list `knots` unless it is within `tol` of the last knot; a
/// `strong` knot (an output time or the end) replaces a weak last knot next to it.
fn push_after(knots: &mut Vec<f64>, t: f64, tol: f64, strong: bool) {
    match knots.last_mut() {
        Some(last) if t <= *last + tol => {
            if strong {
                *last = t;
            }
        }
        _ => knots.push(t),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn time(end: f64, steps: usize) -> Time {
        Time::fixed(end, steps)
    }

    #[test]
    fn fixed_steps() {
        assert_eq!(time(2.0, 4).schedule(), [0.5, 1.0, 1.5, 2.0]);
        assert_eq!(time(1.0, 1).schedule(), [1.0]);
    }

    #[test]
    fn geometric_clipped_at_end() {
        let t = Time {
            first_step: Some(1.0),
            growth: 2.0,
            ..time(10.0, 99)
        };
        assert_eq!(t.schedule(), [1.0, 3.0, 7.0, 10.0]);
    }

    #[test]
    fn output_times_are_hit_exactly() {
        let t = Time {
            output_times: vec![0.3, 1.0],
            ..time(1.0, 2)
        };
        assert_eq!(t.schedule(), [0.3, 0.5, 1.0]);
        let t = Time {
            first_step: Some(1.0),
            growth: 2.0,
            output_times: vec![2.0, 5.0],
            ..time(10.0, 1)
        };
        // Nominal sizes 1, 2, 4, 8: ends 1, 2 (cut), 5 (cut), 10 (clipped).
        assert_eq!(t.schedule(), [1.0, 2.0, 5.0, 10.0]);
    }

    #[test]
    fn max_step_caps() {
        let t = Time {
            max_step: Some(0.4),
            ..time(1.0, 2)
        };
        assert_eq!(t.schedule(), [0.25, 0.5, 0.75, 1.0]);
        let t = Time {
            first_step: Some(1.0),
            growth: 3.0,
            max_step: Some(2.0),
            ..time(6.0, 1)
        };
        assert_eq!(t.schedule(), [1.0, 3.0, 5.0, 6.0]);
    }

    #[test]
    fn limit() {
        let t = Time {
            first_step: Some(1e-3),
            ..time(10.0, 1)
        };
        assert!(t.schedule_limited(100).is_none());
        assert_eq!(t.schedule_limited(20_000).map(|s| s.len()), Some(10_000));
    }
}
