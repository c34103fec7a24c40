//! Structural check of a case table against the schema: unknown keys (with a suggestion), wrong
//! types and missing required keys, each reported with its dotted path. It runs before serde so
//! that every message can name the full key; serde (with `deny_unknown_fields`) then decodes.

use super::{CaseError, Ctx};

/// The kind of value a key holds.
#[derive(Debug)]
pub(crate) enum Kind {
    Str,
    Bool,
    /// A number; TOML integers are accepted where a float is expected.
    Float,
    /// A TOML integer.
    Int,
    /// An array of exactly two numbers.
    Vec2,
    /// An array of `[x, y]` points.
    Points,
    /// An array of integers.
    IntList,
    /// A number or a string (`ux = 0.0` or `ux = "exact"`).
    FloatOrStr,
    /// A number or a 2x2 array of numbers (`permeability = 1e-14` or `[[1e-14, 0], [0, 1e-15]]`).
    FloatOrMat2,
    /// An array of numbers.
    FloatList,
    Table(&'static TableSchema),
    /// An array of tables (`[[boundary]]`).
    Tables(&'static TableSchema),
    /// A table with free keys, each holding the given kind (`[domain.parts]`).
    Map(&'static Kind),
}

#[derive(Debug)]
pub(crate) struct Field {
    pub name: &'static str,
    pub kind: Kind,
    pub required: bool,
    /// What the value is, for messages: "a number (Pa)".
    pub what: &'static str,
    /// A valid example value, for the suggested fix.
    pub example: &'static str,
}

#[derive(Debug)]
pub(crate) struct TableSchema {
    /// How the table is written in a file, for messages: "[material]".
    pub header: &'static str,
    pub fields: &'static [Field],
}

const fn f(
    name: &'static str,
    kind: Kind,
    required: bool,
    what: &'static str,
    example: &'static str,
) -> Field {
    Field {
        name,
        kind,
        required,
        what,
        example,
    }
}

pub(crate) static PHYSICS: TableSchema = TableSchema {
    header: "[physics]",
    fields: &[
        f("mechanics", Kind::Bool, false, "a boolean", "true"),
        f("flow", Kind::Bool, false, "a boolean", "false"),
    ],
};

static PART_EDGES: Kind = Kind::IntList;

pub(crate) static DOMAIN: TableSchema = TableSchema {
    header: "[domain]",
    fields: &[
        f(
            "vertices",
            Kind::Points,
            true,
            "an array of [x, y] points (m)",
            "[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]",
        ),
        f(
            "parts",
            Kind::Map(&PART_EDGES),
            false,
            "a table of part name -> edge indices",
            "{ bottom = [0], top = [2] }",
        ),
    ],
};

pub(crate) static REFINE: TableSchema = TableSchema {
    header: "[[mesh.refine]]",
    fields: &[
        f(
            "point",
            Kind::Vec2,
            true,
            "an [x, y] point (m)",
            "[0.5, 0.5]",
        ),
        f("size", Kind::Float, true, "a number (m)", "0.01"),
        f("radius", Kind::Float, true, "a number (m)", "0.1"),
    ],
};

pub(crate) static MESH: TableSchema = TableSchema {
    header: "[mesh]",
    fields: &[
        f("size", Kind::Float, false, "a number (m)", "0.05"),
        f(
            "min_angle",
            Kind::Float,
            false,
            "a number (degrees)",
            "28.0",
        ),
        f(
            "file",
            Kind::Str,
            false,
            "a file name (string)",
            "\"mesh.msh\"",
        ),
        f(
            "refine",
            Kind::Tables(&REFINE),
            false,
            "an array of tables [[mesh.refine]]",
            "[{ point = [0.5, 0.5], size = 0.01, radius = 0.1 }]",
        ),
    ],
};

pub(crate) static MATERIAL: TableSchema = TableSchema {
    header: "[material]",
    fields: &[
        f(
            "young_modulus",
            Kind::Float,
            false,
            "a number (Pa)",
            "1.0e9",
        ),
        f("poisson_ratio", Kind::Float, false, "a number", "0.25"),
        f("density", Kind::Float, false, "a number (kg/m^3)", "2400.0"),
        f("porosity", Kind::Float, false, "a number in [0, 1)", "0.3"),
        f(
            "biot_coefficient",
            Kind::Float,
            false,
            "a number in [0, 1]",
            "1.0",
        ),
        f(
            "biot_modulus",
            Kind::Float,
            false,
            "a number (Pa)",
            "1.0e10",
        ),
        f(
            "grain_bulk_modulus",
            Kind::Float,
            false,
            "a number (Pa)",
            "3.6e10",
        ),
        f(
            "permeability",
            Kind::FloatOrMat2,
            false,
            "a number (m^2) or a 2x2 array [[kxx, kxy], [kyx, kyy]] (m^2)",
            "1.0e-14",
        ),
    ],
};

pub(crate) static FLUID: TableSchema = TableSchema {
    header: "[fluid]",
    fields: &[
        f("viscosity", Kind::Float, true, "a number (Pa s)", "1.0e-3"),
        f(
            "compressibility",
            Kind::Float,
            false,
            "a number (1/Pa)",
            "4.4e-10",
        ),
        f("density", Kind::Float, false, "a number (kg/m^3)", "1000.0"),
    ],
};

pub(crate) static FLOW: TableSchema = TableSchema {
    header: "[flow]",
    fields: &[
        f(
            "cell_centre",
            Kind::Str,
            false,
            "\"circumcentre\" or \"centroid\"",
            "\"circumcentre\"",
        ),
        f("stabilization", Kind::Float, false, "a number >= 0", "1.0"),
        f(
            "initial_pressure",
            Kind::Float,
            false,
            "a number (Pa)",
            "0.0",
        ),
        f("gravity", Kind::Bool, false, "a boolean", "false"),
    ],
};

pub(crate) static WELL: TableSchema = TableSchema {
    header: "[[well]]",
    fields: &[
        f(
            "name",
            Kind::Str,
            true,
            "a well name (string)",
            "\"injector\"",
        ),
        f(
            "point",
            Kind::Vec2,
            true,
            "an [x, y] point (m)",
            "[0.5, 0.5]",
        ),
        f("rate", Kind::Float, false, "a number (m^2/s)", "1.0e-4"),
        f(
            "bottom_hole_pressure",
            Kind::Float,
            false,
            "a number (Pa)",
            "2.0e6",
        ),
        f("radius", Kind::Float, false, "a number (m)", "0.1"),
    ],
};

pub(crate) static FRACTURE: TableSchema = TableSchema {
    header: "[[fracture]]",
    fields: &[
        f(
            "name",
            Kind::Str,
            true,
            "a fracture name (string)",
            "\"f1\"",
        ),
        f(
            "points",
            Kind::Points,
            false,
            "an array of [x, y] points (m)",
            "[[0.2, 0.5], [0.8, 0.5]]",
        ),
        f("aperture", Kind::Float, true, "a number (m)", "1.0e-4"),
        f(
            "permeability",
            Kind::FloatOrStr,
            false,
            "a number (m^2) or \"cubic\"",
            "1.0e-8",
        ),
        f(
            "normal_stiffness",
            Kind::Float,
            false,
            "a number (Pa/m)",
            "1.0e10",
        ),
        f(
            "shear_stiffness",
            Kind::Float,
            false,
            "a number (Pa/m)",
            "0.0",
        ),
        f(
            "biot_coefficient",
            Kind::Float,
            false,
            "a number in [0, 1]",
            "1.0",
        ),
        f("storage", Kind::Bool, false, "a boolean", "false"),
        f("pressure", Kind::Float, false, "a number (Pa)", "1.0e6"),
        f(
            "contact_stiffness",
            Kind::Float,
            false,
            "a number (Pa/m)",
            "1.0e13",
        ),
        f("volume_change", Kind::Bool, false, "a boolean", "false"),
    ],
};

pub(crate) static LOADS: TableSchema = TableSchema {
    header: "[loads]",
    fields: &[
        f(
            "gravity",
            Kind::Vec2,
            false,
            "an [x, y] vector (m/s^2)",
            "[0.0, -9.81]",
        ),
        f(
            "body_force",
            Kind::Vec2,
            false,
            "an [x, y] vector (N/m^3)",
            "[0.0, 0.0]",
        ),
    ],
};

pub(crate) static BOUNDARY: TableSchema = TableSchema {
    header: "[[boundary]]",
    fields: &[
        f(
            "part",
            Kind::Str,
            true,
            "a part name (string)",
            "\"bottom\"",
        ),
        f(
            "ux",
            Kind::FloatOrStr,
            false,
            "a number (m), \"exact\" or \"plate\"",
            "0.0",
        ),
        f(
            "uy",
            Kind::FloatOrStr,
            false,
            "a number (m), \"exact\" or \"plate\"",
            "0.0",
        ),
        f(
            "traction",
            Kind::Vec2,
            false,
            "an [x, y] vector (Pa)",
            "[0.0, -1.0e6]",
        ),
        f(
            "displacement",
            Kind::Str,
            false,
            "the string \"exact\"",
            "\"exact\"",
        ),
        f(
            "pressure",
            Kind::FloatOrStr,
            false,
            "a number (Pa) or \"exact\"",
            "0.0",
        ),
        f("flux", Kind::Float, false, "a number (m/s)", "1.0e-6"),
        f(
            "plate_force",
            Kind::Float,
            false,
            "a number (N/m)",
            "-1.0e4",
        ),
    ],
};

pub(crate) static EXACT: TableSchema = TableSchema {
    header: "[exact]",
    fields: &[
        f(
            "solution",
            Kind::Str,
            true,
            "a solution name (string)",
            "\"elastic-mms\"",
        ),
        f("amplitude", Kind::Float, false, "a number (m)", "1.0e-3"),
        f("load", Kind::Float, false, "a number (Pa or N/m)", "1.0e4"),
    ],
};

pub(crate) static TIME: TableSchema = TableSchema {
    header: "[time]",
    fields: &[
        f("end", Kind::Float, false, "a number (s)", "1.0"),
        f("steps", Kind::Int, false, "an integer", "1"),
        f("first_step", Kind::Float, false, "a number (s)", "1.0e-3"),
        f("growth", Kind::Float, false, "a number >= 1", "1.2"),
        f("max_step", Kind::Float, false, "a number (s)", "10.0"),
        f(
            "output_times",
            Kind::FloatList,
            false,
            "an array of numbers (s)",
            "[1.0, 10.0, 100.0]",
        ),
        f("adaptive", Kind::Bool, false, "a boolean", "true"),
        f("dt_min", Kind::Float, false, "a number (s)", "1.0e-6"),
        f("dt_max", Kind::Float, false, "a number (s)", "10.0"),
        f("grow", Kind::Float, false, "a number > 1", "1.5"),
        f("cut", Kind::Float, false, "a number in (0, 1)", "0.5"),
        f("easy_newton", Kind::Int, false, "an integer >= 1", "3"),
        f("easy_krylov", Kind::Int, false, "an integer >= 1", "50"),
    ],
};

pub(crate) static OUTPUT: TableSchema = TableSchema {
    header: "[output]",
    fields: &[
        f(
            "dir",
            Kind::Str,
            false,
            "a directory (string)",
            "\"out/my-case\"",
        ),
        f("vtu", Kind::Bool, false, "a boolean", "true"),
        f(
            "line",
            Kind::Tables(&OUTPUT_LINE),
            false,
            "an array of tables [[output.line]]",
            "[{ name = \"y07\", from = [0.0, 0.7], to = [1.0, 0.7] }]",
        ),
    ],
};

pub(crate) static OUTPUT_LINE: TableSchema = TableSchema {
    header: "[[output.line]]",
    fields: &[
        f("name", Kind::Str, true, "a name (string)", "\"y07\""),
        f("from", Kind::Vec2, true, "a point [x, y] (m)", "[0.0, 0.7]"),
        f("to", Kind::Vec2, true, "a point [x, y] (m)", "[1.0, 0.7]"),
        f("points", Kind::Int, false, "an integer >= 2", "201"),
    ],
};

pub(crate) static ROOT: TableSchema = TableSchema {
    header: "the top level",
    fields: &[
        f("title", Kind::Str, false, "a string", "\"My case\""),
        f(
            "description",
            Kind::Str,
            false,
            "a string",
            "\"What this case shows\"",
        ),
        f(
            "physics",
            Kind::Table(&PHYSICS),
            false,
            "a table [physics]",
            "{ mechanics = true }",
        ),
        f(
            "domain",
            Kind::Table(&DOMAIN),
            false,
            "a table [domain]",
            "{ vertices = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]] }",
        ),
        f(
            "mesh",
            Kind::Table(&MESH),
            false,
            "a table [mesh]",
            "{ size = 0.05 }",
        ),
        f(
            "material",
            Kind::Table(&MATERIAL),
            true,
            "a table [material]",
            "{ young_modulus = 1.0e9, poisson_ratio = 0.25 }",
        ),
        f(
            "loads",
            Kind::Table(&LOADS),
            false,
            "a table [loads]",
            "{ gravity = [0.0, -9.81] }",
        ),
        f(
            "boundary",
            Kind::Tables(&BOUNDARY),
            false,
            "an array of tables [[boundary]]",
            "[{ part = \"bottom\", uy = 0.0 }]",
        ),
        f(
            "exact",
            Kind::Table(&EXACT),
            false,
            "a table [exact]",
            "{ solution = \"elastic-mms\" }",
        ),
        f(
            "time",
            Kind::Table(&TIME),
            false,
            "a table [time]",
            "{ end = 1.0, steps = 1 }",
        ),
        f(
            "output",
            Kind::Table(&OUTPUT),
            false,
            "a table [output]",
            "{ dir = \"out/x\" }",
        ),
        f(
            "fluid",
            Kind::Table(&FLUID),
            false,
            "a table [fluid]",
            "{ viscosity = 1.0e-3, compressibility = 4.4e-10 }",
        ),
        f(
            "flow",
            Kind::Table(&FLOW),
            false,
            "a table [flow]",
            "{ cell_centre = \"circumcentre\" }",
        ),
        f(
            "well",
            Kind::Tables(&WELL),
            false,
            "an array of tables [[well]]",
            "[{ name = \"injector\", point = [0.5, 0.5], rate = 1.0e-4 }]",
        ),
        f(
            "fracture",
            Kind::Tables(&FRACTURE),
            false,
            "an array of tables [[fracture]]",
            "[{ name = \"f1\", points = [[0.2, 0.5], [0.8, 0.5]], aperture = 1.0e-4 }]",
        ),
    ],
};

fn join(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_string()
    } else {
        format!("{prefix}.{key}")
    }
}

/// Check `table` (at dotted path `prefix`) against `schema`.
pub(crate) fn check_table(
    ctx: &Ctx,
    prefix: &str,
    table: &toml::Table,
    schema: &TableSchema,
) -> Result<(), CaseError> {
    let names: Vec<&str> = schema.fields.iter().map(|f| f.name).collect();
    // Unknown keys first: a misspelt key is the most likely cause of a "missing" one.
    for key in table.keys() {
        if !names.contains(&key.as_str()) {
            let path = join(prefix, key);
            return Err(CaseError::UnknownKey {
                location: ctx.at(&path),
                suggestion: suggest(key, &names).map(|s| join(prefix, s)),
                valid: names.iter().map(|s| s.to_string()).collect(),
                key: path,
                table: schema.header.to_string(),
            });
        }
    }
    for field in schema.fields {
        let path = join(prefix, field.name);
        match table.get(field.name) {
            None if field.required => {
                return Err(CaseError::Missing {
                    location: ctx.at(prefix),
                    fix: missing_fix(prefix, schema, field),
                    key: path,
                });
            }
            None => {}
            Some(value) => check_value(ctx, &path, value, field)?,
        }
    }
    Ok(())
}

fn missing_fix(prefix: &str, schema: &TableSchema, field: &Field) -> String {
    if prefix.is_empty() {
        match field.kind {
            Kind::Table(t) => format!(
                "add a {} table, e.g. `{} = {}`",
                t.header, field.name, field.example
            ),
            _ => format!("add `{} = {}`", field.name, field.example),
        }
    } else {
        format!(
            "add `{} = {}` under {}",
            field.name, field.example, schema.header
        )
    }
}

fn check_value(ctx: &Ctx, path: &str, value: &toml::Value, field: &Field) -> Result<(), CaseError> {
    let wrong = || CaseError::WrongType {
        location: ctx.at(path),
        key: path.to_string(),
        expected: field.what.to_string(),
        found: describe(value),
        example: format!("{} = {}", last(path), field.example),
    };
    check_kind(ctx, path, value, &field.kind, &wrong)
}

fn check_kind(
    ctx: &Ctx,
    path: &str,
    value: &toml::Value,
    kind: &Kind,
    wrong: &dyn Fn() -> CaseError,
) -> Result<(), CaseError> {
    use toml::Value as V;
    let is_num = |v: &V| matches!(v, V::Float(_) | V::Integer(_));
    match (kind, value) {
        (Kind::Str, V::String(_))
        | (Kind::Bool, V::Boolean(_))
        | (Kind::Int, V::Integer(_))
        | (Kind::FloatOrStr, V::String(_)) => Ok(()),
        (Kind::Float | Kind::FloatOrStr, v) if is_num(v) => Ok(()),
        (Kind::Vec2, V::Array(a)) if a.len() == 2 && a.iter().all(is_num) => Ok(()),
        (Kind::FloatOrMat2, v) if is_num(v) => Ok(()),
        (Kind::FloatOrMat2, V::Array(a))
            if a.len() == 2
                && a.iter()
                    .all(|r| matches!(r, V::Array(x) if x.len() == 2 && x.iter().all(is_num))) =>
        {
            Ok(())
        }
        (Kind::FloatList, V::Array(a)) if a.iter().all(is_num) => Ok(()),
        (Kind::Points, V::Array(a)) => {
            for (i, p) in a.iter().enumerate() {
                let ok = matches!(p, V::Array(xy) if xy.len() == 2 && xy.iter().all(is_num));
                if !ok {
                    let key = format!("{path}.{i}");
                    return Err(CaseError::WrongType {
                        location: ctx.at(&key),
                        key,
                        expected: "an [x, y] point of two numbers (m)".into(),
                        found: describe(p),
                        example: "[0.0, 1.0]".into(),
                    });
                }
            }
            Ok(())
        }
        (Kind::IntList, V::Array(a)) if a.iter().all(|v| matches!(v, V::Integer(_))) => Ok(()),
        (Kind::Table(schema), V::Table(t)) => check_table(ctx, path, t, schema),
        (Kind::Tables(schema), V::Array(a)) => {
            for (i, item) in a.iter().enumerate() {
                let key = format!("{path}.{i}");
                match item {
                    V::Table(t) => check_table(ctx, &key, t, schema)?,
                    other => {
                        return Err(CaseError::WrongType {
                            location: ctx.at(&key),
                            key,
                            expected: format!("a table {}", schema.header),
                            found: describe(other),
                            example: schema.header.to_string(),
                        })
                    }
                }
            }
            Ok(())
        }
        (Kind::Map(inner), V::Table(t)) => {
            for (k, v) in t {
                let key = join(path, k);
                let what = match inner {
                    Kind::IntList => "an array of edge indices (integers)",
                    _ => "a value",
                };
                let w = || CaseError::WrongType {
                    location: ctx.at(&key),
                    key: key.clone(),
                    expected: what.to_string(),
                    found: describe(v),
                    example: format!("{k} = [0, 1]"),
                };
                check_kind(ctx, &key, v, inner, &w)?;
            }
            Ok(())
        }
        _ => Err(wrong()),
    }
}

fn last(path: &str) -> &str {
    path.rsplit('.').next().unwrap_or(path)
}

/// A short, one-line description of a value: its type and (shortened) text.
pub(crate) fn describe(value: &toml::Value) -> String {
    let kind = value.type_str();
    let mut text = match value {
        toml::Value::Table(_) => return "a table".to_string(),
        toml::Value::String(s) => format!("{s:?}"),
        other => other.to_string(),
    };
    text = text.replace(['\n', '\r'], " ");
    if text.chars().count() > 40 {
        text = text.chars().take(37).collect::<String>() + "...";
    }
    format!("{kind} {text}")
}

/// Levenshtein edit distance.
fn distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != *cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// The closest valid key, when it is close enough to be a likely misspelling.
pub(crate) fn suggest<'a>(key: &str, valid: &[&'a str]) -> Option<&'a str> {
    let key_l = key.to_lowercase();
    valid
        .iter()
        .map(|v| (distance(&key_l, v), *v))
        .filter(|(d, v)| *d <= (v.chars().count() / 3).max(2))
        .min_by_key(|(d, _)| *d)
        .map(|(_, v)| v)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn edit_distance() {
        assert_eq!(distance("young_modulu", "young_modulus"), 1);
        assert_eq!(distance("", "abc"), 3);
        assert_eq!(
            suggest("poison_ratio", &["young_modulus", "poisson_ratio"]),
            Some("poisson_ratio")
        );
        assert_eq!(suggest("zzz", &["young_modulus", "poisson_ratio"]), None);
    }
}
