//! Time-step control, pure: which step to try next, what to do after a success or a failure.
//!
//! Two modes share one interface ([`Stepper`]):
//! - **fixed**: the case's schedule (`Time::schedule`); a failed step is retried with half its
//!   length, up to [`FIXED_MAX_CUTS`] times per scheduled step, and the sub-steps continue at the
//!   cut length up to the scheduled step end; the next scheduled step starts afresh.
//! - **adaptive** (`time.adaptive = true`, [`crate::case::Adaptive`]): the step starts at the
//!   schedule's first step, is multiplied by `cut` after a failure and by `grow` after an easy
//!   step, within `[dt_min, dt_max]`. Output times and the end are hit exactly: a step that would
//!   pass one ends on it, and one that would leave less than a step before it is split in two
//!   equal halves (no slivers).

use crate::case::{Adaptive, Time};

/// Cuts allowed per scheduled step in fixed mode (halving each time).
pub const FIXED_MAX_CUTS: usize = 12;

/// A step end within this fraction of `end` of a target is snapped onto it.
const SNAP: f64 = 1e-12;

enum Mode {
    /// `max_cuts` halvings per scheduled step.
    Fixed {
        max_cuts: usize,
    },
    Adaptive(Adaptive),
}

/// Where the time loop stands.
pub struct Stepper {
    mode: Mode,
    /// Step ends that must be hit exactly, increasing, the last one the end time.
    targets: Vec<f64>,
    next: usize,
    t: f64,
    /// Nominal step length.
    dt: f64,
    /// Cuts since the last accepted step (adaptive) or in the current scheduled step (fixed).
    cuts: usize,
    /// Total number of failed attempts.
    pub total_cuts: usize,
    tol: f64,
}

/// An accepted step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Accepted {
    /// Time at the end of the step (exactly the target when it ends on one).
    pub t: f64,
    /// This step completes a step of the run's record: a scheduled step (fixed mode) or any
    /// accepted step (adaptive mode).
    pub closes_step: bool,
    /// The step ends on a target (an output time or the end).
    pub on_target: bool,
}

/// Why the run cannot go on.
#[derive(Debug, Clone, PartialEq)]
pub struct GiveUp {
    /// Time at the start of the failed step (s).
    pub t: f64,
    /// Length of the last failed attempt (s).
    pub dt: f64,
    /// Failed attempts since the last accepted step (or in this scheduled step).
    pub cuts: usize,
    /// Why no further attempt is made.
    pub why: String,
}

impl Stepper {
    /// The controller for a case's time stepping. `static_solve` (no flow): one step to `end`
    /// that is not cut.
    pub fn new(time: &Time, static_solve: bool) -> Stepper {
        let tol = SNAP * time.end;
        let (mode, targets, dt) = match (&time.adaptive, static_solve) {
            (_, true) => (Mode::Fixed { max_cuts: 0 }, vec![time.end], time.end),
            (Some(a), false) => {
                let mut targets: Vec<f64> = time
                    .output_times
                    .iter()
                    .copied()
                    .filter(|&t| t < time.end - tol)
                    .collect();
                targets.push(time.end);
                let dt = time.initial_step().min(a.dt_max);
                (Mode::Adaptive(a.clone()), targets, dt)
            }
            (None, false) => {
                let s = time.schedule();
                let dt = s.first().copied().unwrap_or(time.end);
                (
                    Mode::Fixed {
                        max_cuts: FIXED_MAX_CUTS,
                    },
                    s,
                    dt,
                )
            }
        };
        Stepper {
            mode,
            targets,
            next: 0,
            t: 0.0,
            dt,
            cuts: 0,
            total_cuts: 0,
            tol,
        }
    }

    /// Whether the end has been reached.
    pub fn done(&self) -> bool {
        self.next >= self.targets.len()
    }

    /// Current time (s).
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The number of steps in the record when it is known in advance (fixed mode).
    pub fn planned_steps(&self) -> Option<usize> {
        match self.mode {
            Mode::Fixed { .. } => Some(self.targets.len()),
            Mode::Adaptive(_) => None,
        }
    }

