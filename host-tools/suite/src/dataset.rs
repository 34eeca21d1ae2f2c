//! Dataset files: one episode per line (JSON Lines), written with a stable field order and
//! read back with errors that name the file and the line.

use std::fmt;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

use super::episode::Episode;
use super::generate::{GenerateError, generate};
use super::scene_file::SceneFileError;
use super::task::{Split, Task, UnknownTask};

/// Why a dataset could not be generated, written or read. Every message about a file starts
/// with what was done to it or with `path:line:`.
#[derive(Debug)]
#[non_exhaustive]
pub enum DatasetError {
    /// An episode could not be generated.
    Generate(GenerateError),
    /// The file could not be created.
    Create {
        /// The file.
        path: PathBuf,
        /// Why.
        error: std::io::Error,
    },
    /// Writing the file failed.
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        error: std::io::Error,
    },
    /// The file could not be opened.
    Open {
        /// The file.
        path: PathBuf,
        /// Why.
        error: std::io::Error,
    },
    /// A line could not be read (an I/O error, or bytes that are not UTF-8).
    ReadLine {
        /// The file.
        path: PathBuf,
        /// The 1-based line.
        line: usize,
        /// Why.
        error: std::io::Error,
    },
    /// A line is not a valid episode.
    Episode {
        /// The file.
        path: PathBuf,
        /// The 1-based line.
        line: usize,
        /// What is wrong with it.
        error: EpisodeError,
    },
}

impl fmt::Display for DatasetError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DatasetError::Generate(e) => e.fmt(f),
            DatasetError::Create { path, error } => {
                write!(f, "cannot create {}: {error}", path.display())
            }
            DatasetError::Write { path, error } => {
                write!(f, "cannot write {}: {error}", path.display())
            }
            DatasetError::Open { path, error } => {
                write!(f, "cannot open {}: {error}", path.display())
            }
            DatasetError::ReadLine { path, line, error } => {
                write!(f, "{}:{line}: cannot read line: {error}", path.display())
            }
            DatasetError::Episode { path, line, error } => {
                write!(f, "{}:{line}: {error}", path.display())
            }
        }
    }
}

/// Each message includes the wrapped error's, so its own source is reported instead (an error
/// reporter that walks the chain prints each message once).
impl std::error::Error for DatasetError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            DatasetError::Generate(e) => e.source(),
            DatasetError::Create { error, .. }
            | DatasetError::Write { error, .. }
            | DatasetError::Open { error, .. }
            | DatasetError::ReadLine { error, .. } => error.source(),
            DatasetError::Episode { error, .. } => error.source(),
        }
    }
}

impl From<GenerateError> for DatasetError {
    fn from(e: GenerateError) -> Self {
        DatasetError::Generate(e)
    }
}

/// Why one line of a dataset is not a valid episode.
#[derive(Debug)]
#[non_exhaustive]
pub enum EpisodeError {
    /// Not JSON, or JSON of another shape.
    Json(serde_json::Error),
    /// The scene breaks a rule of the scene file.
    Scene(SceneFileError),
    /// The task is not one of the suite's.
    Task(UnknownTask),
    /// The moved object is not in the scene.
    Target {
        /// Its id.
        id: u32,
    },
    /// The parse and the checks do not pair up (one check per relation, "between A and B"'s
    /// two parse steps one).
    Steps {
        /// Parse steps.
        parse: usize,
        /// Checks.
        checks: usize,
    },
    /// A parse step or a check names an object that is not in the scene.
    Reference {
        /// The id named.
        id: u32,
    },
    /// A goal coordinate is NaN or infinite.
    Goal,
}

impl fmt::Display for EpisodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EpisodeError::Json(e) => write!(f, "invalid episode JSON: {e}"),
            EpisodeError::Scene(e) => e.fmt(f),
            EpisodeError::Task(e) => e.fmt(f),
            EpisodeError::Target { id } => write!(f, "target {id} is not an object of the scene"),
            EpisodeError::Steps { parse, checks } => write!(
                f,
                "{parse} parse steps but {checks} checks (need one check per relation, a \"between\" \
                 pair of steps one, and at least one)"
            ),
            EpisodeError::Reference { id } => {
                write!(f, "reference {id} is not an object of the scene")
            }
            EpisodeError::Goal => f.write_str("goal must be finite"),
        }
    }
}

/// Each message includes the wrapped error's, so its own source is reported instead.
impl std::error::Error for EpisodeError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            EpisodeError::Json(e) => e.source(),
            EpisodeError::Scene(e) => e.source(),
            EpisodeError::Task(e) => e.source(),
            _ => None,
        }
    }
}

/// The file a split is written to inside `dir`: `{task}-{split}.jsonl`.
pub fn file_name(dir: &Path, task: Task, split: Split) -> PathBuf {
    dir.join(format!("{}-{}.jsonl", task.name(), split.name()))
}

/// Generates `n` episodes of a split (each from its own seed, see [`Split::seed`]).
pub fn generate_split(
    task: Task,
    split: Split,
    n: u32,
    base_seed: Option<u64>,
) -> Result<Vec<Episode>, DatasetError> {
    (0..n).map(|i| Ok(generate(task, split, i, split.seed(base_seed, i))?)).collect()
}

