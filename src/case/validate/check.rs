//! Checks of single values shared by every section, and how numbers and points read in messages.

use super::super::{one_line, CaseError, Ctx};

/// A number, short and readable.
pub(crate) fn num(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-3..1e6).contains(&a) || !x.is_finite() {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

pub(crate) fn pt(p: [f64; 2]) -> String {
    format!("({}, {})", num(p[0]), num(p[1]))
}

pub(super) fn finite(ctx: &Ctx, key: &str, x: f64, unit: &str) -> Result<f64, CaseError> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(ctx.invalid(
            key,
            format!("must be a finite number, got {}", num(x)),
            format!("give a finite value{unit}"),
        ))
    }
}

pub(super) fn positive(ctx: &Ctx, key: &str, x: f64, unit: &str) -> Result<f64, CaseError> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(ctx.invalid(
            key,
            format!("must be a positive finite number, got {}", num(x)),
            format!("give a value > 0{unit}"),
        ))
    }
}

pub(super) fn vec2(ctx: &Ctx, key: &str, v: [f64; 2], unit: &str) -> Result<[f64; 2], CaseError> {
    for (i, c) in v.iter().enumerate() {
        if !c.is_finite() {
            return Err(ctx.invalid(
                &format!("{key}.{i}"),
                format!("must be a finite number, got {}", num(*c)),
                format!("give finite components{unit}"),
            ));
        }
    }
    Ok(v)
}

/// Checks that entry `index` of the array of tables `table` (`well`, `fracture`) has a non-empty
/// name not used by an earlier entry; `example` is a valid name for the message.
pub(crate) fn unique_name<'a>(
    ctx: &Ctx,
    table: &str,
    index: usize,
    name: &str,
    earlier: impl Iterator<Item = &'a str>,
    example: &str,
) -> Result<(), CaseError> {
    let key = format!("{table}.{index}.name");
    if name.trim().is_empty() {
        return Err(ctx.invalid(
            &key,
            "is empty",
            format!("give the {table} a name such as {example}"),
        ));
    }
    if let Some(j) = earlier.into_iter().position(|o| o == name) {
        return Err(ctx.invalid(
            &key,
            format!(
                "{table} name `{}` is already used by {table}.{j}",
                one_line(name.to_string())
            ),
            format!("give every {table} a unique name"),
        ));
    }
    Ok(())
}
