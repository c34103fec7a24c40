//! What a validation row reads from a run and how it compares it: a summary [`Key`] (a number, a
//! history or a line profile), the number of a history a row shows ([`Select`], [`Reduce`]), the
//! [`Measured`] quantity read from `summary.json` or a line CSV, and its error ([`ErrorKind`]).

use std::path::{Path, PathBuf};

const SECTIONS: [&str; 8] = [
    "errors",
    "qoi",
    "mesh",
    "dofs",
    "wall_time_s",
    "error_history",
    "qoi_history",
    "line",
];

/// A quantity of a run, named by a key of the row file.
#[derive(Debug, Clone, PartialEq)]
pub enum Key {
    /// A number at a dotted path of `summary.json` (`errors.x`, `qoi.x`, `mesh.h_max`, ...).
    Scalar { text: String, path: Vec<String> },
    /// One quantity over the records of `error_history` or `qoi_history`.
    History {
        text: String,
        section: String,
        name: String,
    },
    /// A column of a line-sample CSV (`line.NAME` or `line.NAME.COLUMN`), last output time.
    Line {
        text: String,
        name: String,
        column: String,
    },
}

impl Key {
    /// Parses `errors.NAME`, `qoi.NAME`, `mesh.NAME`, `dofs.NAME`, `wall_time_s.NAME`,
    /// `error_history.NAME`, `qoi_history.NAME`, `line.NAME[.COLUMN]`.
    pub fn parse(s: &str) -> Result<Key, String> {
        let parts: Vec<&str> = s.split('.').collect();
        let bad = || {
            format!(
                "`{s}` is not a summary key; write SECTION.NAME with SECTION one of {}",
                SECTIONS.join(", ")
            )
        };
        if parts.len() < 2 || parts.iter().any(|p| p.trim().is_empty()) {
            return Err(bad());
        }
        let text = s.to_string();
        match (parts[0], parts.len()) {
            ("error_history" | "qoi_history", 2) => Ok(Key::History {
                text,
                section: parts[0].into(),
                name: parts[1].into(),
            }),
            ("line", 2 | 3) => Ok(Key::Line {
                text,
                name: parts[1].into(),
                column: parts.get(2).unwrap_or(&"pressure").to_string(),
            }),
            (sec, 2) if SECTIONS.contains(&sec) => Ok(Key::Scalar {
                text,
                path: parts.iter().map(|p| p.to_string()).collect(),
            }),
            _ => Err(bad()),
        }
    }

    pub fn text(&self) -> &str {
        match self {
            Key::Scalar { text, .. } | Key::History { text, .. } | Key::Line { text, .. } => text,
        }
    }

    pub(super) fn kind(&self) -> &'static str {
        match self {
            Key::Scalar { .. } => "a number",
            Key::History { .. } => "a history",
            Key::Line { .. } => "a line profile",
        }
    }
}

/// How a history becomes one number.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reduce {
    Max,
    Min,
    MaxAbs,
    Last,
}

impl Reduce {
    pub(super) const NAMES: [&'static str; 4] = ["max", "min", "max_abs", "last"];
    pub(super) fn from_name(s: &str) -> Option<Reduce> {
        match s {
            "max" => Some(Reduce::Max),
            "min" => Some(Reduce::Min),
            "max_abs" => Some(Reduce::MaxAbs),
            "last" => Some(Reduce::Last),
            _ => None,
        }
    }
    pub(super) fn name(self) -> &'static str {
        Reduce::NAMES[self as usize]
    }
    fn apply(self, v: &[(f64, f64)]) -> f64 {
        let ys = v.iter().map(|p| p.1);
        match self {
            Reduce::Max => ys.fold(f64::NEG_INFINITY, f64::max),
            Reduce::Min => ys.fold(f64::INFINITY, f64::min),
            Reduce::MaxAbs => ys.map(f64::abs).fold(0.0, f64::max),
            Reduce::Last => v.last().map_or(f64::NAN, |p| p.1),
        }
    }
}

