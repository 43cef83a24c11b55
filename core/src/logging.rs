//! Logs of every process: `tracing` events on stderr, filtered as `RUST_LOG` says (default `info`), in a
//! human format or as one JSON object per line for a cluster's log collector. Standard output stays for
//! what a command prints as its result (tables, reports).

use std::io::IsTerminal;
use std::str::FromStr;

use tracing_subscriber::EnvFilter;

/// How log events are written.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LogFormat {
    /// `2026-12-18T00:00:00Z  INFO hover_train::role: serving actors address=…`, coloured on a terminal.
    #[default]
    Human,
    /// One object per line: `timestamp`, `level`, `target`, the event's fields (`message` included) at
    /// the top level.
    Json,
}

impl LogFormat {
    pub fn as_str(self) -> &'static str {
        match self {
            LogFormat::Human => "human",
            LogFormat::Json => "json",
        }
    }
}

impl FromStr for LogFormat {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "human" => Ok(LogFormat::Human),
            "json" => Ok(LogFormat::Json),
            other => Err(format!("log format `{other}`: expected `human` or `json`")),
        }
    }
}

impl std::fmt::Display for LogFormat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

#[derive(Debug, thiserror::Error)]
pub enum LoggingError {
    #[error("RUST_LOG: {0}")]
    Filter(String),
    #[error("a logger is already installed in this process")]
    AlreadyInstalled,
}

/// Installs the process's logger. Call once, first thing in `main`.
pub fn init(format: LogFormat) -> Result<(), LoggingError> {
    let filter = filter_from(std::env::var("RUST_LOG").ok().as_deref())?;
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr);
    let installed = match format {
        LogFormat::Human => builder.with_ansi(std::io::stderr().is_terminal()).try_init(),
        LogFormat::Json => builder
            .json()
            .flatten_event(true)
            .with_current_span(false)
            .with_span_list(false)
            .try_init(),
    };
    installed.map_err(|_| LoggingError::AlreadyInstalled)
}

/// `RUST_LOG`'s directives (`info`, `hover_train=debug,tonic=warn`, …); `info` when unset or empty. A
/// directive that does not parse is an error, not a silently wider or narrower filter.
fn filter_from(directives: Option<&str>) -> Result<EnvFilter, LoggingError> {
    let directives = directives.map(str::trim).filter(|d| !d.is_empty()).unwrap_or("info");
    EnvFilter::builder()
        .parse(directives)
        .map_err(|e| LoggingError::Filter(format!("`{directives}`: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_parse_and_print_back() {
        for format in [LogFormat::Human, LogFormat::Json] {
            assert_eq!(format.as_str().parse::<LogFormat>(), Ok(format));
        }
        assert!("yaml".parse::<LogFormat>().unwrap_err().contains("`yaml`"));
    }

    #[test]
    fn an_unset_filter_is_info_and_a_bad_one_is_refused() {
        assert_eq!(filter_from(None).unwrap().to_string(), "info");
        assert_eq!(filter_from(Some("  ")).unwrap().to_string(), "info");
        assert_eq!(
            filter_from(Some("hover_train=debug")).unwrap().to_string(),
            "hover_train=debug"
        );
        let error = filter_from(Some("hover_train=loud")).unwrap_err().to_string();
        assert!(error.contains("hover_train=loud"), "{error}");
    }
}
