//! `[time]`: the end time and the fixed schedule or the adaptive controller.

use super::super::raw::RawTime;
use super::super::{
    Adaptive, CaseError, Ctx, Time, DEFAULT_CUT, DEFAULT_DT_MIN_FRACTION, DEFAULT_EASY_NEWTON,
    DEFAULT_GROW, MAX_STEPS,
};
use super::check::{num, positive};

pub(super) fn time(ctx: &Ctx, t: Option<RawTime>) -> Result<Time, CaseError> {
    let Some(t) = t else {
        return Ok(Time::fixed(1.0, 1));
    };
    let end = positive(ctx, "time.end", t.end.unwrap_or(1.0), " in s")?;
    let steps = t.steps.unwrap_or(1);
    if steps < 1 {
        return Err(ctx.invalid(
            "time.steps",
            format!("must be at least 1, got {steps}"),
            "give a number of steps >= 1",
        ));
    }
    let steps = usize::try_from(steps)
        .ok()
        .filter(|&s| s <= MAX_STEPS)
        .ok_or_else(|| {
            ctx.invalid(
                "time.steps",
                format!("{steps} is more than the limit of {MAX_STEPS} steps"),
                "give fewer steps",
            )
        })?;
    let first_step = t
        .first_step
        .map(|x| positive(ctx, "time.first_step", x, " in s, e.g. 1.0e-3"))
        .transpose()?;
    let growth = t.growth.unwrap_or(1.0);
    if !(growth.is_finite() && growth >= 1.0) {
        return Err(ctx.invalid(
            "time.growth",
            format!("must be a finite number >= 1, got {}", num(growth)),
            "give a growth factor such as 1.2 (1 = constant steps)",
        ));
    }
    if growth != 1.0 && first_step.is_none() {
        return Err(ctx.invalid(
            "time.growth",
            "has no effect without time.first_step (steps are then end/steps)",
            "add `first_step = 1.0e-3` under [time], or remove growth",
        ));
    }
    let max_step = t
        .max_step
        .map(|x| positive(ctx, "time.max_step", x, " in s"))
        .transpose()?;
    let output_times = t.output_times.clone().unwrap_or_default();
    let tol = super::super::schedule::SNAP * end;
    let mut prev = 0.0;
    for (i, &x) in output_times.iter().enumerate() {
        let key = format!("time.output_times.{i}");
        if !(x.is_finite() && x > 0.0 && x <= end) {
            return Err(ctx.invalid(
                &key,
                format!("{} is outside (0, end] = (0, {}]", num(x), num(end)),
                "list output times after 0 and no later than time.end",
            ));
        }
        if x <= prev + tol {
            return Err(ctx.invalid(
                &key,
                format!(
                    "{} does not come after the previous time {}",
                    num(x),
                    num(prev)
                ),
                "list output times in strictly increasing order, without repeats",
            ));
        }
        if x < end && x > end - tol {
            return Err(ctx.invalid(
                &key,
                format!(
                    "{} is too close to time.end = {} to be a separate step",
                    num(x),
                    num(end)
                ),
                "use time.end itself, or an earlier time",
            ));
        }
        prev = x;
    }
    let time = Time {
        end,
        steps,
        first_step,
        growth,
        max_step,
        output_times,
        adaptive: None,
    };
    let adaptive = adaptive(ctx, &t, &time)?;
    if adaptive.is_some() {
        // The controller chooses the steps; it stops at MAX_STEPS accepted steps itself.
        return Ok(Time { adaptive, ..time });
    }
    if time.schedule_limited(MAX_STEPS).is_none() {
        let key = if first_step.is_some() {
            "time.first_step"
        } else if max_step.is_some() {
            "time.max_step"
        } else {
            "time.steps"
        };
        return Err(ctx.invalid(
            key,
            format!("the schedule would take more than {MAX_STEPS} steps"),
            "give larger steps (time.first_step, time.growth, time.max_step)",
        ));
    }
    Ok(time)
}

