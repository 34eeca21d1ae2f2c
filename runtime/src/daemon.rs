//! The `lingo-runtime` daemon: `lingo-runtime serve [--model ONNX] [--config FILE] ...`, its
//! config file (TOML or JSON, docs/contracts/ipc.md "Configuration") and its lifecycle. The binary's
//! `main` and the test harness's copy of it (tests/src/bin) both call [`main_from`].

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use anyhow::{Context, bail};
use clap::Parser;
use lingo_core::status::Class;
use serde::Deserialize;

use crate::Pipeline;
use crate::ipc::{DEFAULT_PREFIX, Endpoint, Log, LogLevel, Server, ServerConfig, ServiceConfig};
use crate::pipeline::Resolution;

/// The model the daemon loads when neither `--model` nor the config file names one.
pub const DEFAULT_MODEL: &str = "models/lingo-default.onnx";

/// lingo-runtime: grounds instructions for other processes over iceoryx2 shared memory.
#[derive(Parser, Debug)]
#[command(name = "lingo-runtime", version, about)]
pub enum Cli {
    /// Serve grounding requests (runs until SIGINT or SIGTERM).
    Serve(ServeArgs),
}

/// `lingo-runtime serve`: flags override the config file, which overrides the defaults.
#[derive(clap::Args, Debug, Default)]
pub struct ServeArgs {
    /// The estimator file (default: models/lingo-default.onnx).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// A config file, TOML (`.toml`) or JSON (`.json`).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Service-name prefix (default: lingo).
    #[arg(long)]
    pub prefix: Option<String>,
    /// A scene older than this many milliseconds is refused as stale (default: 2000).
    #[arg(long)]
    pub staleness_ms: Option<u64>,
    /// Grid cells over the workspace, NXxNY (default: chosen from the cell size).
    #[arg(long, value_parser = parse_grid, conflicts_with = "cell_size")]
    pub grid: Option<(u16, u16)>,
    /// Largest cell side, metres (default: 0.0015625, i.e. 640x320 on the default workspace).
    #[arg(long)]
    pub cell_size: Option<f32>,
    /// Minimum distance between ranked alternatives, metres (default: 0.05).
    #[arg(long)]
    pub min_separation: Option<f32>,
    /// Threads for the goal search, 1 to 64, or 0 for one per core (default: 0). Replies are
    /// the same bits for every count.
    #[arg(long)]
    pub search_threads: Option<usize>,
    /// Absent means no (pipeline rule 3): refuse a reference or a moved object's label that
    /// names no object (a contradicting colour, head noun or kind), with `invalid-request` or
    /// `unknown-source-label`, instead of taking the nearest (the default, as the library's).
    #[arg(long)]
    pub absent_means_no: bool,
    /// error, warn, info (default) or debug.
    #[arg(long)]
    pub log_level: Option<LogLevel>,
}

/// The config file's fields; all optional, unknown fields refused (a typo is an error, not a
/// silently ignored setting).
#[derive(Deserialize, Debug, Default, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ConfigFile {
    /// Service-name prefix.
    pub service_prefix: Option<String>,
    /// The estimator file; a relative path is relative to the config file's folder.
    pub model: Option<PathBuf>,
    /// Staleness limit, milliseconds.
    pub staleness_ms: Option<u64>,
    /// Grid cells `[nx, ny]` (exclusive with `cell_size_m`).
    pub grid: Option<[u16; 2]>,
    /// Largest cell side, metres.
    pub cell_size_m: Option<f32>,
    /// Minimum distance between ranked alternatives, metres.
    pub min_separation: Option<f32>,
    /// Threads for the goal search, 0 for one per core.
    pub search_threads: Option<usize>,
    /// Absent means no (`--absent-means-no`).
    pub absent_means_no: Option<bool>,
    /// Log level.
    pub log_level: Option<String>,
    /// Dead-node cleanup interval, milliseconds.
    pub housekeeping_ms: Option<u64>,
}

impl ConfigFile {
    /// Parses a config file's text; `json` selects JSON, otherwise TOML.
    pub fn parse(text: &str, json: bool) -> anyhow::Result<Self> {
        Ok(if json { serde_json::from_str(text)? } else { toml::from_str(text)? })
    }

