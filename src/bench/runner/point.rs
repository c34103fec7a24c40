//! One run of the binary, as a ladder point or a validation row names it: the case, its `--set`
//! overrides (read from TOML tables), the recipe, the rank count and extra PETSc options; and the
//! `fracporo run` command line that runs it.

use crate::output::csv::format_f64;
use std::path::Path;

/// One run of the ladder.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// Series name (plot legend, CSV `series` column).
    pub series: String,
    /// Position within its series (0-based).
    pub index_in_series: usize,
    pub case: String,
    /// `--set` overrides: dotted key and the TOML text of the value.
    pub sets: Vec<(String, String)>,
    /// PETSc options file, passed as `-options_file`.
    pub recipe: Option<String>,
    pub ranks: u32,
    /// Extra PETSc options (after the recipe, so they win), e.g. `-log_view`.
    pub options: Vec<String>,
}

/// A file a [`Point`] names that does not exist.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Missing<'a> {
    Case(&'a str),
    /// The PETSc options file.
    Recipe(&'a str),
}

impl Point {
    /// The overrides as `key=value key=value ...`.
    pub fn sets_text(&self) -> String {
        let sets: Vec<String> = self.sets.iter().map(|(k, v)| format!("{k}={v}")).collect();
        sets.join(" ")
    }

    /// The value of override `key` (empty when the point does not set it).
    pub fn set_text(&self, key: &str) -> String {
        self.sets
            .iter()
            .find(|(k, _)| k == key)
            .map_or(String::new(), |(_, v)| v.clone())
    }

    /// The first file of the point that does not exist (relative paths from the current
    /// directory): the case, then the recipe.
    pub fn missing_file(&self) -> Option<Missing<'_>> {
        if !Path::new(&self.case).is_file() {
            return Some(Missing::Case(&self.case));
        }
        match &self.recipe {
            Some(r) if !Path::new(r).is_file() => Some(Missing::Recipe(r)),
            _ => None,
        }
    }
}

/// Parses TOML text into `T`; a syntax or type error is one line, `at(line)` naming the place
/// (`None`: no position known), e.g. `f.toml line 3: invalid type ...`.
pub fn parse_toml<T: serde::de::DeserializeOwned>(
    text: &str,
    at: impl Fn(Option<usize>) -> String,
) -> Result<T, String> {
    toml::from_str(text).map_err(|e: toml::de::Error| {
        let line = e.span().map(|span| line_of(text, span.start));
        format!("{}: {}", at(line), one_line(e.message()))
    })
}

/// The 1-based line of byte `offset` of `text`.
pub fn line_of(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    text.get(..end).unwrap_or(text).matches('\n').count() + 1
}

/// `s` with every run of white space (new lines too) made one space.
pub fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Flattens nested tables into dotted keys (`{ mesh = { size = 1 } }` -> `mesh.size`).
pub fn flatten(prefix: &str, t: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in t {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(inner) => flatten(&key, inner, out),
            _ => out.push((key, v.clone())),
        }
    }
}

/// The TOML text of a value (floats in the shortest form that reads back).
pub fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(x) => format_f64(*x),
        other => other.to_string(),
    }
}

/// Merges `over` into `base` (same key: `over` wins, position kept).
pub fn merge(base: &mut Vec<(String, String)>, over: &[(String, String)]) {
    for (k, v) in over {
        match base.iter_mut().find(|(bk, _)| bk == k) {
            Some(slot) => slot.1 = v.clone(),
            None => base.push((k.clone(), v.clone())),
        }
    }
}

/// The `--set` overrides of a TOML table: dotted keys and the TOML text of each value.
pub fn sets_of(t: &toml::Table) -> Vec<(String, String)> {
    let mut flat = Vec::new();
    flatten("", t, &mut flat);
    flat.iter()
        .map(|(k, v)| (k.clone(), value_text(v)))
        .collect()
}

/// The child command line (program first) for a point, without the `/usr/bin/time` wrapper.
pub fn command_line(exe: &str, p: &Point, out: &Path) -> Vec<String> {
    let mut c = Vec::new();
    if p.ranks > 1 {
        c.extend(
            ["mpirun", "--allow-run-as-root", "--oversubscribe", "-n"]
                .iter()
                .map(|s| s.to_string()),
        );
        c.push(p.ranks.to_string());
    }
    c.push(exe.to_string());
    c.push("run".into());
    c.push(p.case.clone());
    c.push("--out".into());
    c.push(out.display().to_string());
    for (k, v) in &p.sets {
        c.push("--set".into());
        c.push(format!("{k}={v}"));
    }
    c.push("-skip_petscrc".into());
    if let Some(r) = &p.recipe {
        c.push("-options_file".into());
        c.push(r.clone());
    }
    c.extend(p.options.iter().cloned());
    c
}

/// `s` quoted for a POSIX shell where it needs it.
pub fn shell_quote(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=+:,@%".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// The command line of a point run in `dir`, program `fracporo`, shell-quoted: what the reports
/// list and what `--reuse` checks a point directory against.
pub fn shown_command(p: &Point, dir: &Path) -> String {
    let line = command_line("fracporo", p, dir);
    let q: Vec<String> = line.iter().map(|s| shell_quote(s)).collect();
    q.join(" ")
}

/// Prints `[i/n] NAME (R rank(s)) key=value ...SUFFIX ... ` to stderr: a point about to run.
pub fn announce(i: usize, n: usize, name: &str, p: &Point, suffix: &str) {
    eprint!(
        "[{i}/{n}] {name} ({} rank(s)) {}{suffix} ... ",
        p.ranks,
        p.sets_text()
    );
}