/// Which number of a history a row shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Select {
    /// A scalar key (or a line profile): nothing to select.
    Final,
    /// The record at this time.
    At(f64),
    Reduce(Reduce),
}

/// How the error column is computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ErrorKind {
    /// The value is itself the error (an error norm against an exact solution).
    Value,
    /// |v - r| / |r|.
    Relative,
    /// |v - r|.
    Absolute,
    /// Histories, record by record: max |v - r| / max |r|.
    MaxOverMax,
    /// Histories, record by record: max |v - r| / |r| over the records with r != 0.
    MaxRelative,
    /// Line profiles: ||v - r||_2 / ||r||_2 over the samples.
    L2Relative,
}

impl ErrorKind {
    pub(super) const NAMES: [&'static str; 6] = [
        "value",
        "relative",
        "absolute",
        "max_over_max",
        "max_relative",
        "l2_relative",
    ];
    pub(super) fn from_name(s: &str) -> Option<ErrorKind> {
        let k = Self::NAMES.iter().position(|n| *n == s)?;
        Some(
            [
                ErrorKind::Value,
                ErrorKind::Relative,
                ErrorKind::Absolute,
                ErrorKind::MaxOverMax,
                ErrorKind::MaxRelative,
                ErrorKind::L2Relative,
            ][k],
        )
    }
    pub(super) fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }
    pub(super) fn history_wise(self) -> bool {
        matches!(self, ErrorKind::MaxOverMax | ErrorKind::MaxRelative)
    }
}

/// A quantity read from a run.
#[derive(Debug, Clone, PartialEq)]
pub enum Measured {
    Scalar(f64),
    /// (time, value) records.
    Series(Vec<(f64, f64)>),
    Profile(Vec<f64>),
}

/// Reads `key` from a run's parsed `summary.json` (line profiles from its directory `dir`).
pub fn measure(key: &Key, summary: &serde_json::Value, dir: &Path) -> Result<Measured, String> {
    match key {
        Key::Scalar { text, path } => {
            let sec = &summary[&path[0]];
            match sec.get(&path[1]).and_then(serde_json::Value::as_f64) {
                Some(x) => Ok(Measured::Scalar(x)),
                None => Err(format!(
                    "has no number `{text}`{}",
                    available(sec, &path[0])
                )),
            }
        }
        Key::History {
            text,
            section,
            name,
        } => {
            let records = summary[section].as_array().map_or(&[][..], Vec::as_slice);
            let v: Vec<(f64, f64)> = records
                .iter()
                .filter_map(|r| Some((r["time"].as_f64()?, r["errors"][name].as_f64()?)))
                .collect();
            if v.is_empty() {
                let names = records
                    .iter()
                    .find(|r| r["errors"].as_object().is_some_and(|m| !m.is_empty()));
                let listed = names.map_or(String::new(), |r| available(&r["errors"], section));
                return Err(format!("has no history `{text}`{listed}"));
            }
            Ok(Measured::Series(v))
        }
        Key::Line { text, name, column } => {
            let case = summary["case"].as_str().unwrap_or_default();
            let prefix = format!("{case}_line_{name}_");
            let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
                .map_err(|e| format!("cannot list `{}`: {e}", dir.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| {
                    p.file_name()
                        .and_then(|f| f.to_str())
                        .is_some_and(|f| f.starts_with(&prefix) && f.ends_with(".csv"))
                })
                .collect();
            files.sort();
            let Some(last) = files.last() else {
                return Err(format!(
                    "has no line CSV `{prefix}*.csv` for `{text}` (the case needs an \
                     [[output.line]] named `{name}`)"
                ));
            };
            read_column(last, column).map(Measured::Profile)
        }
    }
}

/// "; it has a, b, c" (the numeric keys of a summary section), or "" when there is none.
fn available(sec: &serde_json::Value, name: &str) -> String {
    let keys: Vec<String> = sec
        .as_object()
        .map(|m| {
            m.iter()
                .filter(|(_, v)| v.is_number())
                .map(|(k, _)| format!("{name}.{k}"))
                .collect()
        })
        .unwrap_or_default();
    if keys.is_empty() {
        format!(" (the summary has no `{name}` numbers)")
    } else {
        format!("; it has {}", keys.join(", "))
    }
}

fn read_column(path: &Path, column: &str) -> Result<Vec<f64>, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read `{}`: {e}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .unwrap_or("")
        .split(',')
        .map(str::trim)
        .collect();
    let j = header.iter().position(|h| *h == column).ok_or_else(|| {
        format!(
            "`{}` has no column `{column}`; it has {}",
            path.display(),
            header.join(", ")
        )
    })?;
    lines
        .filter(|l| !l.trim().is_empty())
        .enumerate()
        .map(|(n, l)| {
            l.split(',')
                .nth(j)
                .and_then(|x| x.trim().parse::<f64>().ok())
                .ok_or_else(|| {
                    format!(
                        "`{}` line {}: no number in column `{column}`",
                        path.display(),
                        n + 2
                    )
                })
        })
        .collect()
}