    /// Reads and parses the file at `path` (JSON when its extension is `.json`).
    pub fn read(path: &Path) -> anyhow::Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let json = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("json"));
        let mut c = Self::parse(&text, json)
            .with_context(|| format!("invalid config file {}", path.display()))?;
        if let (Some(m), Some(dir)) = (&c.model, path.parent())
            && m.is_relative()
        {
            c.model = Some(dir.join(m));
        }
        Ok(c)
    }
}

/// The most goal-search threads a config may ask for (more would only wait on each other: the
/// mass pass has `lingo_core::MASS_TILES` tiles).
pub const MAX_SEARCH_THREADS: usize = 64;

/// Everything the daemon needs, resolved from the defaults, the file and the flags.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// The estimator file.
    pub model: PathBuf,
    /// Service-name prefix.
    pub prefix: String,
    /// Grounding settings.
    pub ground: ServiceConfig,
    /// Log level.
    pub log_level: LogLevel,
    /// Dead-node cleanup interval.
    pub housekeeping: Duration,
}

fn parse_grid(s: &str) -> Result<(u16, u16), String> {
    let (a, b) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("expected NXxNY, e.g. 640x320, not `{s}`"))?;
    let p = |v: &str| v.trim().parse::<u16>().map_err(|e| format!("`{v}` in `{s}`: {e}"));
    Ok((p(a)?, p(b)?))
}

impl Settings {
    /// Flags over the file over the defaults.
    pub fn resolve(args: &ServeArgs, file: &ConfigFile) -> anyhow::Result<Self> {
        let d = ServiceConfig::default();
        let log_level = match (&args.log_level, &file.log_level) {
            (Some(l), _) => *l,
            (None, Some(s)) => s.parse().map_err(anyhow::Error::msg)?,
            (None, None) => LogLevel::Info,
        };
        if file.grid.is_some() && file.cell_size_m.is_some() {
            bail!("the config sets both grid and cell_size_m; set one");
        }
        // A flag wins over the file, whichever of the two it sets.
        let grid = match (args.grid, args.cell_size, file.grid, file.cell_size_m) {
            (Some((x, y)), ..) | (None, None, Some([x, y]), _) => Resolution::Cells(x, y),
            (None, Some(c), ..) | (None, None, None, Some(c)) => Resolution::CellSize(c),
            (None, None, None, None) => d.grid,
        };
        grid.check().map_err(|e| match grid {
            Resolution::Cells(x, y) => anyhow::anyhow!("the grid {x}x{y}: {e}"),
            Resolution::CellSize(c) => anyhow::anyhow!("cell size {c}: {e}"),
        })?;
        let min_separation =
            args.min_separation.or(file.min_separation).unwrap_or(d.min_separation);
        if !(min_separation.is_finite() && min_separation >= 0.0) {
            bail!("min_separation {min_separation} must be finite and non-negative");
        }
        let staleness = args
            .staleness_ms
            .or(file.staleness_ms)
            .map(Duration::from_millis)
            .unwrap_or(d.staleness);
        let search_threads =
            args.search_threads.or(file.search_threads).unwrap_or(d.search_threads);
        if search_threads > MAX_SEARCH_THREADS {
            bail!(
                "search_threads {search_threads} is over the limit of {MAX_SEARCH_THREADS} (0 means one per core)"
            );
        }
        Ok(Settings {
            model: args
                .model
                .clone()
                .or(file.model.clone())
                .unwrap_or_else(|| PathBuf::from(DEFAULT_MODEL)),
            prefix: args
                .prefix
                .clone()
                .or(file.service_prefix.clone())
                .unwrap_or_else(|| DEFAULT_PREFIX.into()),
            ground: ServiceConfig {
                staleness,
                grid,
                min_separation,
                search_threads,
                absent_means_no: args.absent_means_no || file.absent_means_no.unwrap_or(false),
            },
            log_level,
            housekeeping: Duration::from_millis(file.housekeeping_ms.unwrap_or(1000).max(10)),
        })
    }
}

