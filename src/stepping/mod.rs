//! Time stepping.
//!
//! - `stepper`: time-step control, pure: which step to try next, what to do after a success or a
//!   failure ([`Stepper`]).
//! - `driver`: the time loop of a run (collective): the undrained step, the schedule with step
//!   cuts, the quantities and the output at the output times.
//! - `balance`: the mass balance of the flow rows, measured and refined at every converged step.

mod balance;
mod driver;
mod stepper;

pub use balance::{MassBalance, DEFAULT_BALANCE_TOL};
pub use driver::{run, Context, Outcome, Timer};
pub use stepper::*;
