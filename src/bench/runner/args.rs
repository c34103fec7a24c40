//! The command-line reading `fracporo bench` and `fracporo validate` share: options as
//! `--key value` or `--key=value`, positive counts, the executable the points run, and the
//! options of a reproduce command.

use std::fmt::Write as _;

/// The arguments of a command, read one by one.
pub struct Args<'a> {
    args: &'a [String],
    next: usize,
}

/// One argument: `key` is `--key` of `--key=value` (the whole argument otherwise).
#[derive(Debug, Clone, Copy)]
pub struct Arg<'a> {
    /// The argument as given.
    pub arg: &'a str,
    pub key: &'a str,
    inline: Option<&'a str>,
}

impl<'a> Args<'a> {
    pub fn new(args: &'a [String]) -> Self {
        Args { args, next: 0 }
    }

    /// The next argument, split at its first `=` when it starts with `--`.
    #[allow(clippy::should_implement_trait)]
    pub fn next(&mut self) -> Option<Arg<'a>> {
        let arg = self.args.get(self.next)?.as_str();
        self.next += 1;
        let (key, inline) = match arg.split_once('=') {
            Some((k, v)) if k.starts_with("--") => (k, Some(v)),
            _ => (arg, None),
        };
        Some(Arg { arg, key, inline })
    }

    /// The value of option `a`: after its `=`, else the next argument.
    pub fn value(&mut self, a: &Arg<'a>) -> Result<String, String> {
        if let Some(v) = a.inline {
            return Ok(v.to_string());
        }
        let v = self
            .args
            .get(self.next)
            .ok_or_else(|| format!("`{}` needs a value", a.key))?;
        self.next += 1;
        Ok(v.clone())
    }

    /// The value of option `a` as a positive integer ([`parse_count`]).
    pub fn count(&mut self, a: &Arg<'a>) -> Result<u32, String> {
        parse_count(a.key, &self.value(a)?)
    }
}

/// The value of `--ranks` or `--repeat`: a positive integer.
pub fn parse_count(key: &str, v: &str) -> Result<u32, String> {
    v.parse()
        .ok()
        .filter(|n| *n >= 1)
        .ok_or_else(|| format!("`{key} {v}`: expected a positive integer"))
}

/// This executable, which the points run as `fracporo run`.
pub fn current_exe() -> Result<String, String> {
    std::env::current_exe()
        .map(|p| p.display().to_string())
        .map_err(|e| format!("cannot locate the fracporo executable: {e}"))
}

/// Appends ` --ranks R`, ` --repeat N` and ` --quick` (those given) to a reproduce command.
pub fn flags_text(cmd: &mut String, ranks: Option<u32>, repeat: Option<u32>, quick: bool) {
    if let Some(r) = ranks {
        let _ = write!(cmd, " --ranks {r}");
    }
    if let Some(r) = repeat {
        let _ = write!(cmd, " --repeat {r}");
    }
    if quick {
        cmd.push_str(" --quick");
    }
}
