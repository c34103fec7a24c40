//! The ladder file (`benches/*.toml`, format in `benches/README.md`): series of points, each a
//! case with `--set` overrides, a recipe, a rank count and PETSc options, given one by one
//! (`[[points]]`) or in the compact form (`sizes`, `steps`, `vary`, zipped or combined).

use super::runner::{flatten, merge, parse_toml, sets_of, value_text, Missing, Point};
use serde::Deserialize;
use std::path::Path;

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawPoint {
    #[serde(default)]
    set: toml::Table,
    recipe: Option<String>,
    ranks: Option<u32>,
    #[serde(default)]
    options: Vec<String>,
}

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawSeries {
    name: Option<String>,
    case: Option<String>,
    recipe: Option<String>,
    ranks: Option<u32>,
    #[serde(default)]
    set: toml::Table,
    sizes: Option<Vec<toml::Value>>,
    steps: Option<Vec<toml::Value>>,
    #[serde(default)]
    vary: toml::Table,
    combine: Option<String>,
    #[serde(default)]
    options: Vec<String>,
    #[serde(default)]
    points: Vec<RawPoint>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLadder {
    title: Option<String>,
    case: String,
    #[serde(default)]
    errors: Vec<String>,
    #[serde(default)]
    qoi_errors: Vec<String>,
    #[serde(default)]
    interleave: bool,
    repeat: Option<i64>,
    // Defaults for every series; a ladder without [[series]] is one series made of these.
    name: Option<String>,
    recipe: Option<String>,
    ranks: Option<u32>,
    #[serde(default)]
    set: toml::Table,
    sizes: Option<Vec<toml::Value>>,
    steps: Option<Vec<toml::Value>>,
    #[serde(default)]
    vary: toml::Table,
    combine: Option<String>,
    #[serde(default)]
    options: Vec<String>,
    #[serde(default)]
    points: Vec<RawPoint>,
    #[serde(default)]
    series: Vec<RawSeries>,
}

/// A parsed ladder file.
#[derive(Debug, Clone, PartialEq)]
pub struct Ladder {
    pub file: String,
    pub title: String,
    /// Error keys to plot (empty: every error key found in the summaries).
    pub errors: Vec<String>,
    /// `qoi` keys whose error against the finest successful point of each series is added to the
    /// errors as `<key>_vs_finest` (self-convergence, for scenes without an exact solution).
    pub qoi_errors: Vec<String>,
    /// Run the first point of every series, then the second of every series, and so on, so that
    /// the points compared across series run close together in time (on a shared machine the
    /// load drifts).
    pub interleave: bool,
    /// Runs of every point (rounds of the whole ladder, one after the other); a point's result
    /// is its fastest run ([`PointResult::runs`]).
    pub repeat: u32,
    /// Every point, series after series, in file order.
    pub points: Vec<Point>,
}

impl Ladder {
    /// Parses ladder text; `file` names it in error messages (one line each).
    pub fn parse(text: &str, file: &str) -> Result<Ladder, String> {
        let raw: RawLadder = parse_toml(text, |line| match line {
            Some(l) => format!("{file} line {l}"),
            None => file.to_string(),
        })?;
        let defaults = RawSeries {
            name: raw.name.clone(),
            case: None,
            recipe: raw.recipe.clone(),
            ranks: raw.ranks,
            set: raw.set.clone(),
            sizes: raw.sizes.clone(),
            steps: raw.steps.clone(),
            vary: raw.vary.clone(),
            combine: raw.combine.clone(),
            options: raw.options.clone(),
            points: raw.points.clone(),
        };
        let has_own_points = defaults.sizes.is_some()
            || defaults.steps.is_some()
            || !defaults.vary.is_empty()
            || !defaults.points.is_empty();
        let mut series: Vec<(String, RawSeries)> = Vec::new();
        if raw.series.is_empty() {
            series.push((String::new(), defaults.clone()));
        } else {
            if has_own_points {
                return Err(format!(
                    "{file}: top-level `sizes`/`steps`/`vary`/`points` cannot be combined with \
                     [[series]]; move them into a [[series]] table"
                ));
            }
            for (i, s) in raw.series.iter().enumerate() {
                series.push((format!("series.{i}."), s.clone()));
            }
        }
        let mut points = Vec::new();
        let mut names: Vec<String> = Vec::new();
        for (where_, s) in &series {
            let mut name = s
                .name
                .clone()
                .or_else(|| defaults.name.clone())
                .unwrap_or_else(|| {
                    s.recipe
                        .as_deref()
                        .or(defaults.recipe.as_deref())
                        .map(|r| {
                            Path::new(r)
                                .file_stem()
                                .map_or(r.to_string(), |x| x.to_string_lossy().into_owned())
                        })
                        .unwrap_or_else(|| "default".to_string())
                });
            if names.contains(&name) {
                name = format!("{name} ({})", names.len() + 1);
            }
            names.push(name.clone());
            let case = s.case.clone().unwrap_or_else(|| raw.case.clone());
            let recipe = s.recipe.clone().or_else(|| defaults.recipe.clone());
            let recipe = recipe.filter(|r| !r.is_empty());
            let ranks = s.ranks.or(defaults.ranks).unwrap_or(1);
            if ranks == 0 {
                return Err(format!("{file}: `{where_}ranks` must be at least 1"));
            }
            let mut common = sets_of(&raw.set);
            let mut options = raw.options.clone();
            if !where_.is_empty() {
                merge(&mut common, &sets_of(&s.set));
                options.extend(s.options.iter().cloned());
            }
            let combos = vary_points(s, file, where_)?;
            let mut k = 0;
            for combo in combos {
                let mut sets = common.clone();
                merge(&mut sets, &combo);
                points.push(Point {
                    series: name.clone(),
                    index_in_series: k,
                    case: case.clone(),
                    sets,
                    recipe: recipe.clone(),
                    ranks,
                    options: options.clone(),
                });
                k += 1;
            }
            for (j, p) in s.points.iter().enumerate() {
                if p.ranks == Some(0) {
                    return Err(format!(
                        "{file}: `{where_}points.{j}.ranks` must be at least 1"
                    ));
                }
                let mut sets = common.clone();
                merge(&mut sets, &sets_of(&p.set));
                points.push(Point {
                    series: name.clone(),
                    index_in_series: k,
                    case: case.clone(),
                    sets,
                    recipe: p.recipe.clone().or_else(|| recipe.clone()),
                    ranks: p.ranks.unwrap_or(ranks),
                    options: options.iter().chain(&p.options).cloned().collect(),
                });
                k += 1;
            }
            if k == 0 {
                return Err(format!(
                    "{file}: series `{name}` has no points (give `sizes`, `steps`, `vary` or \
                     [[{where_}points]])"
                ));
            }
        }
        let repeat = match raw.repeat {
            None => 1,
            Some(n) if (1..=100).contains(&n) => n as u32,
            Some(n) => {
                return Err(format!(
                    "{file}: `repeat = {n}`: give the number of runs of every point, 1 to 100"
                ))
            }
        };
        let title = raw.title.unwrap_or_else(|| {
            Path::new(file)
                .file_stem()
                .map_or("bench".into(), |s| s.to_string_lossy().into_owned())
        });
        Ok(Ladder {
            file: file.to_string(),
            title,
            errors: raw.errors,
            qoi_errors: raw.qoi_errors,
            interleave: raw.interleave,
            repeat,
            points,
        })
    }

    /// Reads and parses a ladder file.
    pub fn read(path: &Path) -> Result<Ladder, String> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read ladder file `{file}`: {e}"))?;
        Ladder::parse(&text, &file)
    }

    /// Reads a ladder file and checks that the files it names exist ([`Ladder::check_files`]).
    pub fn read_checked(path: &Path) -> Result<Ladder, String> {
        let ladder = Ladder::read(path)?;
        ladder.check_files()?;
        Ok(ladder)
    }

    /// The points to run, in order: `quick` keeps the first 2 of each series, `ranks` overrides
    /// every point's rank count; with `interleave` the k-th points of all series run together.
    pub fn selected(&self, quick: bool, ranks: Option<u32>) -> Vec<Point> {
        let mut v: Vec<Point> = self
            .points
            .iter()
            .filter(|p| !quick || p.index_in_series < 2)
            .map(|p| Point {
                ranks: ranks.unwrap_or(p.ranks),
                ..p.clone()
            })
            .collect();
        if self.interleave {
            v.sort_by_key(|p| p.index_in_series); // stable: the series order is kept
        }
        v
    }

    /// Checks that every case and recipe file exists (relative paths from the current directory).
    pub fn check_files(&self) -> Result<(), String> {
        for p in &self.points {
            match p.missing_file() {
                Some(Missing::Case(case)) => {
                    return Err(format!(
                        "{}: case file `{case}` not found (paths are relative to the directory \
                         fracporo bench runs in)",
                        self.file
                    ))
                }
                Some(Missing::Recipe(r)) => {
                    return Err(format!(
                        "{}: recipe (PETSc options file) `{r}` not found",
                        self.file
                    ))
                }
                None => {}
            }
        }
        Ok(())
    }
}