/// `m` times `s`.
pub(super) fn scaled(m: Measured, s: f64) -> Measured {
    match m {
        Measured::Scalar(x) => Measured::Scalar(x * s),
        Measured::Series(v) => Measured::Series(v.into_iter().map(|(t, x)| (t, x * s)).collect()),
        Measured::Profile(v) => Measured::Profile(v.into_iter().map(|x| x * s).collect()),
    }
}

/// The one number a row shows for a measured quantity.
pub(super) fn pick(m: &Measured, sel: Select) -> Result<Option<f64>, String> {
    match (m, sel) {
        (Measured::Scalar(x), _) => Ok(Some(*x)),
        (Measured::Profile(_), _) => Ok(None),
        (Measured::Series(v), Select::At(t)) => v
            .iter()
            .find(|(x, _)| (x - t).abs() <= 1e-9 * t.abs().max(1.0))
            .map(|p| Some(p.1))
            .ok_or_else(|| {
                let near = v
                    .iter()
                    .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
                    .map_or(String::new(), |p| format!("; the nearest is t = {}", p.0));
                format!("has no record at t = {t}{near}")
            }),
        (Measured::Series(v), Select::Reduce(r)) => Ok(Some(r.apply(v))),
        (Measured::Series(v), Select::Final) => Ok(v.last().map(|p| p.1)),
    }
}

