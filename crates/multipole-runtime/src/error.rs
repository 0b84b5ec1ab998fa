//! Runtime failures: what failed, where (sweep point) or when (time), with the last values.

use multipole_solve::LoopError;

/// Where in a run something happened.
#[derive(Clone, Debug, PartialEq)]
pub enum At {
    /// A sweep point (from 1) of `of`, with the swept values.
    Point {
        index: usize,
        of: usize,
        values: Vec<(String, f64)>,
    },
    /// A time of a transient.
    Time(f64),
    /// Finding the initial state.
    Init,
}

impl std::fmt::Display for At {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            At::Point { index, of, values } => {
                write!(f, "at sweep point {index} of {of}")?;
                if !values.is_empty() {
                    let v: Vec<String> =
                        values.iter().map(|(n, x)| format!("{n} = {x:e}")).collect();
                    write!(f, " ({})", v.join(", "))?;
                }
                Ok(())
            }
            At::Time(t) => write!(f, "at t = {t} s"),
            At::Init => write!(f, "while finding the initial state"),
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// A loop block did not converge.
    #[error("block {block} (tears {tears}) did not converge {at}: {error}{last}")]
    Loop {
        block: u32,
        tears: String,
        at: At,
        error: Box<LoopError>,
        /// The first value computed up to the block that is not a number (`; \`x\` is inf`),
        /// if one is, then the tears' last guesses and residuals (`; last values: ...`).
        last: String,
    },
    /// A variable became infinite or not a number.
    #[error("`{var}` is {value} {at}")]
    NotFinite { var: String, value: f64, at: At },
    #[error("cannot write `{path}`: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    /// An integration method could not go on (its step fell below what it can take); `cause`
    /// is what failed at the last point it tried, where something did.
    #[error("{method} failed {at}: {message}{}{}", cause.as_ref().map(|c| format!("; at its last trial {c}")).unwrap_or_default(), fastest.as_ref().map(|f| format!("; the fastest state at the last step: `{}` = {:e}, changing by {:e} per second", f.0, f.1, f.2)).unwrap_or_default())]
    Integrator {
        method: &'static str,
        at: At,
        message: String,
        cause: Option<Box<RunError>>,
        /// Without a cause: the state that changed fastest, relative to its value, at the last
        /// accepted step (its name, value and rate).
        fastest: Option<Box<(String, f64, f64)>>,
    },
    /// The plan or process cannot be run as asked.
    #[error("{0}")]
    Setup(String),
    /// The caller stopped the run at this time (a row callback returned `false`).
    #[error("stopped by the caller at t = {0} s")]
    Stopped(f64),
    /// A point's failure read back from a shard of a study (`--shard`): its code, message,
    /// variables and time as the shard's run found them.
    #[error("{message}")]
    Recorded {
        code: String,
        message: String,
        vars: Vec<String>,
        time: Option<f64>,
    },
}

impl RunError {
    /// The stable code of the failure (`docs/diagnostics.md`; the front end's `Code` of the
    /// same text, which `multipole-run`'s tests check).
    pub fn code(&self) -> &str {
        match self {
            RunError::Loop { .. } => "E0302",
            RunError::NotFinite { .. } => "E0301",
            RunError::Io { .. } => "E0305",
            RunError::Integrator { .. } => "E0303",
            RunError::Setup(_) | RunError::Stopped(_) => "E0304",
            RunError::Recorded { code, .. } => code,
        }
    }

    /// When in a transient the failure happened, where it says.
    pub fn time(&self) -> Option<f64> {
        match self {
            RunError::Loop { at, .. }
            | RunError::NotFinite { at, .. }
            | RunError::Integrator { at, .. } => match at {
                At::Time(t) => Some(*t),
                _ => None,
            },
            RunError::Recorded { time, .. } => *time,
            _ => None,
        }
    }

    /// The variables the failure is about, by name: the one not finite, or a loop's tears
    /// (an integrator's failure: its cause's).
    pub fn vars(&self) -> Vec<&str> {
        match self {
            RunError::NotFinite { var, .. } => vec![var.as_str()],
            RunError::Loop { tears, .. } => tears.split(", ").collect(),
            RunError::Integrator { cause: Some(c), .. } => c.vars(),
            RunError::Integrator {
                fastest: Some(f), ..
            } => vec![f.0.as_str()],
            RunError::Recorded { vars, .. } => vars.iter().map(String::as_str).collect(),
            _ => Vec::new(),
        }
    }
}
