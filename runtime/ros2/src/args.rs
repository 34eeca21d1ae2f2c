//! The command line: lingo's convention (docs/guides/cli.md) for the flags before
//! `--ros-args`, and the part of ROS 2's own argument syntax a launch file passes after it:
//! `-p NAME:=VALUE` (`--param`), `-r __ns:=NS` and `-r __node:=NAME` (`--remap`),
//! `--params-file FILE`, ending at `--` or the end.

use std::ffi::OsString;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use lingo_core::status::Class;
use lingo_runtime::cli;
use lingo_runtime::pipeline::default_model_path;

use crate::node::Identity;
use crate::params::{ParamError, Params, Settings};

/// The node's default name.
pub const DEFAULT_NODE_NAME: &str = "lingo_ros2";

/// lingo-ros2: grounds instructions for ROS 2 nodes (scenes and requests in, goals out).
#[derive(Parser, Debug)]
#[command(name = "lingo-ros2", version, about)]
pub struct Cli {
    /// The estimator file (default: $LINGO_MODEL, else models/lingo-default.onnx).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// The ROS domain id, 0 to 232 (default: $ROS_DOMAIN_ID, else 0).
    #[arg(long)]
    pub domain_id: Option<u16>,
    /// The node's namespace; every topic is relative to it (default: /).
    #[arg(long)]
    pub namespace: Option<String>,
    /// The node's name (default: lingo_ros2).
    #[arg(long)]
    pub node_name: Option<String>,
    /// A parameters file in ROS 2's YAML layout (repeatable; later files win).
    #[arg(long)]
    pub params_file: Vec<PathBuf>,
}

/// What the command line resolves to.
#[derive(Debug)]
pub struct Resolved {
    /// Where the node lives.
    pub identity: Identity,
    /// Its settings.
    pub settings: Settings,
}

/// The arguments after `--ros-args`.
#[derive(Debug, Default, PartialEq)]
struct RosArgs {
    params: Vec<String>,
    files: Vec<PathBuf>,
    namespace: Option<String>,
    node: Option<String>,
}

/// Splits `args` (program name first) at `--ros-args`; the ROS part is read here.
fn split(args: Vec<OsString>) -> Result<(Vec<OsString>, RosArgs), String> {
    let Some(at) = args.iter().position(|a| a == "--ros-args") else {
        return Ok((args, RosArgs::default()));
    };
    let mut ours = args[..at].to_vec();
    let mut ros = RosArgs::default();
    let mut it = args[at + 1..].iter().map(|a| a.to_string_lossy().into_owned());
    while let Some(a) = it.next() {
        let mut value = |flag: &str| it.next().ok_or_else(|| format!("{flag} needs a value"));
        match a.as_str() {
            "--" => break,
            "--ros-args" => {}
            "-p" | "--param" => ros.params.push(value(&a)?),
            "--params-file" => ros.files.push(value(&a)?.into()),
            "-r" | "--remap" => {
                let v = value(&a)?;
                match v.split_once(":=") {
                    Some(("__ns", ns)) => ros.namespace = Some(ns.to_string()),
                    Some(("__node" | "__name", n)) => ros.node = Some(n.to_string()),
                    _ => {
                        return Err(format!("remapping {v:?}: only __ns and __node are supported"));
                    }
                }
            }
            other => return Err(format!("unsupported ROS argument {other:?}")),
        }
    }
    // Whatever follows `--` is the program's again.
    ours.extend(it.map(OsString::from));
    Ok((ours, ros))
}

fn domain_id(flag: Option<u16>) -> Result<u16, String> {
    let id = match flag {
        Some(d) => d,
        None => match std::env::var("ROS_DOMAIN_ID") {
            Ok(s) if !s.trim().is_empty() => {
                s.trim().parse().map_err(|e| format!("ROS_DOMAIN_ID {s:?}: {e}"))?
            }
            _ => 0,
        },
    };
    if id > 232 {
        return Err(format!("domain id {id} is over 232"));
    }
    Ok(id)
}

/// Reads the parameters: the files in order, then the `-p` assignments.
fn params(files: &[PathBuf], assignments: &[String], node: &str) -> Result<Params, ParamError> {
    let mut p = Params::default();
    for f in files {
        let text = std::fs::read_to_string(f)
            .map_err(|source| ParamError::Read { path: f.clone(), source })?;
        p.merge(Params::from_yaml(&text, node, &f.display().to_string())?);
    }
    for a in assignments {
        p.merge(Params::from_assignment(a)?);
    }
    Ok(p)
}

/// The resolved command line for `args`, or the exit status after the convention's output.
pub fn resolve(args: Vec<OsString>) -> Result<Resolved, ExitCode> {
    let usage = |m: String| {
        eprintln!("error: {} (see --help)", cli::one_line(&m));
        ExitCode::from(Class::BadInput.exit_code())
    };
    let (ours, ros) = split(args).map_err(usage)?;
    let c: Cli = cli::parse_from(ours)?;
    let name = ros.node.or(c.node_name).unwrap_or_else(|| DEFAULT_NODE_NAME.to_string());
    let namespace = ros.namespace.or(c.namespace).unwrap_or_else(|| "/".to_string());
    let domain_id = domain_id(c.domain_id).map_err(usage)?;
    let files: Vec<PathBuf> = c.params_file.into_iter().chain(ros.files).collect();
    let bad = |e: ParamError| cli::fail(Class::BadInput, &e);
    let mut p = params(&files, &ros.params, &name).map_err(bad)?;
    if c.model.is_some() {
        p.model = c.model;
    }
    let settings = Settings::resolve(&p, default_model_path()).map_err(bad)?;
    Ok(Resolved { identity: Identity { domain_id, namespace, name }, settings })
}

/// [`resolve`] for the process's arguments.
pub fn from_env() -> Result<Resolved, ExitCode> {
    resolve(std::env::args_os().collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(a: &[&str]) -> Vec<OsString> {
        a.iter().map(OsString::from).collect()
    }

    #[test]
    fn ros_arguments_are_split_off_and_read() {
        let (ours, ros) = split(args(&[
            "lingo-ros2",
            "--model",
            "m.onnx",
            "--ros-args",
            "-r",
            "__ns:=/robot1",
            "-r",
            "__node:=grounder",
            "-p",
            "top_k:=2",
            "--params-file",
            "p.yaml",
        ]))
        .unwrap();
        assert_eq!(ours, args(&["lingo-ros2", "--model", "m.onnx"]));
        assert_eq!(ros.namespace.as_deref(), Some("/robot1"));
        assert_eq!(ros.node.as_deref(), Some("grounder"));
        assert_eq!(ros.params, vec!["top_k:=2".to_string()]);
        assert_eq!(ros.files, vec![PathBuf::from("p.yaml")]);
        assert!(split(args(&["x", "--ros-args", "--enclave", "e"])).is_err());
        assert!(split(args(&["x", "--ros-args", "-r", "chatter:=talk"])).is_err());
        let r = resolve(args(&["x", "--domain-id", "7", "--ros-args", "-p", "top_k:=1"])).unwrap();
        assert_eq!((r.identity.domain_id, r.settings.placement.top_k), (7, 1));
        assert_eq!(resolve(args(&["x", "--domain-id", "300"])).unwrap_err(), ExitCode::from(2));
        assert_eq!(resolve(args(&["x", "--bogus"])).unwrap_err(), ExitCode::from(2));
    }
}
