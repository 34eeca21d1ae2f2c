//! The node's parameters, ROS style: a parameters file in ROS 2's YAML layout
//! (`NODE_NAME:` or `/**:`, then `ros__parameters:`), then `-p name:=value` after `--ros-args`
//! (the value read as YAML, as ROS reads it), each later source over the earlier, over the
//! defaults (docs/guides/ros2.md, "Parameters"). Unknown names are refused, not ignored.

use std::collections::BTreeMap;
use std::path::PathBuf;

use lingo_core::{Aabb, Point};
use lingo_runtime::pipeline::{DEFAULT_MIN_SIMILARITY, PlacementOptions, Resolution};
use serde::Deserialize;

use crate::scene::SceneRules;

/// Why the parameters are unusable (exit status 2).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ParamError {
    /// The file cannot be read.
    #[error("cannot read the parameters file {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The file or a value is not the YAML expected.
    #[error("{what}: {message}")]
    Yaml {
        /// Which file or `-p` argument.
        what: String,
        /// serde_yaml's message.
        message: String,
    },
    /// A value is out of its range, or two exclusive ones are set.
    #[error("parameter {name}: {message}")]
    Invalid {
        /// The parameter.
        name: &'static str,
        /// Why.
        message: String,
    },
}

/// The parameters as given; every one optional.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// The estimator file.
    pub model: Option<PathBuf>,
    /// The table: `[x_min, y_min, x_max, y_max]`, scene frame metres.
    pub workspace: Option<[f32; 4]>,
    /// Grid cells `[nx, ny]` (exclusive with `cell_size`).
    pub grid: Option<[u16; 2]>,
    /// Largest cell side, metres.
    pub cell_size: Option<f32>,
    /// Ranked candidates per goal, 0 to 8.
    pub top_k: Option<usize>,
    /// Least label similarity for a phrase to name an object.
    pub min_similarity: Option<f32>,
    /// Least detection score for a detection to be an object.
    pub min_score: Option<f64>,
    /// Class ids to labels, each `"ID=LABEL"`.
    pub class_labels: Option<Vec<String>>,
    /// The goal pose's z, metres.
    pub goal_z: Option<f64>,
    /// `reliable` or `best_effort`: the scene subscriptions' reliability.
    pub scene_reliability: Option<String>,
    /// Requests the node queues before the oldest is dropped.
    pub request_depth: Option<usize>,
    /// Threads for the goal search, 0 for one per core.
    pub search_threads: Option<usize>,
}

impl Params {
    /// `other`'s values over these.
    pub fn merge(&mut self, other: Params) {
        macro_rules! over {
            ($($f:ident),*) => { $( if other.$f.is_some() { self.$f = other.$f; } )* };
        }
        over!(
            model,
            workspace,
            grid,
            cell_size,
            top_k,
            min_similarity,
            min_score,
            class_labels,
            goal_z,
            scene_reliability,
            request_depth,
            search_threads
        );
    }

    /// The `ros__parameters` of a parameters file's text for `node` (its own section over the
    /// `/**` one).
    pub fn from_yaml(text: &str, node: &str, what: &str) -> Result<Params, ParamError> {
        let yaml = |m: String| ParamError::Yaml { what: what.to_string(), message: m };
        let doc: BTreeMap<String, BTreeMap<String, serde_yaml::Value>> =
            serde_yaml::from_str(text).map_err(|e| yaml(e.to_string()))?;
        let mut out = Params::default();
        let bare = node.trim_start_matches('/');
        for key in ["/**", bare, &format!("/{bare}")] {
            let Some(section) = doc.get(key) else { continue };
            for k in section.keys() {
                if k != "ros__parameters" {
                    return Err(yaml(format!(
                        "{key}: unknown key {k:?}, expected ros__parameters"
                    )));
                }
            }
            if let Some(v) = section.get("ros__parameters") {
                out.merge(serde_yaml::from_value(v.clone()).map_err(|e| yaml(e.to_string()))?);
            }
        }
        Ok(out)
    }

    /// One `name:=value` of `-p`.
    pub fn from_assignment(arg: &str) -> Result<Params, ParamError> {
        let yaml = |m: String| ParamError::Yaml { what: format!("-p {arg}"), message: m };
        let (name, value) =
            arg.split_once(":=").ok_or_else(|| yaml("expected NAME:=VALUE".into()))?;
        let value: serde_yaml::Value =
            serde_yaml::from_str(value).map_err(|e| yaml(e.to_string()))?;
        let mut map = serde_yaml::Mapping::new();
        map.insert(serde_yaml::Value::String(name.to_string()), value);
        serde_yaml::from_value(serde_yaml::Value::Mapping(map)).map_err(|e| yaml(e.to_string()))
    }
}

/// How the scene subscriptions receive.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reliability {
    /// Reliable (matches reliable publishers, ROS's default).
    Reliable,
    /// Best effort (matches every publisher, sensor-data QoS included).
    BestEffort,
}

