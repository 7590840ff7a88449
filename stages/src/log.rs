//! Minimal logging on stderr: `<program>: <level>: <message>`, filtered by a process-wide
//! level (`--log-level error|warn|info|debug`). Stage loops log rare things only (start, end
//! of stream, gaps, errors); nothing is logged per block.

use std::sync::OnceLock;
use std::sync::atomic::{AtomicU8, Ordering};

/// Severity of a log line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    /// Something failed.
    Error = 0,
    /// Something was lost or doubtful.
    Warn = 1,
    /// Start, end, summaries.
    Info = 2,
    /// Details.
    Debug = 3,
}

impl std::str::FromStr for Level {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "error" => Ok(Level::Error),
            "warn" | "warning" => Ok(Level::Warn),
            "info" => Ok(Level::Info),
            "debug" | "trace" => Ok(Level::Debug),
            other => Err(format!("{other:?}: expected error, warn, info or debug")),
        }
    }
}

static LEVEL: AtomicU8 = AtomicU8::new(Level::Info as u8);
static PROGRAM: OnceLock<String> = OnceLock::new();

/// Sets the process-wide level.
pub fn set_level(level: Level) {
    LEVEL.store(level as u8, Ordering::Relaxed);
}

/// Sets the program name shown in front of every line (once; later calls are ignored).
pub fn set_program(name: &str) {
    let _ = PROGRAM.set(name.to_owned());
}

/// Whether lines of `level` are shown.
pub fn enabled(level: Level) -> bool {
    level as u8 <= LEVEL.load(Ordering::Relaxed)
}

/// Writes one line (use the macros).
pub fn emit(level: Level, args: std::fmt::Arguments<'_>) {
    if enabled(level) {
        let name = PROGRAM.get().map_or("bwim", String::as_str);
        let tag = match level {
            Level::Error => "error",
            Level::Warn => "warning",
            Level::Info => "info",
            Level::Debug => "debug",
        };
        // One write per line: stderr is unbuffered, and `eprintln!` writes each piece of
        // the format on its own, so the stages' lines (one shared stderr under `bwim run`)
        // interleaved mid-line. A single write of a line shorter than PIPE_BUF is atomic.
        let line = format!("{name}: {tag}: {args}\n");
        let _ = std::io::Write::write_all(&mut std::io::stderr().lock(), line.as_bytes());
    }
}

/// Logs an error line.
#[macro_export]
macro_rules! log_error { ($($t:tt)*) => { $crate::log::emit($crate::log::Level::Error, format_args!($($t)*)) } }
/// Logs a warning line.
#[macro_export]
macro_rules! log_warn { ($($t:tt)*) => { $crate::log::emit($crate::log::Level::Warn, format_args!($($t)*)) } }
/// Logs an info line.
#[macro_export]
macro_rules! log_info { ($($t:tt)*) => { $crate::log::emit($crate::log::Level::Info, format_args!($($t)*)) } }
/// Logs a debug line.
#[macro_export]
macro_rules! log_debug { ($($t:tt)*) => { $crate::log::emit($crate::log::Level::Debug, format_args!($($t)*)) } }
