//! `fracporo validate [ROWS.toml] [--out FILE] [--work DIR] [--ranks N] [--quick]`: runs every
//! validation case named by a row file (default `docs/validation-cases.toml`), each distinct run
//! once as a child `fracporo run` process (through [`crate::bench::run_point`]), reads the
//! quantities the rows name from each run's `summary.json` (or line CSV), compares them with their
//! references and writes one markdown table (default `docs/validation.md`).
//!
//! The rows are data: the row format is documented in `docs/case-format.md` ("Validation rows")
//! and at the top of `docs/validation-cases.toml`.
//!
//! Exit codes: 0 every row was measured and met its target; 1 a run failed, a row's quantity could
//! not be read, a target was missed or the table could not be written (the table is still written
//! when it can be); 2 bad input (arguments, row file, a case or recipe file that does not exist),
//! checked before anything runs.

use crate::bench::{self, Point};
use crate::case::locate::key_lines;
use crate::case::schema::suggest;
use crate::output::write_atomic;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

const HELP: &str = "\
fracporo validate - run every validation case and write the validation table

USAGE:
    fracporo validate [ROWS.toml] [--out FILE] [--work DIR] [--ranks N] [--quick]

ARGUMENTS:
    ROWS.toml     The row list (default docs/validation-cases.toml; format in docs/case-format.md,
                  section \"Validation rows\").

OPTIONS:
    --out FILE    The markdown table to write (default docs/validation.md).
    --work DIR    Where the runs go (default out/validation); run k runs in DIR/run_k.
    --ranks N     Run every case on N MPI ranks (overrides the rows' `ranks`).
    --quick       Skip the rows marked `slow = true` (they are listed as skipped).
    -h, --help    This text.

Each distinct run (case, --set overrides, recipe, ranks) runs once, however many rows read it.
Run from the repository root: case and recipe paths are relative to the current directory.
Exit codes: 0 every row measured and within its target, 1 a run or row failed or a target was
missed (the table is still written), 2 bad input.
";

/// Default row list.
pub const DEFAULT_ROWS: &str = "docs/validation-cases.toml";
/// Default output file.
pub const DEFAULT_OUT: &str = "docs/validation.md";
/// Default directory of the runs.
pub const DEFAULT_WORK: &str = "out/validation";

/// Command-line arguments of `fracporo validate`.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidateArgs {
    pub rows: PathBuf,
    pub out: PathBuf,
    pub work: PathBuf,
    pub ranks: Option<u32>,
    pub quick: bool,
}

/// Parses the arguments after `validate`. `Ok(None)` means help was asked for.
pub fn parse_args(args: &[String]) -> Result<Option<ValidateArgs>, String> {
    let mut v = ValidateArgs {
        rows: DEFAULT_ROWS.into(),
        out: DEFAULT_OUT.into(),
        work: DEFAULT_WORK.into(),
        ranks: None,
        quick: false,
    };
    let mut rows = None;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let (key, inline) = match a.split_once('=') {
            Some((k, x)) if k.starts_with("--") => (k, Some(x.to_string())),
            _ => (a.as_str(), None),
        };
        let needs_value = matches!(key, "--out" | "--work" | "--ranks");
        let value = if needs_value {
            match inline.or_else(|| it.next().cloned()) {
                Some(x) => x,
                None => return Err(format!("`{key}` needs a value")),
            }
        } else {
            String::new()
        };
        match key {
            "-h" | "--help" => return Ok(None),
            "--quick" => v.quick = true,
            "--out" => v.out = value.into(),
            "--work" => v.work = value.into(),
            "--ranks" => {
                let n = value.parse::<u32>().ok().filter(|n| *n >= 1);
                v.ranks =
                    Some(n.ok_or_else(|| {
                        format!("`--ranks {value}`: expected a positive integer")
                    })?);
            }
            _ if key.starts_with('-') => {
                return Err(format!(
                    "unknown option `{a}` for validate (options are --out, --work, --ranks, \
                     --quick)"
                ))
            }
            _ if rows.is_none() => rows = Some(PathBuf::from(a)),
            _ => return Err(format!("unexpected argument `{a}`: give one row file")),
        }
    }
    if let Some(r) = rows {
        v.rows = r;
    }
    Ok(Some(v))
}

// ---------------------------------------------------------------------------------------------
// Row file

