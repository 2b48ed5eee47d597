use thiserror::Error;

/// A failure inside a model callback (right-hand side, Jacobian, root functions).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("{message}")]
pub struct ModelError {
    pub message: String,
    /// A recoverable failure lets CVODE retry with a smaller step (positive return code);
    /// a fatal one stops the integration (negative return code).
    pub recoverable: bool,
}

impl ModelError {
    pub fn fatal(message: impl Into<String>) -> Self {
        Self {
            message: message.into(),
            recoverable: false,
        }
    }

    pub fn recoverable(message: impl Into<String>) -> Self {
        Self {
            message: message.into(),
            recoverable: true,
        }
    }
}

/// Every way an integration can fail. SUNDIALS return codes all pass one chokepoint
/// (`check` in `crate::sundials`), which fills in the function, the flag's name, the time reached
/// and SUNDIALS's own message.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SolverError {
    #[error(
        "{function} failed{} with {flag_name} ({flag}){}",
        at_time(*t),
        suffix(message)
    )]
    Sundials {
        function: &'static str,
        flag: i32,
        flag_name: String,
        t: f64,
        message: Option<String>,
    },
    #[error(
        "the model's {callback} {}{}: {cause} ({function} returned {flag_name})",
        if *panicked { "panicked" } else { "failed" },
        at_time(*t)
    )]
    Callback {
        callback: &'static str,
        function: &'static str,
        flag: i32,
        flag_name: String,
        t: f64,
        cause: String,
        panicked: bool,
    },
    #[error("SUNDIALS could not allocate {0}")]
    Allocation(&'static str),
    #[error("invalid solver input: {0}")]
    Input(String),
}

/// " at t = …", or nothing for solvers without a time (KINSOL reports NaN).
fn at_time(t: f64) -> String {
    if t.is_nan() {
        String::new()
    } else {
        format!(" at t = {}", crate::check::show(t))
    }
}

fn suffix(message: &Option<String>) -> String {
    message
        .as_ref()
        .map(|m| format!(": {m}"))
        .unwrap_or_default()
}

impl SolverError {
    /// The time the integration had reached, where known.
    pub fn time_reached(&self) -> Option<f64> {
        match self {
            Self::Sundials { t, .. } | Self::Callback { t, .. } => Some(*t),
            _ => None,
        }
    }

    /// The SUNDIALS flag, where one was returned.
    pub fn flag(&self) -> Option<i32> {
        match self {
            Self::Sundials { flag, .. } | Self::Callback { flag, .. } => Some(*flag),
            _ => None,
        }
    }
}