/// Loads the model, opens the services and serves until a signal.
pub fn serve(args: &ServeArgs) -> anyhow::Result<()> {
    let file = match &args.config {
        Some(p) => ConfigFile::read(p)?,
        None => ConfigFile::default(),
    };
    let s = Settings::resolve(args, &file)?;
    let log = Log::new(s.log_level);
    crate::ipc::set_iceoryx2_log_level(if s.log_level >= LogLevel::Debug {
        iceoryx2::prelude::LogLevel::Warn
    } else {
        iceoryx2::prelude::LogLevel::Error
    });
    if !s.model.exists() {
        bail!(
            "the model file {} does not exist{}",
            s.model.display(),
            if args.model.is_none() && file.model.is_none() {
                " (the default model is not trained yet: pass --model FILE, e.g. one written by `lingo-export init`)"
            } else {
                ""
            }
        );
    }
    // The one loader: the model with the encoder its metadata names (text-mode requests are
    // embedded with it).
    let pipeline = Pipeline::load(&s.model)
        .with_context(|| format!("cannot load the model {}", s.model.display()))?;
    let m = pipeline.estimator().metadata();
    log.line(
        LogLevel::Info,
        format_args!(
            "model {}: encoder {} (dim {}), {} edge predicates, calibration: {}",
            s.model.display(),
            m.encoder_id,
            m.encoder_dim,
            m.edge_predicates.len(),
            pipeline.calibration().summary()
        ),
    );
    let node_name = format!("lingo-runtime-{}", std::process::id());
    let ep = Endpoint::new(&s.prefix, &node_name).map_err(service_error)?;
    let config = ServerConfig { ground: s.ground.clone(), housekeeping: s.housekeeping, log };
    let server = Server::new(ep, pipeline, config).map_err(service_error)?;
    log.line(
        LogLevel::Info,
        format_args!(
            "serving {} (scenes {}, goals {}), grid {}, staleness {} ms, pid {}",
            server.endpoint().names().ground,
            server.endpoint().names().scene,
            server.endpoint().names().goal,
            match s.ground.grid {
                Resolution::Cells(x, y) => format!("{x}x{y}"),
                Resolution::CellSize(c) => format!("of {c} m cells"),
            },
            s.ground.staleness.as_millis(),
            std::process::id()
        ),
    );
    let stats = server.run().map_err(|e| ServeFailure(e.into()))?;
    log.line(
        LogLevel::Info,
        format_args!(
            "stopping on a termination signal: {} requests ({} errors), {} scenes, {} dead nodes removed",
            stats.requests, stats.errors, stats.scenes, stats.dead_nodes
        ),
    );
    Ok(())
}

/// The service or the machine failed (exit status 1): iceoryx2 refusing to set up the services,
/// or serving failing after a clean start. Bad flags, a bad config file or model, or a prefix
/// that makes no valid service name are bad input (2). It reads as the error it wraps.
#[derive(Debug)]
struct ServeFailure(anyhow::Error);

impl std::fmt::Display for ServeFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:#}", self.0)
    }
}

impl std::error::Error for ServeFailure {}

/// An IPC error while setting up: a prefix that makes no valid service name is bad input (2),
/// anything else iceoryx2 refuses is a failure ([`ServeFailure`], 1).
fn service_error(e: crate::ipc::IpcError) -> anyhow::Error {
    match e {
        crate::ipc::IpcError::BadName { .. } => e.into(),
        other => ServeFailure(other.into()).into(),
    }
}

