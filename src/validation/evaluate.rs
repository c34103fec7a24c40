//! The runs of a row file, each distinct run once as a child `fracporo run` (through the bench
//! [`runner`](crate::bench::runner)), and each row's value, reference, error and [`Verdict`]
//! from them.

use super::quantity::{error_of, measure, pick, scaled, ErrorKind, Key, Measured};
use super::rows::{Reference, Row, RunSpec};
use super::table::fmt_num;
use crate::bench::runner::{announce, run_point};
use std::path::{Path, PathBuf};

/// The outcome of one run.
pub(super) struct RunOutcome {
    pub(super) spec: RunSpec,
    pub(super) dir: PathBuf,
    /// The parsed `summary.json`, or why the run failed.
    pub(super) summary: Result<serde_json::Value, String>,
    pub(super) process_wall_s: f64,
}

impl RunOutcome {
    fn json(&self) -> Result<&serde_json::Value, String> {
        self.summary
            .as_ref()
            .map_err(|e| format!("run failed: {e}"))
    }
    pub(super) fn dofs(&self) -> Option<u64> {
        let d = self.summary.as_ref().ok()?["dofs"].as_object()?;
        Some(d.values().filter_map(serde_json::Value::as_u64).sum())
    }
    pub(super) fn h_max(&self) -> Option<f64> {
        self.summary.as_ref().ok()?["mesh"]["h_max"].as_f64()
    }
    pub(super) fn wall(&self) -> Option<f64> {
        self.summary.as_ref().ok()?["wall_time_s"]["total"].as_f64()
    }
}

/// Runs `spec` as run `k` of `n` in `work/run_k`.
pub(super) fn execute(exe: &str, spec: &RunSpec, k: usize, n: usize, work: &Path) -> RunOutcome {
    let dir_name = format!("run_{k}");
    announce(k + 1, n, &spec.case, spec, "");
    let r = run_point(exe, spec, &dir_name, work);
    let dir = work.join(&dir_name);
    // The summary the runner read, as JSON: the rows name its keys by their dotted paths.
    let summary = match (&r.summary, r.ok) {
        (Some(s), true) => serde_json::to_value(s).map_err(|e| e.to_string()),
        _ => Err(r.message.clone()),
    };
    match &summary {
        Ok(s) => eprintln!(
            "ok: {:.3} s",
            s["wall_time_s"]["total"].as_f64().unwrap_or(f64::NAN)
        ),
        Err(e) => eprintln!("FAILED: {e}"),
    }
    RunOutcome {
        spec: spec.clone(),
        dir,
        summary,
        process_wall_s: r.process_wall_s,
    }
}

/// A row's cells and verdict.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// No target given.
    Measured,
    Pass,
    Miss,
    /// The row could not be measured (message).
    Failed(String),
    Skipped,
}

/// What the table shows of a row.
pub(super) struct RowOut {
    pub(super) value: String,
    pub(super) reference: String,
    pub(super) error: Option<f64>,
    pub(super) verdict: Verdict,
    /// Index of the row's run in the run list (None when skipped).
    pub(super) run: Option<usize>,
}

fn find(runs: &[RunOutcome], spec: &RunSpec) -> Option<usize> {
    runs.iter().position(|r| &r.spec == spec)
}

fn with_unit(x: f64, unit: &str) -> String {
    if unit.is_empty() {
        fmt_num(x)
    } else {
        format!("{} {unit}", fmt_num(x))
    }
}

fn describe_run(row: &Row, spec: &RunSpec, o: &RunOutcome) -> String {
    let mut parts = Vec::new();
    if spec.case != row.run.case {
        parts.push(format!("`{}`", spec.case));
    }
    let changed: Vec<String> = spec
        .sets
        .iter()
        .filter(|kv| !row.run.sets.contains(kv))
        .map(|(k, v)| format!("`{k}={v}`"))
        .collect();
    if !changed.is_empty() {
        parts.push(changed.join(", "));
    }
    let size = match (o.dofs(), o.h_max()) {
        (Some(d), Some(h)) => format!(": {d} DOFs, h_max {}", fmt_num(h)),
        _ => String::new(),
    };
    format!("own run with {}{size}", parts.join(", "))
}

/// The cells and verdict of a row from the runs.
pub(super) fn evaluate(row: &Row, runs: &[RunOutcome]) -> RowOut {
    let run = find(runs, &row.run);
    let mut out = RowOut {
        value: String::new(),
        reference: match &row.reference {
            Reference::Text(s) => s.clone(),
            Reference::Number(x) => with_unit(*x, &row.unit),
            _ => String::new(),
        },
        error: None,
        verdict: Verdict::Failed(String::new()),
        run,
    };
    let o = &runs[run.expect("every measured row has run")];
    let result = (|| -> Result<(), String> {
        let json = o.json()?;
        let read = |key: &Key, o: &RunOutcome, json: &serde_json::Value| {
            measure(key, json, &o.dir)
                .map(|m| scaled(m, row.scale))
                .map_err(|e| format!("summary of `{}` ({}) {e}", o.spec.case, o.dir.display()))
        };
        let v = read(&row.value, o, json)?;
        let shown = |m: &Measured| -> Result<String, String> {
            Ok(match (pick(m, row.select)?, m) {
                (Some(x), _) => with_unit(x, &row.unit),
                (None, Measured::Profile(p)) => format!("profile, {} samples", p.len()),
                (None, _) => String::new(),
            })
        };
        let r = match &row.reference {
            Reference::Text(_) | Reference::Number(_) => None,
            Reference::Key(k) => Some(read(k, o, json)?),
            Reference::Run(spec) => {
                let ro = &runs[find(runs, spec).expect("reference runs are planned")];
                let rj = ro.json().map_err(|e| format!("reference {e}"))?;
                Some(read(&row.value, ro, rj)?)
            }
        };
        out.value = if row.error == ErrorKind::Value {
            "—".into()
        } else {
            shown(&v)?
        };
        if let Some(r) = &r {
            let what = match &row.reference {
                Reference::Run(spec) => {
                    describe_run(row, spec, &runs[find(runs, spec).expect("planned")])
                }
                Reference::Key(k) => format!("`{}`", k.text()),
                _ => String::new(),
            };
            let what = row.source.clone().map_or(what.clone(), |s| {
                if matches!(row.reference, Reference::Run(_)) {
                    format!("{s}; {what}")
                } else {
                    s
                }
            });
            out.reference = match shown(r)?.as_str() {
                "" => what,
                x if x.starts_with("profile") => what,
                x => format!("{x} ({what})"),
            };
        } else if let (Reference::Number(_), Some(s)) = (&row.reference, &row.source) {
            out.reference = format!("{} ({s})", out.reference);
        }
        let rr = r.unwrap_or(match row.reference {
            Reference::Number(x) => Measured::Scalar(x),
            _ => Measured::Scalar(f64::NAN),
        });
        let e = error_of(row.error, &v, &rr, row.select)?;
        if !e.is_finite() {
            return Err(format!("the error is not a finite number ({e})"));
        }
        out.error = Some(e);
        out.verdict = match row.target {
            None => Verdict::Measured,
            Some(t) if e <= t => Verdict::Pass,
            Some(_) => Verdict::Miss,
        };
        Ok(())
    })();
    if let Err(e) = result {
        out.verdict = Verdict::Failed(e);
    }
    out
}