/// The resolved settings of the node.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// The estimator file.
    pub model: PathBuf,
    /// How scenes are read.
    pub scene: SceneRules,
    /// How goals are searched.
    pub placement: PlacementOptions,
    /// The goal pose's z.
    pub goal_z: f64,
    /// The scene subscriptions' reliability.
    pub scene_reliability: Reliability,
    /// The request subscription's depth.
    pub request_depth: usize,
}

fn invalid(name: &'static str, message: impl Into<String>) -> ParamError {
    ParamError::Invalid { name, message: message.into() }
}

impl Settings {
    /// The settings from `p` over the defaults; `default_model` when `p` names none.
    pub fn resolve(p: &Params, default_model: PathBuf) -> Result<Settings, ParamError> {
        let workspace = match p.workspace {
            None => lingo_core::default_workspace(),
            Some([a, b, c, d]) => Aabb::new(Point::new(a, b), Point::new(c, d))
                .map_err(|e| invalid("workspace", e.to_string()))?,
        };
        let grid = match (p.grid, p.cell_size) {
            (Some(_), Some(_)) => return Err(invalid("grid", "set grid or cell_size, not both")),
            (Some([x, y]), None) => Resolution::Cells(x, y),
            (None, Some(c)) => Resolution::CellSize(c),
            (None, None) => Resolution::default(),
        };
        let defaults = PlacementOptions::default();
        let top_k = p.top_k.unwrap_or(defaults.top_k);
        if top_k > lingo_core::MAX_GOALS {
            return Err(invalid("top_k", format!("{top_k} is over {}", lingo_core::MAX_GOALS)));
        }
        let min_similarity = p.min_similarity.unwrap_or(DEFAULT_MIN_SIMILARITY);
        if !(-1.0..=1.0).contains(&min_similarity) {
            return Err(invalid("min_similarity", format!("{min_similarity} is not in [-1, 1]")));
        }
        let min_score = p.min_score.unwrap_or(0.0);
        if !(0.0..=1.0).contains(&min_score) {
            return Err(invalid("min_score", format!("{min_score} is not in [0, 1]")));
        }
        let mut class_labels = BTreeMap::new();
        for entry in p.class_labels.iter().flatten() {
            let (id, label) = entry
                .split_once('=')
                .ok_or_else(|| invalid("class_labels", format!("{entry:?} is not ID=LABEL")))?;
            if class_labels.insert(id.to_string(), label.to_string()).is_some() {
                return Err(invalid("class_labels", format!("class id {id:?} is named twice")));
            }
        }
        let scene_reliability = match p.scene_reliability.as_deref() {
            None | Some("reliable") => Reliability::Reliable,
            Some("best_effort") => Reliability::BestEffort,
            Some(o) => {
                return Err(invalid(
                    "scene_reliability",
                    format!("{o:?}: reliable or best_effort"),
                ));
            }
        };
        let request_depth = p.request_depth.unwrap_or(100);
        if !(1..=10_000).contains(&request_depth) {
            return Err(invalid("request_depth", format!("{request_depth} is not 1 to 10000")));
        }
        let goal_z = p.goal_z.unwrap_or(0.0);
        if !goal_z.is_finite() {
            return Err(invalid("goal_z", "not finite"));
        }
        let search_threads = p.search_threads.unwrap_or(defaults.threads);
        if search_threads > 64 {
            return Err(invalid("search_threads", format!("{search_threads} is over 64")));
        }
        Ok(Settings {
            model: p.model.clone().unwrap_or(default_model),
            scene: SceneRules {
                workspace,
                max_objects: lingo_core::MAX_OBJECTS,
                min_score,
                class_labels,
            },
            placement: PlacementOptions {
                grid,
                top_k,
                min_similarity,
                threads: search_threads,
                ..defaults
            },
            goal_z,
            scene_reliability,
            request_depth,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_then_assignments_over_defaults_and_unknown_names_refused() {
        let text = "/**:\n  ros__parameters:\n    top_k: 2\n    grid: [64, 32]\n\
                    lingo_ros2:\n  ros__parameters:\n    top_k: 5\n    class_labels: ['17=red cube']\n";
        let mut p = Params::from_yaml(text, "lingo_ros2", "f.yaml").unwrap();
        assert_eq!((p.top_k, p.grid), (Some(5), Some([64, 32])));
        p.merge(Params::from_assignment("top_k:=1").unwrap());
        let s = Settings::resolve(&p, "m.onnx".into()).unwrap();
        assert_eq!(s.placement.top_k, 1);
        assert_eq!(s.placement.grid, Resolution::Cells(64, 32));
        assert_eq!(s.scene.class_labels["17"], "red cube");
        assert!(Params::from_assignment("colour:=red").is_err());
        assert!(Params::from_yaml("x:\n  y: 1\n", "x", "f").is_err());
        let both = Params { grid: Some([1, 1]), cell_size: Some(0.1), ..Params::default() };
        assert!(Settings::resolve(&both, "m".into()).is_err());
        let k = Params { top_k: Some(9), ..Params::default() };
        assert!(Settings::resolve(&k, "m".into()).is_err());
    }
}