/// The daemon's `main` for the given arguments (the program name first): exit 0 after a clean
/// shutdown, 2 with one `error: ...` line on stderr for bad input (flags, config file, model,
/// prefix), 1 with one line when the services cannot be set up or serving fails after the
/// start (docs/guides/ground.md, "Exit status and errors").
pub fn main_from<I, T>(args: I) -> ExitCode
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let Cli::Serve(a) = match crate::cli::parse_from::<Cli, _, _>(args) {
        Ok(cli) => cli,
        Err(status) => return status,
    };
    match serve(&a) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let class = if e.is::<ServeFailure>() { Class::Failure } else { Class::BadInput };
            crate::cli::fail(class, &format!("{e:#}"))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_override_the_file_and_the_file_overrides_the_defaults() {
        let file = ConfigFile::parse(
            "service_prefix = \"robot\"\nstaleness_ms = 500\ngrid = [64, 32]\nlog_level = \"debug\"\n",
            false,
        )
        .unwrap();
        let s = Settings::resolve(&ServeArgs::default(), &file).unwrap();
        assert_eq!(s.prefix, "robot");
        assert_eq!(s.ground.grid, Resolution::Cells(64, 32));
        assert_eq!(s.ground.staleness, Duration::from_millis(500));
        assert_eq!(s.log_level, LogLevel::Debug);
        assert_eq!(s.model, PathBuf::from(DEFAULT_MODEL));
        let args =
            ServeArgs { grid: Some((10, 5)), prefix: Some("x".into()), ..ServeArgs::default() };
        let s = Settings::resolve(&args, &file).unwrap();
        assert_eq!((s.prefix.as_str(), s.ground.grid), ("x", Resolution::Cells(10, 5)));
        let args = ServeArgs { cell_size: Some(0.002), ..ServeArgs::default() };
        assert_eq!(
            Settings::resolve(&args, &file).unwrap().ground.grid,
            Resolution::CellSize(0.002)
        );
        let none = ConfigFile::default();
        assert_eq!(
            Settings::resolve(&ServeArgs::default(), &none).unwrap().ground.grid,
            Resolution::default()
        );
        assert_eq!(
            Settings::resolve(&ServeArgs::default(), &none).unwrap().ground.search_threads,
            0
        );
        let two = ConfigFile::parse("search_threads = 2", false).unwrap();
        assert_eq!(
            Settings::resolve(&ServeArgs::default(), &two).unwrap().ground.search_threads,
            2
        );
        assert!(!Settings::resolve(&ServeArgs::default(), &none).unwrap().ground.absent_means_no);
        let strict = ConfigFile::parse("absent_means_no = true", false).unwrap();
        assert!(Settings::resolve(&ServeArgs::default(), &strict).unwrap().ground.absent_means_no);
        let flag = ServeArgs { absent_means_no: true, ..ServeArgs::default() };
        assert!(Settings::resolve(&flag, &none).unwrap().ground.absent_means_no);
        let flag = ServeArgs { search_threads: Some(1), ..ServeArgs::default() };
        assert_eq!(Settings::resolve(&flag, &two).unwrap().ground.search_threads, 1);
        let many = ConfigFile::parse("search_threads = 65", false).unwrap();
        let err = Settings::resolve(&ServeArgs::default(), &many).unwrap_err().to_string();
        assert!(err.contains("search_threads 65 is over the limit of 64"), "{err}");
    }

    #[test]
    fn json_config_and_bad_values_are_errors_with_reasons() {
        let f = ConfigFile::parse(r#"{"model": "m.onnx", "grid": [8, 4]}"#, true).unwrap();
        assert_eq!(f.model, Some(PathBuf::from("m.onnx")));
        assert!(ConfigFile::parse("stalenes_ms = 3", false).is_err(), "a misspelt key is refused");
        let f = ConfigFile::parse("grid = [0, 4]", false).unwrap();
        assert!(
            Settings::resolve(&ServeArgs::default(), &f)
                .unwrap_err()
                .to_string()
                .contains("from 1 to")
        );
        let f = ConfigFile::parse("grid = [8192, 8192]", false).unwrap();
        assert!(
            Settings::resolve(&ServeArgs::default(), &f)
                .unwrap_err()
                .to_string()
                .contains("MAX_GRID_CELLS")
        );
        let f = ConfigFile::parse("grid = [64, 32]\ncell_size_m = 0.01", false).unwrap();
        assert!(
            Settings::resolve(&ServeArgs::default(), &f)
                .unwrap_err()
                .to_string()
                .contains("set one")
        );
        let f = ConfigFile::parse("cell_size_m = -1.0", false).unwrap();
        assert!(
            Settings::resolve(&ServeArgs::default(), &f)
                .unwrap_err()
                .to_string()
                .contains("cell size -1")
        );
        let f = ConfigFile::parse("log_level = \"loud\"", false).unwrap();
        assert!(Settings::resolve(&ServeArgs::default(), &f).is_err());
        assert_eq!(parse_grid("64x32"), Ok((64, 32)));
        assert!(parse_grid("64").is_err());
    }
}
