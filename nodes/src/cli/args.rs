//! What every command's arguments share: number parsers that refuse what the command cannot
//! use (NaN, infinities, out of range) before it runs, and the two kinds of error a command
//! ends with.
//!
//! Exit codes, the same in every command: 0 success, 1 the command ran and failed (a bag
//! that cannot be read, a hand-over that did not end HANDED_OVER, …), 2 the command line is
//! wrong (clap's own errors, and the checks here: a value out of range, two options that do
//! not go together). Numbers may be negative (`--fragility -1` is parsed, then refused as
//! outside [0, 1]).

use std::process::ExitCode;

use clap::{builder::ValueParser, Arg};

/// Why a command did not succeed.
#[derive(Debug, Clone, PartialEq)]
pub enum CmdError {
    /// The command line is wrong (exit 2).
    Usage(String),
    /// The command ran and failed (exit 1).
    Failed(String),
}

impl CmdError {
    pub fn exit_code(&self) -> ExitCode {
        match self {
            CmdError::Usage(_) => ExitCode::from(2),
            CmdError::Failed(_) => ExitCode::FAILURE,
        }
    }

    pub fn message(&self) -> &str {
        match self {
            CmdError::Usage(m) | CmdError::Failed(m) => m,
        }
    }
}

impl From<String> for CmdError {
    fn from(m: String) -> CmdError {
        CmdError::Failed(m)
    }
}

impl From<&str> for CmdError {
    fn from(m: &str) -> CmdError {
        CmdError::Failed(m.to_string())
    }
}

/// A wrong command line (exit 2).
pub fn usage(m: impl Into<String>) -> CmdError {
    CmdError::Usage(m.into())
}

fn number(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("{s:?} is not a number"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{s} is not a finite number"))
    }
}

/// A finite number.
pub fn finite() -> ValueParser {
    ValueParser::new(number)
}

/// A finite number ≥ 0.
pub fn non_negative() -> ValueParser {
    ValueParser::new(|s: &str| match number(s)? {
        v if v >= 0.0 => Ok(v),
        v => Err(format!("{v} is negative: needs 0 or more")),
    })
}

/// A finite number > 0.
pub fn positive() -> ValueParser {
    ValueParser::new(|s: &str| match number(s)? {
        v if v > 0.0 => Ok(v),
        v => Err(format!("{v}: needs a number above 0")),
    })
}

/// A finite number in [0, 1].
pub fn unit() -> ValueParser {
    ValueParser::new(|s: &str| match number(s)? {
        v if (0.0..=1.0).contains(&v) => Ok(v),
        v => Err(format!("{v} is outside [0, 1]")),
    })
}

/// A whole number ≥ 1.
pub fn count() -> ValueParser {
    ValueParser::new(|s: &str| match s.trim().parse::<usize>() {
        Ok(n) if n >= 1 => Ok(n),
        Ok(_) => Err("needs at least 1".to_string()),
        Err(_) => Err(format!("{s:?} is not a whole number")),
    })
}

/// `--name VALUE` with `parser`, negative numbers allowed.
pub fn number_arg(name: &'static str, parser: ValueParser, help: &'static str) -> Arg {
    Arg::new(name)
        .long(name)
        .value_parser(parser)
        .allow_negative_numbers(true)
        .help(help)
}

/// Comma-separated finite numbers (`x,y,z`), `n` of them.
pub fn numbers(s: &str, n: usize, what: &str) -> Result<Vec<f64>, CmdError> {
    let v = s
        .split(',')
        .map(number)
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| usage(format!("{what} {s:?}: {e}")))?;
    if v.len() != n {
        return Err(usage(format!(
            "{what} {s:?}: expected {n} comma-separated numbers, got {}",
            v.len()
        )));
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Command;

    fn parse(parser: ValueParser, v: &str) -> Result<f64, clap::error::ErrorKind> {
        Command::new("t")
            .arg(number_arg("x", parser, ""))
            .try_get_matches_from(["t", "--x", v])
            .map(|m| *m.get_one::<f64>("x").unwrap())
            .map_err(|e| e.kind())
    }

    #[test]
    fn numbers_are_finite_in_range_and_may_be_negative() {
        assert_eq!(parse(finite(), "-1"), Ok(-1.0));
        assert!(parse(finite(), "nan").is_err());
        assert!(parse(finite(), "inf").is_err());
        assert!(parse(unit(), "-1").is_err());
        assert_eq!(parse(unit(), "0.5"), Ok(0.5));
        assert!(parse(non_negative(), "-0.1").is_err());
        assert!(parse(positive(), "0").is_err());
        assert_eq!(
            numbers("1, -2,3", 3, "--goal").unwrap(),
            vec![1.0, -2.0, 3.0]
        );
        assert!(matches!(
            numbers("1,2", 3, "--goal"),
            Err(CmdError::Usage(_))
        ));
        assert!(matches!(
            numbers("1,nan,2", 3, "--goal"),
            Err(CmdError::Usage(_))
        ));
        assert_eq!(usage("x").exit_code(), ExitCode::from(2));
        assert_eq!(CmdError::from("x").exit_code(), ExitCode::FAILURE);
    }
}