    fn target(&self) -> f64 {
        self.targets[self.next]
    }

    /// The length of the next attempt (s), > 0. Call only when not [`Stepper::done`].
    pub fn propose(&self) -> f64 {
        let remaining = self.target() - self.t;
        if self.dt >= remaining - self.tol {
            remaining
        } else if matches!(self.mode, Mode::Adaptive(_)) && self.dt > 0.5 * remaining {
            0.5 * remaining
        } else {
            self.dt
        }
    }

    /// Accepts a converged attempt of length `step` (from [`Stepper::propose`]) that took `newton`
    /// Newton and `krylov` Krylov iterations.
    pub fn accept(&mut self, step: f64, newton: usize, krylov: usize) -> Accepted {
        let target = self.target();
        let on_target = self.t + step >= target - self.tol;
        self.t = if on_target { target } else { self.t + step };
        let closes_step = match &self.mode {
            Mode::Fixed { .. } => on_target,
            Mode::Adaptive(a) => {
                let easy = self.cuts == 0
                    && newton <= a.easy_newton
                    && a.easy_krylov.map_or(true, |k| krylov <= k);
                if easy {
                    self.dt = (self.dt * a.grow).min(a.dt_max);
                }
                true
            }
        };
        if on_target {
            self.next += 1;
            if let (Mode::Fixed { .. }, false) = (&self.mode, self.done()) {
                // The next scheduled step starts afresh.
                self.dt = self.target() - self.t;
                self.cuts = 0;
            }
        }
        if matches!(self.mode, Mode::Adaptive(_)) {
            self.cuts = 0;
        }
        Accepted {
            t: self.t,
            closes_step,
            on_target,
        }
    }

