//! `[output]`: the output directory, VTU switch and sample lines.

use std::path::{Path, PathBuf};

use super::super::raw::RawOutput;
use super::super::{one_line, CaseError, Ctx, Output, SampleLine};

/// `[output]`, with the directory `out/<case file stem>` by default.
pub(super) fn output(
    ctx: &Ctx,
    raw: Option<RawOutput>,
    origin: &Path,
) -> Result<Output, CaseError> {
    let stem = origin
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "case".to_string());
    let (dir, vtu, raw_lines) = match raw {
        None => (None, None, Vec::new()),
        Some(o) => (o.dir, o.vtu, o.line),
    };
    let mut lines = Vec::new();
    for (i, l) in raw_lines.into_iter().enumerate() {
        let key = |k: &str| format!("output.line.{i}.{k}");
        if l.name.trim().is_empty()
            || !l
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(ctx.invalid(
                &key("name"),
                format!(
                    "`{}` is not a usable file-name part",
                    one_line(l.name.clone())
                ),
                "use letters, digits, `_` or `-`, e.g. \"y07\"",
            ));
        }
        if lines.iter().any(|x: &SampleLine| x.name == l.name) {
            return Err(ctx.invalid(
                &key("name"),
                format!("`{}` is used twice", l.name),
                "give each line its own name",
            ));
        }
        if !(l.from.iter().chain(&l.to).all(|v| v.is_finite())) || l.from == l.to {
            return Err(ctx.invalid(
                &key("to"),
                "the line has no length (or a non-finite end)",
                "give two distinct points",
            ));
        }
        let points = l.points.unwrap_or(201);
        if !(2..=100_000).contains(&points) {
            return Err(ctx.invalid(
                &key("points"),
                format!("{points} is out of range"),
                "give 2 to 100000 sample points",
            ));
        }
        lines.push(SampleLine {
            name: l.name,
            from: l.from,
            to: l.to,
            points: points as usize,
        });
    }
    let dir = match dir {
        Some(d) if d.trim().is_empty() => {
            return Err(ctx.invalid(
                "output.dir",
                "is empty",
                format!("give a directory such as \"out/{stem}\", or leave the key out"),
            ))
        }
        Some(d) => PathBuf::from(d),
        None => Path::new("out").join(&stem),
    };
    let output_lines = lines;
    Ok(Output {
        dir,
        vtu: vtu.unwrap_or(true),
        lines: output_lines,
    })
}
