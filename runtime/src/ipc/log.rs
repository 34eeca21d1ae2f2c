//! The daemon's log: one line per event on stderr, `TIME LEVEL message`, filtered by level.
//! A tiny writer of its own, so the library picks no global logger for its users.

use core::fmt;
use std::io::Write;
use std::str::FromStr;

/// How much the daemon logs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum LogLevel {
    /// Only failures of the daemon itself.
    Error,
    /// Also refused payloads and lost peers.
    Warn,
    /// Also one line per request and per lifecycle step (the default).
    Info,
    /// Also one line per scene received.
    Debug,
}

impl FromStr for LogLevel {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "error" => Ok(LogLevel::Error),
            "warn" | "warning" => Ok(LogLevel::Warn),
            "info" => Ok(LogLevel::Info),
            "debug" => Ok(LogLevel::Debug),
            _ => Err(format!("unknown log level `{s}` (expected error, warn, info or debug)")),
        }
    }
}

impl fmt::Display for LogLevel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // `pad` so that `{:<5}` aligns the log lines.
        f.pad(match self {
            LogLevel::Error => "ERROR",
            LogLevel::Warn => "WARN",
            LogLevel::Info => "INFO",
            LogLevel::Debug => "DEBUG",
        })
    }
}

/// Writes log lines at or above a level to stderr.
#[derive(Clone, Copy, Debug)]
pub struct Log {
    level: LogLevel,
}

impl Log {
    /// A log that keeps lines at `level` and above.
    pub fn new(level: LogLevel) -> Self {
        Log { level }
    }

    /// True when lines at `level` are written (to skip formatting costly lines).
    pub fn enabled(&self, level: LogLevel) -> bool {
        level <= self.level
    }

    /// Writes one line at `level`.
    pub fn line(&self, level: LogLevel, args: fmt::Arguments<'_>) {
        if self.enabled(level) {
            let ts = utc(super::messages::now_ns());
            // A closed stderr must not stop the daemon.
            let _ = writeln!(std::io::stderr().lock(), "{ts} {level:<5} {args}");
        }
    }
}

/// `YYYY-MM-DDTHH:MM:SS.mmmZ` for nanoseconds since the UNIX epoch.
pub(crate) fn utc(ns: u64) -> String {
    let secs = ns / 1_000_000_000;
    let ms = (ns / 1_000_000) % 1000;
    let (days, rem) = (secs / 86_400, secs % 86_400);
    // Howard Hinnant's civil-from-days, for days since 1970-01-01.
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}.{ms:03}Z", rem / 3600, rem / 60 % 60, rem % 60)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_formats_known_instants() {
        assert_eq!(utc(0), "1970-01-01T00:00:00.000Z");
        // 2026-12-13T17:19:34.250Z.
        assert_eq!(utc(1_797_182_374_250_000_000), "2026-12-13T17:19:34.250Z");
        // A leap day.
        assert_eq!(utc(951_782_400_000_000_000), "2000-02-29T00:00:00.000Z");
    }

    #[test]
    fn levels_parse_and_filter() {
        assert_eq!("WARN".parse::<LogLevel>(), Ok(LogLevel::Warn));
        assert!("loud".parse::<LogLevel>().is_err());
        let log = Log::new(LogLevel::Info);
        assert!(log.enabled(LogLevel::Error));
        assert!(!log.enabled(LogLevel::Debug));
    }
}