    /// Records a failed attempt of length `step`: the next attempt is shorter, or the run gives up.
    pub fn reject(&mut self, step: f64) -> Result<(), GiveUp> {
        self.cuts += 1;
        self.total_cuts += 1;
        let give_up = |why: String, cuts: usize| GiveUp {
            t: self.t,
            dt: step,
            cuts,
            why,
        };
        match &self.mode {
            Mode::Fixed { max_cuts } => {
                if self.cuts > *max_cuts {
                    let why = if *max_cuts == 0 {
                        "a static solve is not cut".to_string()
                    } else {
                        format!("at most {max_cuts} step cuts per scheduled step")
                    };
                    return Err(give_up(why, self.cuts));
                }
                self.dt = 0.5 * step;
            }
            Mode::Adaptive(a) => {
                let next = a.cut * step;
                if next < a.dt_min {
                    return Err(give_up(
                        format!(
                            "the next attempt, {next:e} s, would be below time.dt_min = {:e} s",
                            a.dt_min
                        ),
                        self.cuts,
                    ));
                }
                self.dt = next;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn time(end: f64, steps: usize, outputs: Vec<f64>, adaptive: Option<Adaptive>) -> Time {
        Time {
            output_times: outputs,
            adaptive,
            ..Time::fixed(end, steps)
        }
    }

    fn control(dt_min: f64, dt_max: f64) -> Adaptive {
        Adaptive {
            dt_min,
            dt_max,
            grow: 2.0,
            cut: 0.5,
            easy_newton: 2,
            easy_krylov: Some(10),
        }
    }

    /// Runs to the end; `fails(t, dt)` says whether an attempt fails. Returns the accepted
    /// (t, dt) pairs or the give-up.
    fn drive(
        s: &mut Stepper,
        fails: impl Fn(f64, f64) -> bool,
        iters: impl Fn(f64) -> (usize, usize),
    ) -> Result<Vec<(f64, f64)>, GiveUp> {
        let mut out = Vec::new();
        while !s.done() {
            let dt = s.propose();
            assert!(dt > 0.0);
            if fails(s.time(), dt) {
                s.reject(dt)?;
            } else {
                let (n, k) = iters(dt);
                let a = s.accept(dt, n, k);
                out.push((a.t, dt));
            }
        }
        Ok(out)
    }

    #[test]
    fn fixed_follows_schedule_and_halves() {
        let t = time(1.0, 4, vec![], None);
        let mut s = Stepper::new(&t, false);
        let steps = drive(&mut s, |_, dt| dt > 0.2, |_| (1, 1)).unwrap();
        // Each 0.25 step fails once and is done as two halves.
        assert_eq!(steps.len(), 8);
        assert_eq!(s.total_cuts, 4);
        assert_eq!(steps.last().unwrap().0, 1.0);
        assert!(steps.iter().all(|&(_, dt)| (dt - 0.125).abs() < 1e-15));
    }

    #[test]
    fn fixed_gives_up_after_max_cuts() {
        let t = time(1.0, 1, vec![], None);
        let mut s = Stepper::new(&t, false);
        let e = drive(&mut s, |_, _| true, |_| (1, 1)).unwrap_err();
        assert_eq!(e.cuts, FIXED_MAX_CUTS + 1);
        assert_eq!(e.t, 0.0);
    }

    #[test]
    fn adaptive_grows_hits_outputs_and_caps() {
        let t = time(10.0, 100, vec![0.35, 3.0], Some(control(1e-3, 2.0)));
        let mut s = Stepper::new(&t, false);
        let steps = drive(&mut s, |_, _| false, |_| (1, 1)).unwrap();
        let ts: Vec<f64> = steps.iter().map(|x| x.0).collect();
        assert!(ts.contains(&0.35) && ts.contains(&3.0) && ts.last() == Some(&10.0));
        assert!(steps.iter().all(|&(_, dt)| dt <= 2.0 + 1e-15));
        // Steps 0.1, then 0.2 would leave 0.05 before 0.35: the 0.25 left are split into two
        // halves; far fewer steps than the 100 of fixed stepping.
        assert!(steps.len() < 20, "{steps:?}");
        let d: Vec<f64> = steps.iter().map(|x| x.1).collect();
        assert!(
            (d[0] - 0.1).abs() < 1e-15 && (d[1] - 0.125).abs() < 1e-15,
            "{d:?}"
        );
        assert!((d[2] - 0.125).abs() < 1e-15 && d[3] > d[2], "{d:?}");
        // No sliver: every step before a target is at least half the nominal step there.
        assert!(d.iter().all(|&x| x > 0.02), "{d:?}");
    }

    #[test]
    fn adaptive_does_not_grow_after_hard_steps() {
        let t = time(1.0, 10, vec![], Some(control(1e-6, 1.0)));
        let mut s = Stepper::new(&t, false);
        let steps = drive(&mut s, |_, _| false, |_| (1, 11)).unwrap();
        assert_eq!(steps.len(), 10);
    }

    #[test]
    fn adaptive_cuts_and_retries() {
        // Attempts longer than 0.3 fail: the controller settles between 0.15 and 0.3.
        let t = time(4.0, 40, vec![], Some(control(1e-3, 4.0)));
        let mut s = Stepper::new(&t, false);
        let steps = drive(&mut s, |_, dt| dt > 0.3, |_| (1, 1)).unwrap();
        assert!(s.total_cuts > 0);
        assert_eq!(steps.last().unwrap().0, 4.0);
        assert!(steps.iter().all(|&(_, dt)| dt <= 0.3));
    }

    #[test]
    fn adaptive_gives_up_below_dt_min() {
        let t = time(1.0, 10, vec![], Some(control(0.04, 1.0)));
        let mut s = Stepper::new(&t, false);
        let e = drive(&mut s, |t, _| t >= 0.3 - 1e-12, |_| (1, 1)).unwrap_err();
        assert!((e.t - 0.3).abs() < 1e-12, "{e:?}");
        assert!(e.dt < 0.08 && e.why.contains("dt_min"), "{e:?}");
    }

    #[test]
    fn static_solve_is_not_cut() {
        let t = time(1.0, 10, vec![], None);
        let mut s = Stepper::new(&t, true);
        assert_eq!(s.propose(), 1.0);
        assert!(s.reject(1.0).is_err());
    }
}
