//! What `fracporo bench` and `fracporo validate` share: a run of the binary ([`Point`]: a case,
//! `--set` overrides read from TOML tables, a recipe, a rank count, PETSc options), its command
//! line, the child `fracporo run` process and what it leaves in its directory (the summary, peak
//! memory and CPU time, the stdout [`Probe`](super::Probe)), and the command-line reading of both
//! commands.

mod args;
mod child;
mod point;

pub use args::{current_exe, flags_text, Args};
pub use child::{
    fastest_run, reuse_point, run_dir, run_point, runs_per_point, runs_text, total_dofs,
    PointResult, Run,
};
pub use point::{
    announce, command_line, flatten, merge, parse_toml, sets_of, shell_quote, shown_command,
    value_text, Missing, Point,
};

/// `YYYY-MM-DD HH:MM UTC` of the current time.
pub fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs()) as i64;
    let (y, m, d) = civil_from_days(secs.div_euclid(86_400));
    let s = secs.rem_euclid(86_400);
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02} UTC",
        s / 3600,
        s / 60 % 60
    )
}

/// Gregorian date of a day count from 1970-01-01 (H. Hinnant's `civil_from_days`).
pub fn civil_from_days(days: i64) -> (i64, u32, u32) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (yoe + era * 400 + i64::from(m <= 2), m, d)
}