/// The adaptive controller's settings (`time.adaptive = true`), checked against the schedule keys.
fn adaptive(ctx: &Ctx, t: &RawTime, time: &Time) -> Result<Option<Adaptive>, CaseError> {
    let on = t.adaptive.unwrap_or(false);
    if !on {
        let given = [
            ("time.dt_min", t.dt_min.is_some()),
            ("time.dt_max", t.dt_max.is_some()),
            ("time.grow", t.grow.is_some()),
            ("time.cut", t.cut.is_some()),
            ("time.easy_newton", t.easy_newton.is_some()),
            ("time.easy_krylov", t.easy_krylov.is_some()),
        ];
        if let Some((key, _)) = given.iter().find(|(_, g)| *g) {
            return Err(ctx.invalid(
                key,
                "has no effect without adaptive time stepping",
                "add `adaptive = true` under [time], or remove the key",
            ));
        }
        return Ok(None);
    }
    if time.growth != 1.0 {
        return Err(ctx.invalid(
            "time.growth",
            "is the growth of the fixed geometric schedule; with time.adaptive the step grows by time.grow after easy steps",
            "remove `growth` (use `grow = 1.5` under [time])",
        ));
    }
    let first = time.initial_step();
    let dt_max = match t.dt_max {
        Some(x) => positive(ctx, "time.dt_max", x, " in s")?,
        None => time.max_step.unwrap_or(time.end).min(time.end),
    };
    let dt_min = match t.dt_min {
        Some(x) => positive(ctx, "time.dt_min", x, " in s")?,
        None => (DEFAULT_DT_MIN_FRACTION * first).min(dt_max),
    };
    if dt_min > dt_max {
        return Err(ctx.invalid(
            "time.dt_min",
            format!(
                "{} is larger than time.dt_max = {}",
                num(dt_min),
                num(dt_max)
            ),
            "give dt_min <= dt_max",
        ));
    }
    if dt_min > first {
        return Err(ctx.invalid(
            "time.dt_min",
            format!(
                "{} is larger than the first step {} (time.first_step, or time.end / time.steps)",
                num(dt_min),
                num(first)
            ),
            "give a dt_min below the first step, or a larger first step",
        ));
    }
    if time.end / dt_min > 1e15 {
        return Err(ctx.invalid(
            "time.dt_min",
            format!(
                "{} is below 1e-15 * time.end = {}: such a step does not advance the time in floating point",
                num(dt_min),
                num(time.end)
            ),
            "give a larger dt_min",
        ));
    }
    let grow = t.grow.unwrap_or(DEFAULT_GROW);
    if !(grow.is_finite() && grow > 1.0) {
        return Err(ctx.invalid(
            "time.grow",
            format!("must be a finite number > 1, got {}", num(grow)),
            "give a growth factor after easy steps such as 1.5",
        ));
    }
    let cut = t.cut.unwrap_or(DEFAULT_CUT);
    if !(cut.is_finite() && cut > 0.0 && cut < 1.0) {
        return Err(ctx.invalid(
            "time.cut",
            format!("must be a number in (0, 1), got {}", num(cut)),
            "give the factor a failed step is shortened by, such as 0.5",
        ));
    }
    let count = |key: &str, v: i64| -> Result<usize, CaseError> {
        usize::try_from(v).ok().filter(|&n| n >= 1).ok_or_else(|| {
            ctx.invalid(
                key,
                format!("must be an integer >= 1, got {v}"),
                "give an iteration count >= 1",
            )
        })
    };
    let easy_newton = match t.easy_newton {
        Some(v) => count("time.easy_newton", v)?,
        None => DEFAULT_EASY_NEWTON,
    };
    let easy_krylov = t
        .easy_krylov
        .map(|v| count("time.easy_krylov", v))
        .transpose()?;
    Ok(Some(Adaptive {
        dt_min,
        dt_max,
        grow,
        cut,
        easy_newton,
        easy_krylov,
    }))
}