const TOP_KEYS: [&str; 2] = ["title", "row"];
const ROW_KEYS: [&str; 19] = [
    "case",
    "label",
    "quantity",
    "value",
    "at",
    "reduce",
    "reference",
    "reference_key",
    "reference_run",
    "source",
    "error",
    "target",
    "set",
    "recipe",
    "ranks",
    "scale",
    "unit",
    "slow",
    "note",
];
const RUN_KEYS: [&str; 3] = ["case", "set", "recipe"];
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

    fn kind(&self) -> &'static str {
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
    const NAMES: [&'static str; 4] = ["max", "min", "max_abs", "last"];
    fn from_name(s: &str) -> Option<Reduce> {
        match s {
            "max" => Some(Reduce::Max),
            "min" => Some(Reduce::Min),
            "max_abs" => Some(Reduce::MaxAbs),
            "last" => Some(Reduce::Last),
            _ => None,
        }
    }
    fn name(self) -> &'static str {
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
    const NAMES: [&'static str; 6] = [
        "value",
        "relative",
        "absolute",
        "max_over_max",
        "max_relative",
        "l2_relative",
    ];
    fn from_name(s: &str) -> Option<ErrorKind> {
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
    fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }
    fn history_wise(self) -> bool {
        matches!(self, ErrorKind::MaxOverMax | ErrorKind::MaxRelative)
    }
}

/// One run of the binary: rows with equal specs share it. A bench point whose `series` is
/// empty and `index_in_series` 0 (see [`spec`]).
pub type RunSpec = Point;

/// The run of `case` with these overrides, recipe and rank count.
pub fn spec(
    case: String,
    sets: Vec<(String, String)>,
    recipe: Option<String>,
    ranks: u32,
) -> Point {
    Point {
        series: String::new(),
        index_in_series: 0,
        case,
        sets,
        recipe,
        ranks,
        options: Vec::new(),
    }
}

/// What a row compares its value with.
#[derive(Debug, Clone, PartialEq)]
pub enum Reference {
    /// A description of the exact solution the value is the error against.
    Text(String),
    /// A published or analytic number (in the row's display unit, i.e. after `scale`).
    Number(f64),
    /// Another key of the same run (e.g. `qoi_history.top_uy_exact`).
    Key(Key),
    /// The same key in another run (a refined mesh, another case).
    Run(RunSpec),
}

/// One row of the table.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub label: String,
    pub quantity: String,
    pub run: RunSpec,
    pub value: Key,
    pub select: Select,
    pub reference: Reference,
    pub source: Option<String>,
    pub error: ErrorKind,
    pub target: Option<f64>,
    pub scale: f64,
    pub unit: String,
    pub slow: bool,
    pub note: Option<String>,
}

/// A parsed row file.
#[derive(Debug, Clone, PartialEq)]
pub struct RowFile {
    pub file: String,
    pub title: String,
    pub rows: Vec<Row>,
    /// Line of each row's `[[row]]` table (its first key), for messages.
    lines: HashMap<String, usize>,
}

struct Ctx<'a> {
    file: &'a str,
    lines: &'a HashMap<String, usize>,
}

impl Ctx<'_> {
    /// `file:line` of the dotted key, or of its closest enclosing key.
    fn at(&self, key: &str) -> String {
        let mut k = key;
        while !k.is_empty() {
            if let Some(l) = self.lines.get(k) {
                return format!("{}:{l}", self.file);
            }
            k = k.rsplit_once('.').map_or("", |(a, _)| a);
        }
        self.file.to_string()
    }
    fn invalid(&self, key: &str, problem: &str, fix: &str) -> String {
        format!("{}: invalid `{key}`: {problem}; {fix}", self.at(key))
    }
    fn check_keys(&self, t: &toml::Table, prefix: &str, valid: &[&str]) -> Result<(), String> {
        for k in t.keys() {
            if !valid.contains(&k.as_str()) {
                let full = format!("{prefix}{k}");
                let hint = suggest(k, valid)
                    .map(|s| format!("did you mean `{prefix}{s}`? "))
                    .unwrap_or_default();
                return Err(format!(
                    "{}: unknown key `{full}`; {hint}valid keys: {}",
                    self.at(&full),
                    valid.join(", ")
                ));
            }
        }
        Ok(())
    }
    fn wrong_type(&self, key: &str, expected: &str, v: &toml::Value) -> String {
        format!(
            "{}: wrong type for `{key}`: expected {expected}, found {}",
            self.at(key),
            crate::case::schema::describe(v)
        )
    }
    fn str(&self, t: &toml::Table, p: &str, k: &str) -> Result<Option<String>, String> {
        match t.get(k) {
            None => Ok(None),
            Some(toml::Value::String(s)) => Ok(Some(s.clone())),
            Some(v) => Err(self.wrong_type(&format!("{p}{k}"), "a string", v)),
        }
    }
    fn req_str(&self, t: &toml::Table, p: &str, k: &str, fix: &str) -> Result<String, String> {
        self.str(t, p, k)?
            .filter(|s| !s.trim().is_empty())
            .ok_or_else(|| {
                format!(
                    "{}: missing required key `{p}{k}`; {fix}",
                    self.at(p.trim_end_matches('.'))
                )
            })
    }
    fn num(&self, t: &toml::Table, p: &str, k: &str) -> Result<Option<f64>, String> {
        match t.get(k) {
            None => Ok(None),
            Some(toml::Value::Float(x)) => Ok(Some(*x)),
            Some(toml::Value::Integer(i)) => Ok(Some(*i as f64)),
            Some(v) => Err(self.wrong_type(&format!("{p}{k}"), "a number", v)),
        }
    }
    fn table<'t>(
        &self,
        t: &'t toml::Table,
        p: &str,
        k: &str,
    ) -> Result<Option<&'t toml::Table>, String> {
        match t.get(k) {
            None => Ok(None),
            Some(toml::Value::Table(x)) => Ok(Some(x)),
            Some(v) => Err(self.wrong_type(&format!("{p}{k}"), "a table", v)),
        }
    }
}