/// The override sets of the compact form: `sizes` (`mesh.size`), `steps` (`time.steps`) and
/// `vary` tables, zipped (default; lists of length 1 are repeated) or combined as a product.
fn vary_points(
    s: &RawSeries,
    file: &str,
    where_: &str,
) -> Result<Vec<Vec<(String, String)>>, String> {
    let mut lists: Vec<(String, String, Vec<String>)> = Vec::new(); // (key, ladder name, values)
    if let Some(v) = &s.sizes {
        lists.push((
            "mesh.size".into(),
            format!("{where_}sizes"),
            v.iter().map(value_text).collect(),
        ));
    }
    if let Some(v) = &s.steps {
        lists.push((
            "time.steps".into(),
            format!("{where_}steps"),
            v.iter().map(value_text).collect(),
        ));
    }
    let mut flat = Vec::new();
    flatten("", &s.vary, &mut flat);
    for (k, v) in flat {
        let toml::Value::Array(a) = v else {
            return Err(format!(
                "{file}: `{where_}vary.{k}` must be an array of values"
            ));
        };
        lists.push((
            k.clone(),
            format!("{where_}vary.{k}"),
            a.iter().map(value_text).collect(),
        ));
    }
    if let Some((_, name, _)) = lists.iter().find(|l| l.2.is_empty()) {
        return Err(format!("{file}: `{name}` is empty"));
    }
    if lists.is_empty() {
        return Ok(Vec::new());
    }
    let combine = s.combine.as_deref().unwrap_or("zip");
    match combine {
        "zip" => {
            let longest = lists
                .iter()
                .max_by_key(|l| l.2.len())
                .expect("lists is not empty");
            let n = longest.2.len();
            if let Some((_, name, v)) = lists.iter().find(|l| l.2.len() != 1 && l.2.len() != n) {
                return Err(format!(
                    "{file}: `{name}` has {} values but `{}` has {n}; with combine = \"zip\" \
                     the lists need the same length (or length 1), or use combine = \"product\"",
                    v.len(),
                    longest.1
                ));
            }
            Ok((0..n)
                .map(|i| {
                    lists
                        .iter()
                        .map(|(k, _, v)| (k.clone(), v[if v.len() == 1 { 0 } else { i }].clone()))
                        .collect()
                })
                .collect())
        }
        "product" => {
            let mut out: Vec<Vec<(String, String)>> = vec![Vec::new()];
            for (k, _, vals) in &lists {
                let mut next = Vec::new();
                for prefix in &out {
                    for v in vals {
                        let mut p = prefix.clone();
                        p.push((k.clone(), v.clone()));
                        next.push(p);
                    }
                }
                out = next;
            }
            Ok(out)
        }
        other => Err(format!(
            "{file}: `{where_}combine = \"{other}\"`: expected \"zip\" or \"product\""
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::parse_args;

    #[test]
    fn repeat_is_a_count_of_runs() {
        let l = Ladder::parse("case = \"c.toml\"\nsizes = [0.1]\n", "a.toml").unwrap();
        assert_eq!(l.repeat, 1);
        let l = Ladder::parse("case = \"c.toml\"\nrepeat = 3\nsizes = [0.1]\n", "a.toml").unwrap();
        assert_eq!(l.repeat, 3);
        for bad in ["0", "-2", "101"] {
            let text = format!("case = \"c.toml\"\nrepeat = {bad}\nsizes = [0.1]\n");
            let e = Ladder::parse(&text, "b.toml").unwrap_err();
            assert!(e.contains("b.toml") && e.contains("repeat"), "{e}");
        }
        let a = parse_args(&["x.toml".into(), "--repeat=2".into()])
            .unwrap()
            .unwrap();
        assert_eq!(a.repeat, Some(2));
        let e = parse_args(&["x.toml".into(), "--repeat".into(), "0".into()]).unwrap_err();
        assert!(e.contains("--repeat 0"), "{e}");
    }
}