/// Writes episodes as JSON Lines.
pub fn write(path: &Path, episodes: &[Episode]) -> Result<(), DatasetError> {
    let file = std::fs::File::create(path)
        .map_err(|error| DatasetError::Create { path: path.to_path_buf(), error })?;
    let failed = |error: std::io::Error| DatasetError::Write { path: path.to_path_buf(), error };
    let mut out = std::io::BufWriter::new(file);
    for ep in episodes {
        serde_json::to_writer(&mut out, ep).map_err(|e| failed(e.into()))?;
        out.write_all(b"\n").map_err(failed)?;
    }
    out.flush().map_err(failed)
}

/// Reads and validates a JSON Lines dataset; blank lines are skipped. An error names the file
/// and the 1-based line.
pub fn read(path: &Path) -> Result<Vec<Episode>, DatasetError> {
    let file = std::fs::File::open(path)
        .map_err(|error| DatasetError::Open { path: path.to_path_buf(), error })?;
    let mut episodes = Vec::new();
    for (i, line) in BufReader::new(file).lines().enumerate() {
        let line = line.map_err(|error| DatasetError::ReadLine {
            path: path.to_path_buf(),
            line: i + 1,
            error,
        })?;
        if line.trim().is_empty() {
            continue;
        }
        let ep = parse_line(&line).map_err(|error| DatasetError::Episode {
            path: path.to_path_buf(),
            line: i + 1,
            error,
        })?;
        episodes.push(ep);
    }
    Ok(episodes)
}

/// Parses and validates one line.
fn parse_line(line: &str) -> Result<Episode, EpisodeError> {
    let ep: Episode = serde_json::from_str(line).map_err(EpisodeError::Json)?;
    ep.scene.validate().map_err(EpisodeError::Scene)?;
    if Task::from_name(&ep.task).is_none() {
        return Err(EpisodeError::Task(Task::unknown(&ep.task)));
    }
    if ep.scene.object(ep.target).is_none() {
        return Err(EpisodeError::Target { id: ep.target });
    }
    if ep.relations_of_parse() != Some(ep.checks.len()) || ep.checks.is_empty() {
        return Err(EpisodeError::Steps { parse: ep.parse.len(), checks: ep.checks.len() });
    }
    for id in ep
        .parse
        .iter()
        .map(|p| p.reference_id)
        .chain(ep.checks.iter().flat_map(|c| c.references.iter().copied()))
    {
        if ep.scene.object(id).is_none() {
            return Err(EpisodeError::Reference { id });
        }
    }
    if !ep.goal.iter().all(|v| v.is_finite()) {
        return Err(EpisodeError::Goal);
    }
    Ok(ep)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("lingo-dataset-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn write_then_read_round_trips_and_is_byte_identical() {
        let dir = tmp("rt");
        let eps = generate_split(Task::Composite, Split::Test, 7, None).unwrap();
        let (a, b) = (dir.join("a.jsonl"), dir.join("b.jsonl"));
        write(&a, &eps).unwrap();
        write(&b, &generate_split(Task::Composite, Split::Test, 7, None).unwrap()).unwrap();
        assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
        assert_eq!(read(&a).unwrap(), eps);
        // A shorter split is a prefix of the longer one: --n changes only the count.
        let short = generate_split(Task::Composite, Split::Test, 3, None).unwrap();
        assert_eq!(&eps[..3], &short[..]);
        // Every task's split reads back, the language family's "between" pairs included.
        for task in Task::ALL.into_iter().chain(Task::LANGUAGE) {
            let eps = generate_split(task, Split::Test, 5, None).unwrap();
            let path = dir.join(format!("{}.jsonl", task.name()));
            write(&path, &eps).unwrap();
            assert_eq!(read(&path).unwrap(), eps, "{}", task.name());
        }
    }

    #[test]
    fn malformed_lines_name_the_file_and_line() {
        let dir = tmp("bad");
        let good = serde_json::to_string(
            &generate_split(Task::ParagonSimple, Split::Test, 1, None).unwrap()[0],
        )
        .unwrap();
        let cases = [
            ("{not json", "invalid episode JSON"),
            (
                &good.replacen("\"task\":\"paragon-simple\"", "\"task\":\"paragon\"", 1) as &str,
                "unknown task 'paragon'",
            ),
            (
                &good.replacen("\"target\":", "\"target\":99,\"x\":", 1),
                "target 99 is not an object",
            ),
            (
                &good.replacen("\"size\":[0.04,0.04]", "\"size\":[0.0,0.04]", 1),
                "must be finite and positive",
            ),
        ];
        for (k, (bad, want)) in cases.iter().enumerate() {
            let p = dir.join(format!("bad{k}.jsonl"));
            std::fs::write(&p, format!("{good}\n\n{bad}\n")).unwrap();
            let err = read(&p).unwrap_err();
            // The message already holds the cause's, so no source repeats it under `{:#}`.
            assert!(std::error::Error::source(&err).is_none(), "{err:?}");
            let e = err.to_string();
            assert!(e.starts_with(&format!("{}:3: ", p.display())), "{e}");
            assert!(e.contains(want), "{e}");
        }
        let missing = read(&dir.join("missing.jsonl")).unwrap_err();
        assert!(std::error::Error::source(&missing).is_none(), "{missing:?}");
        assert!(missing.to_string().contains("cannot open"), "{missing}");
    }
}