fn stem(path: &str) -> String {
    Path::new(path)
        .file_stem()
        .map_or(path.to_string(), |s| s.to_string_lossy().into_owned())
}

impl RowFile {
    /// Parses row-file text; `file` names it in error messages (one line each).
    pub fn parse(text: &str, file: &str) -> Result<RowFile, String> {
        let root: toml::Table = toml::from_str(text).map_err(|e| match e.span() {
            Some(span) => format!(
                "{file}:{}: {}",
                bench::line_of(text, span.start),
                bench::one_line(e.message())
            ),
            None => format!("{file}: {}", bench::one_line(e.message())),
        })?;
        let lines = key_lines(text);
        let ctx = Ctx {
            file,
            lines: &lines,
        };
        ctx.check_keys(&root, "", &TOP_KEYS)?;
        let title = ctx
            .str(&root, "", "title")?
            .unwrap_or_else(|| "Validation".into());
        let tables = match root.get("row") {
            Some(toml::Value::Array(a)) => a,
            Some(v) => return Err(ctx.wrong_type("row", "an array of tables ([[row]])", v)),
            None => {
                return Err(format!(
                    "{file}: no [[row]] tables; add one per row of the table (format: \
                     docs/case-format.md, \"Validation rows\")"
                ))
            }
        };
        let mut rows = Vec::with_capacity(tables.len());
        for (i, v) in tables.iter().enumerate() {
            let toml::Value::Table(t) = v else {
                return Err(ctx.wrong_type(&format!("row.{i}"), "a table ([[row]])", v));
            };
            rows.push(parse_row(&ctx, i, t)?);
        }
        Ok(RowFile {
            file: file.to_string(),
            title,
            rows,
            lines,
        })
    }