/// The error of `v` against `r`.
pub fn error_of(kind: ErrorKind, v: &Measured, r: &Measured, sel: Select) -> Result<f64, String> {
    let num = |m: &Measured| pick(m, sel).map(|x| x.unwrap_or(f64::NAN));
    match kind {
        ErrorKind::Value => num(v),
        ErrorKind::Relative => Ok((num(v)? - num(r)?).abs() / num(r)?.abs()),
        ErrorKind::Absolute => Ok((num(v)? - num(r)?).abs()),
        ErrorKind::MaxOverMax | ErrorKind::MaxRelative => {
            let (Measured::Series(a), Measured::Series(b)) = (v, r) else {
                return Err("compares two histories".into());
            };
            if a.len() != b.len()
                || a.iter()
                    .zip(b)
                    .any(|(x, y)| (x.0 - y.0).abs() > 1e-9 * x.0.abs().max(1.0))
            {
                return Err(format!(
                    "the two histories have different record times ({} and {} records)",
                    a.len(),
                    b.len()
                ));
            }
            let pairs = a.iter().zip(b).map(|(x, y)| (x.1, y.1));
            Ok(if kind == ErrorKind::MaxOverMax {
                let dev = pairs.map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
                dev / b.iter().map(|y| y.1.abs()).fold(0.0, f64::max)
            } else {
                pairs
                    .filter(|(_, y)| *y != 0.0)
                    .map(|(x, y)| ((x - y) / y).abs())
                    .fold(0.0, f64::max)
            })
        }
        ErrorKind::L2Relative => {
            let (Measured::Profile(a), Measured::Profile(b)) = (v, r) else {
                return Err("compares two line profiles".into());
            };
            if a.len() != b.len() || a.is_empty() {
                return Err(format!(
                    "the two profiles have {} and {} samples",
                    a.len(),
                    b.len()
                ));
            }
            let d: f64 = a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum();
            let n: f64 = b.iter().map(|y| y * y).sum();
            Ok((d / n).sqrt())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_parse_into_their_kinds() {
        assert!(matches!(
            Key::parse("errors.flux_rel"),
            Ok(Key::Scalar { .. })
        ));
        assert!(matches!(
            Key::parse("qoi_history.top_uy"),
            Ok(Key::History { .. })
        ));
        assert_eq!(
            Key::parse("line.y07"),
            Ok(Key::Line {
                text: "line.y07".into(),
                name: "y07".into(),
                column: "pressure".into()
            })
        );
        assert!(Key::parse("error.flux_rel").is_err());
        assert!(Key::parse("errors").is_err());
        assert!(Key::parse("errors.a.b").is_err());
    }

    #[test]
    fn errors_of_each_kind() {
        let s = |v: &[f64]| {
            Measured::Series(v.iter().enumerate().map(|(i, x)| (i as f64, *x)).collect())
        };
        let at = Select::Reduce(Reduce::MaxAbs);
        let e = error_of(ErrorKind::MaxOverMax, &s(&[1.0, 2.1]), &s(&[1.0, 2.0]), at).unwrap();
        assert!((e - 0.05).abs() < 1e-12);
        let e = error_of(ErrorKind::MaxRelative, &s(&[1.2, 2.1]), &s(&[1.0, 2.0]), at).unwrap();
        assert!((e - 0.2).abs() < 1e-12);
        let e = error_of(
            ErrorKind::Relative,
            &Measured::Scalar(5371.0),
            &Measured::Scalar(5383.0),
            Select::Final,
        )
        .unwrap();
        assert!((e - 12.0 / 5383.0).abs() < 1e-15);
        let p = |v: &[f64]| Measured::Profile(v.to_vec());
        let e = error_of(
            ErrorKind::L2Relative,
            &p(&[3.0, 0.0]),
            &p(&[0.0, 4.0]),
            Select::Final,
        );
        assert!((e.unwrap() - 1.25).abs() < 1e-15);
        assert!(error_of(
            ErrorKind::L2Relative,
            &p(&[1.0]),
            &p(&[1.0, 2.0]),
            Select::Final
        )
        .is_err());
    }

    #[test]
    fn histories_select_by_time_and_missing_keys_list_what_is_there() {
        let j: serde_json::Value = serde_json::from_str(
            r#"{"errors": {"a": 1.5}, "qoi_history": [{"time": 0.0, "errors": {}},
                {"time": 2.0, "errors": {"x": 3.0}}]}"#,
        )
        .unwrap();
        let m = measure(&Key::parse("qoi_history.x").unwrap(), &j, Path::new(".")).unwrap();
        assert_eq!(pick(&m, Select::At(2.0)), Ok(Some(3.0)));
        assert!(pick(&m, Select::At(1.0))
            .unwrap_err()
            .contains("nearest is t = 2"));
        let e = measure(&Key::parse("errors.b").unwrap(), &j, Path::new(".")).unwrap_err();
        assert_eq!(e, "has no number `errors.b`; it has errors.a");
        let e = measure(&Key::parse("qoi_history.y").unwrap(), &j, Path::new(".")).unwrap_err();
        assert!(e.contains("qoi_history.x"), "{e}");
    }
}
