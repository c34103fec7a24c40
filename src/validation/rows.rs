//! The row file (`docs/validation-cases.toml`, format in `docs/case-format.md`, "Validation
//! rows"): one `[[row]]` table per row of the table, each naming its run (a bench [`Point`]), the
//! key it reads, its reference and how the error is computed. Every error names the file, line
//! and key.

use super::quantity::{ErrorKind, Key, Reduce, Select};
use crate::bench::runner::{merge, parse_toml, sets_of, Missing, Point};
use crate::case::locate::key_lines;
use crate::case::schema::suggest;
use std::collections::HashMap;
use std::path::Path;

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

/// The file name of `path` without its extension.
pub(super) fn stem(path: &str) -> String {
    Path::new(path)
        .file_stem()
        .map_or(path.to_string(), |s| s.to_string_lossy().into_owned())
}

impl RowFile {
    /// Parses row-file text; `file` names it in error messages (one line each).
    pub fn parse(text: &str, file: &str) -> Result<RowFile, String> {
        let root: toml::Table = parse_toml(text, |line| match line {
            Some(l) => format!("{file}:{l}"),
            None => file.to_string(),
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
        for (i, r) in self.rows.iter().enumerate() {
            let mut specs = vec![(format!("row.{i}"), &r.run)];
            if let Reference::Run(s) = &r.reference {
                specs.push((format!("row.{i}.reference_run"), s));
            }
            for (key, s) in specs {
                match s.missing_file() {
                    Some(Missing::Case(case)) => {
                        return Err(format!(
                            "{}: case file `{case}` (`{key}.case`) not found; paths are relative \
                             to the directory fracporo validate runs in (the repository root)",
                            self.at(&format!("{key}.case")),
                        ))
                    }
                    Some(Missing::Recipe(rec)) => {
                        return Err(format!(
                            "{}: recipe (PETSc options file) `{rec}` (`{key}.recipe`) not found",
                            self.at(&format!("{key}.recipe"))
                        ))
                    }
                    None => {}
                }
            }
        }
        Ok(())
    }

    /// `file:line` of the dotted key, or of its closest enclosing key.
    pub(super) fn at(&self, key: &str) -> String {
        Ctx {
            file: &self.file,
            lines: &self.lines,
        }
        .at(key)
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
        Some(s) => sets_of(s),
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
    let reference = parse_reference(ctx, &p, t, &value, &run)?;
    let error = parse_error(ctx, &p, t, &reference, &value)?;
    let select = parse_select(ctx, &p, (&value_text, &value), at, reduce, error)?;
    check_error_of_value(ctx, &p, &value, error)?;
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

/// The reference of row `p` (`row.I.`): exactly one of `reference`, `reference_key` (a key of the
/// same kind as `value`) and `reference_run` (overrides on top of the row's own `run`).
fn parse_reference(
    ctx: &Ctx,
    p: &str,
    t: &toml::Table,
    value: &Key,
    run: &RunSpec,
) -> Result<Reference, String> {
    let k = |name: &str| format!("{p}{name}");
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
    if let Some(s) = ctx.str(t, p, "reference_key")? {
        let key = Key::parse(&s).map_err(|e| {
            ctx.invalid(
                &k("reference_key"),
                &e,
                "name another key of the same summary",
            )
        })?;
        if std::mem::discriminant(&key) != std::mem::discriminant(value) {
            return Err(ctx.invalid(
                &k("reference_key"),
                &format!("`{s}` is {} but `value` is {}", key.kind(), value.kind()),
                "compare a number with a number, a history with a history",
            ));
        }
        forms.push(Reference::Key(key));
    }
    if let Some(rt) = ctx.table(t, p, "reference_run")? {
        let rp = format!("{p}reference_run.");
        ctx.check_keys(rt, &rp, &RUN_KEYS)?;
        let mut sets = run.sets.clone();
        if let Some(s) = ctx.table(rt, &rp, "set")? {
            merge(&mut sets, &sets_of(s));
        }
        let other = spec(
            ctx.str(rt, &rp, "case")?
                .unwrap_or_else(|| run.case.clone()),
            sets,
            ctx.str(rt, &rp, "recipe")?.or_else(|| run.recipe.clone()),
            run.ranks,
        );
        if other == *run {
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
            ctx.at(p.trim_end_matches('.')),
            forms.len()
        ));
    }
    Ok(forms.pop().expect("one reference"))
}

/// The error kind of row `p`: `error`, or the default for its reference and value; it must fit
/// the reference.
fn parse_error(
    ctx: &Ctx,
    p: &str,
    t: &toml::Table,
    reference: &Reference,
    value: &Key,
) -> Result<ErrorKind, String> {
    let k = |name: &str| format!("{p}{name}");
    let default_error = match (&reference, &value) {
        (Reference::Text(_), _) => ErrorKind::Value,
        (_, Key::Line { .. }) => ErrorKind::L2Relative,
        _ => ErrorKind::Relative,
    };
    let error = match ctx.str(t, p, "error")? {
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
    Ok(error)
}

/// Which number of the value row `p` shows: a history needs `at` or `reduce` (or an error kind
/// that compares whole histories); a number or a profile takes neither. `value` is the key's text
/// and the key.
fn parse_select(
    ctx: &Ctx,
    p: &str,
    (value_text, value): (&str, &Key),
    at: Option<f64>,
    reduce: Option<Reduce>,
    error: ErrorKind,
) -> Result<Select, String> {
    let k = |name: &str| format!("{p}{name}");
    Ok(match (value, at, reduce) {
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
    })
}

/// Checks that the error kind of row `p` fits its value: `l2_relative` for a line profile only,
/// the history-wise kinds for histories only.
fn check_error_of_value(ctx: &Ctx, p: &str, value: &Key, error: ErrorKind) -> Result<(), String> {
    let k = |name: &str| format!("{p}{name}");
    let bad = |problem: String, fix: &str| Err(ctx.invalid(&k("error"), &problem, fix));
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
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const ROW: &str = "[[row]]\ncase = \"cases/terzaghi.toml\"\nquantity = \"q\"\n";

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
}