    /// Reads and parses a row file.
    pub fn read(path: &Path) -> Result<RowFile, String> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read validation row file `{file}`: {e}"))?;
        RowFile::parse(&text, &file)
    }

    /// Checks that every case and recipe file exists (relative paths from the current directory).
    pub fn check_files(&self) -> Result<(), String> {
        let ctx = Ctx {
            file: &self.file,
            lines: &self.lines,
        };
        for (i, r) in self.rows.iter().enumerate() {
            let mut specs = vec![(format!("row.{i}"), &r.run)];
            if let Reference::Run(s) = &r.reference {
                specs.push((format!("row.{i}.reference_run"), s));
            }
            for (key, s) in specs {
                if !Path::new(&s.case).is_file() {
                    return Err(format!(
                        "{}: case file `{}` (`{key}.case`) not found; paths are relative to the \
                         directory fracporo validate runs in (the repository root)",
                        ctx.at(&format!("{key}.case")),
                        s.case
                    ));
                }
                if let Some(rec) = &s.recipe {
                    if !Path::new(rec).is_file() {
                        return Err(format!(
                            "{}: recipe (PETSc options file) `{rec}` (`{key}.recipe`) not found",
                            ctx.at(&format!("{key}.recipe"))
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}

fn parse_row(ctx: &Ctx, i: usize, t: &toml::Table) -> Result<Row, String> {
    let p = format!("row.{i}.");
    let k = |name: &str| format!("{p}{name}");
    ctx.check_keys(t, &p, &ROW_KEYS)?;
    let case = ctx.req_str(
        t,
        &p,
        "case",
        "name the case file, e.g. case = \"cases/x.toml\"",
    )?;
    let quantity = ctx.req_str(
        t,
        &p,
        "quantity",
        "describe what the row measures, e.g. quantity = \"pressure, L2 rel. error\"",
    )?;
    let value_text = ctx.req_str(
        t,
        &p,
        "value",
        "name the summary key to read, e.g. value = \"errors.pressure_l2_rel\"",
    )?;
    let value = Key::parse(&value_text).map_err(|e| {
        ctx.invalid(
            &k("value"),
            &e,
            "see `qoi` and `errors` in the case's summary.json",
        )
    })?;
    let sets = match ctx.table(t, &p, "set")? {
        Some(s) => bench::sets_of(s),
        None => Vec::new(),
    };
    let recipe = ctx.str(t, &p, "recipe")?.filter(|r| !r.is_empty());
    let ranks = match t.get("ranks") {
        None => 1,
        Some(toml::Value::Integer(n)) if (1..=1024).contains(n) => *n as u32,
        Some(v) => return Err(ctx.wrong_type(&k("ranks"), "a positive integer", v)),
    };
    let run = spec(case.clone(), sets, recipe, ranks);
    let at = ctx.num(t, &p, "at")?;
    if let Some(x) = at {
        if !(x.is_finite() && x >= 0.0) {
            return Err(ctx.invalid(
                &k("at"),
                "must be a finite time >= 0",
                "give a record time in s",
            ));
        }
    }
    let reduce = match ctx.str(t, &p, "reduce")? {
        None => None,
        Some(s) => Some(Reduce::from_name(&s).ok_or_else(|| {
            ctx.invalid(
                &k("reduce"),
                &format!("unknown reduction `{s}`"),
                &format!("use one of {}", Reduce::NAMES.join(", ")),
            )
        })?),
    };
    // The reference: exactly one of three forms.
    let mut forms = Vec::new();
    if let Some(v) = t.get("reference") {
        forms.push(match v {
            toml::Value::String(s) => Reference::Text(s.clone()),
            toml::Value::Float(x) => Reference::Number(*x),
            toml::Value::Integer(n) => Reference::Number(*n as f64),
            other => return Err(ctx.wrong_type(&k("reference"), "a number or a string", other)),
        });
    }
    if let Some(s) = ctx.str(t, &p, "reference_key")? {
        let key = Key::parse(&s).map_err(|e| {
            ctx.invalid(
                &k("reference_key"),
                &e,
                "name another key of the same summary",
            )
        })?;
        if std::mem::discriminant(&key) != std::mem::discriminant(&value) {
            return Err(ctx.invalid(
                &k("reference_key"),
                &format!("`{s}` is {} but `value` is {}", key.kind(), value.kind()),
                "compare a number with a number, a history with a history",
            ));
        }
        forms.push(Reference::Key(key));
    }
    if let Some(rt) = ctx.table(t, &p, "reference_run")? {
        let rp = format!("{p}reference_run.");
        ctx.check_keys(rt, &rp, &RUN_KEYS)?;
        let mut sets = run.sets.clone();
        if let Some(s) = ctx.table(rt, &rp, "set")? {
            bench::merge(&mut sets, &bench::sets_of(s));
        }
        let other = spec(
            ctx.str(rt, &rp, "case")?.unwrap_or_else(|| case.clone()),
            sets,
            ctx.str(rt, &rp, "recipe")?.or_else(|| run.recipe.clone()),
            ranks,
        );
        if other == run {
            return Err(ctx.invalid(
                &k("reference_run"),
                "it is the same run as the row's own",
                "give it other `set` overrides (e.g. a finer mesh.size) or another `case`",
            ));
        }
        forms.push(Reference::Run(other));
    }
    if forms.len() != 1 {
        return Err(format!(
            "{}: `{p}` needs exactly one of `reference` (a number, or the text naming the exact \
             solution that `value` is the error against), `reference_key` (another key of the \
             same run) or `reference_run` (the same key in another run); it has {}",
            ctx.at(&format!("row.{i}")),
            forms.len()
        ));
    }
    let reference = forms.pop().expect("one reference");
    let default_error = match (&reference, &value) {
        (Reference::Text(_), _) => ErrorKind::Value,
        (_, Key::Line { .. }) => ErrorKind::L2Relative,
        _ => ErrorKind::Relative,
    };
    let error = match ctx.str(t, &p, "error")? {
        None => default_error,
        Some(s) => ErrorKind::from_name(&s).ok_or_else(|| {
            ctx.invalid(
                &k("error"),
                &format!("unknown error kind `{s}`"),
                &format!("use one of {}", ErrorKind::NAMES.join(", ")),
            )
        })?,
    };
    let bad = |problem: String, fix: &str| Err(ctx.invalid(&k("error"), &problem, fix));
    match (&reference, error) {
        (Reference::Text(_), e) if e != ErrorKind::Value => {
            return bad(
                format!(
                    "`{}` needs a numeric reference, but `reference` is a text",
                    e.name()
                ),
                "give `reference` as a number, or use `reference_key` / `reference_run`",
            )
        }
        (r, ErrorKind::Value) if !matches!(r, Reference::Text(_)) => {
            return bad(
                "`value` means the value is itself the error, which takes a text reference".into(),
                "use `relative` or `absolute`, or describe the exact solution in `reference`",
            )
        }
        (Reference::Number(_), e) if e.history_wise() || e == ErrorKind::L2Relative => {
            return bad(
                format!(
                    "`{}` compares two histories or profiles, not one number",
                    e.name()
                ),
                "use `reference_key` or `reference_run`",
            )
        }
        _ => {}
    }
    let select = match (&value, at, reduce) {
        (Key::Scalar { .. } | Key::Line { .. }, None, None) => Select::Final,
        (Key::Scalar { .. } | Key::Line { .. }, _, _) => {
            return Err(ctx.invalid(
                &k(if at.is_some() { "at" } else { "reduce" }),
                &format!("`{value_text}` is {}, not a history", value.kind()),
                "remove it, or read `error_history.NAME` / `qoi_history.NAME`",
            ))
        }
        (Key::History { .. }, Some(_), Some(_)) => {
            return Err(ctx.invalid(
                &k("at"),
                "`at` and `reduce` both given",
                "give one: the record at a time, or a reduction over the history",
            ))
        }
        (Key::History { .. }, Some(_), None) if error.history_wise() => {
            return Err(ctx.invalid(
                &k("at"),
                &format!("`error = \"{}\"` compares whole histories", error.name()),
                "remove `at` (`reduce` chooses the number shown, default max_abs)",
            ))
        }
        (Key::History { .. }, Some(x), None) => Select::At(x),
        (Key::History { .. }, None, Some(r)) => Select::Reduce(r),
        (Key::History { .. }, None, None) if error.history_wise() => Select::Reduce(Reduce::MaxAbs),
        (Key::History { .. }, None, None) => {
            return Err(ctx.invalid(
                &k("value"),
                &format!("`{value_text}` is a history"),
                "give `at = TIME` (the record at that time) or `reduce` (max, min, max_abs, last)",
            ))
        }
    };
    match (&value, error) {
        (Key::Line { .. }, e) if e != ErrorKind::L2Relative => {
            return bad(
                format!(
                    "a line profile is compared as a whole, not with `{}`",
                    e.name()
                ),
                "use error = \"l2_relative\"",
            )
        }
        (Key::Scalar { .. }, e) if e.history_wise() || e == ErrorKind::L2Relative => {
            return bad(
                format!("`{}` needs a history or a line profile", e.name()),
                "use `relative` or `absolute` for a number",
            )
        }
        (Key::History { .. }, ErrorKind::L2Relative) => {
            return bad(
                "`l2_relative` is for line profiles".into(),
                "use `max_over_max` or `max_relative` for histories",
            )
        }
        _ => {}
    }
    let target = ctx.num(t, &p, "target")?;
    if let Some(x) = target {
        if !(x.is_finite() && x > 0.0) {
            return Err(ctx.invalid(
                &k("target"),
                "must be a positive finite number",
                "give the largest acceptable error",
            ));
        }
    }
    let scale = ctx.num(t, &p, "scale")?.unwrap_or(1.0);
    if !(scale.is_finite() && scale != 0.0) {
        return Err(ctx.invalid(
            &k("scale"),
            "must be a finite non-zero number",
            "e.g. scale = 1000 to show metres in mm",
        ));
    }
    let slow = match t.get("slow") {
        None => false,
        Some(toml::Value::Boolean(b)) => *b,
        Some(v) => return Err(ctx.wrong_type(&k("slow"), "true or false", v)),
    };
    Ok(Row {
        label: ctx.str(t, &p, "label")?.unwrap_or_else(|| stem(&case)),
        quantity,
        run,
        value,
        select,
        reference,
        source: ctx.str(t, &p, "source")?,
        error,
        target,
        scale,
        unit: ctx.str(t, &p, "unit")?.unwrap_or_default(),
        slow,
        note: ctx.str(t, &p, "note")?,
    })
}

// ---------------------------------------------------------------------------------------------
// Reading a run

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

fn scaled(m: Measured, s: f64) -> Measured {
    match m {
        Measured::Scalar(x) => Measured::Scalar(x * s),
        Measured::Series(v) => Measured::Series(v.into_iter().map(|(t, x)| (t, x * s)).collect()),
        Measured::Profile(v) => Measured::Profile(v.into_iter().map(|x| x * s).collect()),
    }
}

/// The one number a row shows for a measured quantity.
fn pick(m: &Measured, sel: Select) -> Result<Option<f64>, String> {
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

// ---------------------------------------------------------------------------------------------
// Running

/// The outcome of one run.
struct RunOutcome {
    spec: RunSpec,
    dir: PathBuf,
    /// The parsed `summary.json`, or why the run failed.
    summary: Result<serde_json::Value, String>,
    process_wall_s: f64,
}

impl RunOutcome {
    fn json(&self) -> Result<&serde_json::Value, String> {
        self.summary
            .as_ref()
            .map_err(|e| format!("run failed: {e}"))
    }
    fn dofs(&self) -> Option<u64> {
        let d = self.summary.as_ref().ok()?["dofs"].as_object()?;
        Some(d.values().filter_map(serde_json::Value::as_u64).sum())
    }
    fn h_max(&self) -> Option<f64> {
        self.summary.as_ref().ok()?["mesh"]["h_max"].as_f64()
    }
    fn wall(&self) -> Option<f64> {
        self.summary.as_ref().ok()?["wall_time_s"]["total"].as_f64()
    }
}

fn execute(exe: &str, spec: &RunSpec, k: usize, n: usize, work: &Path) -> RunOutcome {
    let dir_name = format!("run_{k}");
    let sets: Vec<String> = spec.sets.iter().map(|(k, v)| format!("{k}={v}")).collect();
    eprint!(
        "[{}/{n}] {} ({} rank(s)) {} ... ",
        k + 1,
        spec.case,
        spec.ranks,
        sets.join(" ")
    );
    let r = bench::run_point(exe, spec, &dir_name, work);
    let dir = work.join(&dir_name);
    let summary = if r.ok {
        let path = dir.join("summary.json");
        std::fs::read_to_string(&path)
            .map_err(|e| e.to_string())
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).map_err(|e| e.to_string()))
            .map_err(|e| format!("cannot read `{}`: {e}", path.display()))
    } else {
        Err(r.message.clone())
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

struct RowOut {
    value: String,
    reference: String,
    error: Option<f64>,
    verdict: Verdict,
    /// Index of the row's run in the run list (None when skipped).
    run: Option<usize>,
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

fn evaluate(row: &Row, runs: &[RunOutcome]) -> RowOut {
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

// ---------------------------------------------------------------------------------------------
// Output

/// Numbers with 4 significant digits: fixed between 1e-3 and 1e6, else scientific.
pub fn fmt_num(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    if !x.is_finite() {
        return format!("{x}");
    }
    let mag = x.abs().log10().floor() as i32;
    if (-3..6).contains(&mag) {
        format!("{x:.*}", (3 - mag).max(0) as usize)
    } else {
        format!("{x:.3e}")
    }
}

/// Errors with 3 significant digits, always scientific.
pub fn fmt_err(x: f64) -> String {
    format!("{x:.2e}")
}

fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// `YYYY-MM-DD HH:MM UTC` of the current time.
fn utc_now() -> String {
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

/// The current commit, with "+ uncommitted changes" when tracked files other than `ignore`
/// differ from it.
fn commit(ignore: &Path) -> String {
    let git = |args: &[&str]| -> Option<String> {
        let o = Command::new("git").args(args).output().ok()?;
        o.status
            .success()
            .then(|| String::from_utf8_lossy(&o.stdout).into_owned())
    };
    let Some(head) = git(&["rev-parse", "--short=12", "HEAD"]) else {
        return "unknown (not a git checkout)".into();
    };
    let ignore = ignore.display().to_string();
    let ignore = ignore.trim_start_matches("./");
    let dirty = git(&["status", "--porcelain", "--untracked-files=no"])
        .unwrap_or_default()
        .lines()
        .any(|l| l.get(3..).map(str::trim) != Some(ignore));
    format!(
        "`{}`{}",
        head.trim(),
        if dirty { " + uncommitted changes" } else { "" }
    )
}

/// ", on N cores with load average L (1 min) at the end": run times depend on what else ran.
fn machine_load() -> String {
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    let load = std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|t| t.split_whitespace().next().map(str::to_string));
    match load {
        Some(l) => format!(", on {cores} cores with a 1-minute load average of {l} at the end"),
        None => format!(", on {cores} cores"),
    }
}

fn reproduce(args: &ValidateArgs) -> String {
    let q = |p: &Path| bench::shell_quote(&p.display().to_string());
    let mut s = format!("fracporo validate {} --out {}", q(&args.rows), q(&args.out));
    if args.work != Path::new(DEFAULT_WORK) {
        let _ = write!(s, " --work {}", q(&args.work));
    }
    if let Some(r) = args.ranks {
        let _ = write!(s, " --ranks {r}");
    }
    if args.quick {
        s.push_str(" --quick");
    }
    s
}

fn row_case(row: &Row) -> String {
    let mut c = format!("`{}`", row.label);
    let mut extra: Vec<String> = row
        .run
        .sets
        .iter()
        .map(|(k, v)| format!("`{k}={v}`"))
        .collect();
    if let Some(r) = &row.run.recipe {
        extra.push(format!("recipe `{}`", stem(r)));
    }
    if !extra.is_empty() {
        let _ = write!(c, " ({})", extra.join(", "));
    }
    c
}

fn row_quantity(row: &Row) -> String {
    let sel = match row.select {
        Select::Final => String::new(),
        Select::At(t) => format!(" at t = {}", fmt_num(t)),
        Select::Reduce(r) => format!(", {}", r.name()),
    };
    let err = match row.error {
        ErrorKind::Value | ErrorKind::Relative => String::new(),
        e => format!("; error: {}", e.name()),
    };
    let note = row.note.as_ref().map_or(String::new(), |n| format!(" {n}"));
    format!("{} (`{}`{sel}{err}){note}", row.quantity, row.value.text())
}

fn verdict_cell(row: &Row, v: &Verdict) -> String {
    let t = row.target.map_or(String::new(), |t| format!("≤ {t:e} "));
    match v {
        Verdict::Measured => "—".into(),
        Verdict::Pass => format!("{t}pass"),
        Verdict::Miss => format!("{t}**missed**"),
        Verdict::Failed(m) => format!("**failed**: {m}"),
        Verdict::Skipped => format!("{t}skipped (--quick)"),
    }
}

fn write_markdown(
    args: &ValidateArgs,
    file: &RowFile,
    outs: &[RowOut],
    runs: &[RunOutcome],
) -> std::io::Result<()> {
    let mut m = String::new();
    let _ = writeln!(m, "# {}\n", file.title);
    let _ = writeln!(
        m,
        "Generated by `fracporo validate` from the row list `{}`; do not edit by hand. Regenerate \
         from the repository root with\n\n```sh\n{}\n```\n",
        file.file,
        reproduce(args)
    );
    let _ = writeln!(
        m,
        "Generated on {} at commit {} (fracporo {}){}.\n",
        utc_now(),
        commit(&args.out),
        env!("CARGO_PKG_VERSION"),
        machine_load()
    );
    let count = |f: &dyn Fn(&Verdict) -> bool| outs.iter().filter(|o| f(&o.verdict)).count();
    let _ = writeln!(
        m,
        "{} rows: {} within target, {} missed, {} without target, {} failed, {} skipped.\n",
        outs.len(),
        count(&|v| *v == Verdict::Pass),
        count(&|v| *v == Verdict::Miss),
        count(&|v| *v == Verdict::Measured),
        count(&|v| matches!(v, Verdict::Failed(_))),
        count(&|v| *v == Verdict::Skipped),
    );
    let cols = [
        "case",
        "quantity",
        "reference",
        "our value",
        "error",
        "target",
        "mesh h_max (m)",
        "DOFs",
        "ranks",
        "run time (s)",
        "run",
    ];
    let _ = writeln!(m, "| {} |", cols.join(" | "));
    let _ = writeln!(m, "|{}", "---|".repeat(cols.len()));
    for (row, o) in file.rows.iter().zip(outs) {
        let run = o.run.map(|k| &runs[k]);
        let opt = |f: &dyn Fn(&RunOutcome) -> Option<String>| run.and_then(f).unwrap_or_default();
        let cells = [
            row_case(row),
            row_quantity(row),
            o.reference.clone(),
            o.value.clone(),
            o.error.map_or(String::new(), fmt_err),
            verdict_cell(row, &o.verdict),
            opt(&|r| r.h_max().map(fmt_num)),
            opt(&|r| r.dofs().map(|d| d.to_string())),
            row.run.ranks.to_string(),
            opt(&|r| r.wall().map(|t| format!("{t:.3}"))),
            o.run.map_or(String::new(), |k| format!("run_{k}")),
        ];
        let cells: Vec<String> = cells.iter().map(|c| cell(c)).collect();
        let _ = writeln!(m, "| {} |", cells.join(" | "));
    }
    let _ = writeln!(
        m,
        "\n`error`: for a reference that names an exact solution, the value is itself the error \
         norm (`our value` —); against a number or another key of the same run, |v − r| / |r| \
         (`relative`, the default) or |v − r| (`absolute`); `max_over_max` is max over the \
         history records of |v − r| / max |r|, `max_relative` max of |v − r| / |r|; \
         `l2_relative` is ‖v − r‖₂ / ‖r‖₂ over the samples of a line profile. History rows show \
         the record at `t` or the named reduction. `mesh h_max`, `DOFs` (sum over fields) and \
         `run time` (the run's own `wall_time_s.total`, without MPI start-up) are those of the \
         row's own run, from its `summary.json`.\n"
    );
    let _ = writeln!(m, "## Runs\n\n```sh");
    for (k, r) in runs.iter().enumerate() {
        let line = bench::command_line("fracporo", &r.spec, &r.dir);
        let q: Vec<String> = line.iter().map(|s| bench::shell_quote(s)).collect();
        let status = match &r.summary {
            Ok(_) => format!("ok, {:.1} s with start-up", r.process_wall_s),
            Err(e) => format!("FAILED: {e}"),
        };
        let _ = writeln!(m, "# run_{k}: {status}\n{}", q.join(" "));
    }
    let _ = writeln!(m, "```");
    if let Some(parent) = args.out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)?;
    }
    write_atomic(&args.out, m.as_bytes())
}

/// Runs the rows; returns the exit code.
pub fn run(args: &ValidateArgs) -> i32 {
    let mut file = match RowFile::read(&args.rows) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("error: {e}");
            return 2;
        }
    };
    if let Err(e) = file.check_files() {
        eprintln!("error: {e}");
        return 2;
    }
    if let Some(n) = args.ranks {
        for row in &mut file.rows {
            row.run.ranks = n;
            if let Reference::Run(s) = &mut row.reference {
                s.ranks = n;
            }
        }
    }
    let active = |row: &Row| !(args.quick && row.slow);
    let mut plan: Vec<RunSpec> = Vec::new();
    for row in file.rows.iter().filter(|r| active(r)) {
        let mut specs = vec![&row.run];
        if let Reference::Run(s) = &row.reference {
            specs.push(s);
        }
        for s in specs {
            if !plan.contains(s) {
                plan.push(s.clone());
            }
        }
    }
    if let Err(e) = std::fs::create_dir_all(&args.work) {
        eprintln!(
            "error: cannot create the run directory `{}`: {e}",
            args.work.display()
        );
        return 1;
    }
    let exe = match std::env::current_exe() {
        Ok(p) => p.display().to_string(),
        Err(e) => {
            eprintln!("error: cannot locate the fracporo executable: {e}");
            return 1;
        }
    };
    let runs: Vec<RunOutcome> = plan
        .iter()
        .enumerate()
        .map(|(k, s)| execute(&exe, s, k, plan.len(), &args.work))
        .collect();
    let outs: Vec<RowOut> = file
        .rows
        .iter()
        .map(|row| {
            if active(row) {
                evaluate(row, &runs)
            } else {
                RowOut {
                    value: String::new(),
                    reference: String::new(),
                    error: None,
                    verdict: Verdict::Skipped,
                    run: None,
                }
            }
        })
        .collect();
    let mut code = 0;
    let ctx = Ctx {
        file: &file.file,
        lines: &file.lines,
    };
    for (i, (row, o)) in file.rows.iter().zip(&outs).enumerate() {
        let what = format!(
            "{}: `row.{i}.value = \"{}\"` ({})",
            ctx.at(&format!("row.{i}.value")),
            row.value.text(),
            row.label
        );
        match &o.verdict {
            Verdict::Failed(e) => {
                eprintln!("error: {what}: {e}");
                code = 1;
            }
            Verdict::Miss => {
                eprintln!(
                    "warning: {what}: error {} above its target {}",
                    o.error.map_or(String::new(), fmt_err),
                    row.target.map_or(String::new(), |t| format!("{t:e}"))
                );
                code = 1;
            }
            _ => {}
        }
    }
    if let Err(e) = write_markdown(args, &file, &outs, &runs) {
        eprintln!("error: cannot write `{}`: {e}", args.out.display());
        return 1;
    }
    eprintln!(
        "validate: {} row(s), {} run(s); table in {}",
        outs.len(),
        runs.len(),
        args.out.display()
    );
    code
}

/// Entry point for `fracporo validate ARGS...`; returns the exit code.
pub fn main(args: &[String]) -> i32 {
    match parse_args(args) {
        Ok(Some(a)) => run(&a),
        Ok(None) => {
            print!("{HELP}");
            0
        }
        Err(e) => {
            eprintln!("error: {e}");
            2
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ROW: &str = "[[row]]\ncase = \"cases/terzaghi.toml\"\nquantity = \"q\"\n";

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
    fn a_history_row_needs_a_selection_and_a_text_reference_means_the_value_is_the_error() {
        let t = format!("{ROW}value = \"error_history.pressure_l2_rel\"\nreference = \"exact\"\n");
        let e = RowFile::parse(&t, "r.toml").unwrap_err();
        assert!(e.contains("r.toml:4") && e.contains("is a history"), "{e}");
        let ok = RowFile::parse(&format!("{t}at = 8.5\n"), "r.toml").unwrap();
        assert_eq!(ok.rows[0].select, Select::At(8.5));
        assert_eq!(ok.rows[0].error, ErrorKind::Value);
        let t = format!("{ROW}value = \"qoi.a\"\nreference = \"exact\"\nerror = \"relative\"\n");
        assert!(RowFile::parse(&t, "r.toml")
            .unwrap_err()
            .contains("numeric reference"));
    }

    #[test]
    fn unknown_keys_are_named_with_their_line_and_a_suggestion() {
        let t = format!("{ROW}value = \"qoi.a\"\nrefrence = 1.0\n");
        let e = RowFile::parse(&t, "r.toml").unwrap_err();
        assert!(
            e.starts_with(
                "r.toml:5: unknown key `row.0.refrence`; did you mean `row.0.reference`?"
            ),
            "{e}"
        );
        let t = format!("{ROW}value = \"qoi.a\"\nreference_run = {{ sett = {{}} }}\n");
        let e = RowFile::parse(&t, "r.toml").unwrap_err();
        assert!(e.contains("`row.0.reference_run.sett`"), "{e}");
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

    #[test]
    fn numbers_and_dates() {
        assert_eq!(fmt_num(5371.2), "5371");
        assert_eq!(fmt_num(0.067589), "0.06759");
        assert_eq!(fmt_num(1.331e-4), "1.331e-4");
        assert_eq!(fmt_num(-4.874), "-4.874");
        assert_eq!(fmt_err(0.0013310873), "1.33e-3");
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(20_799), (2026, 12, 12));
        assert_eq!(civil_from_days(11_016), (2000, 2, 29));
    }
}
