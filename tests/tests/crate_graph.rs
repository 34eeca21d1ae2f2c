//! The crate graph of ARCHITECTURE.md, checked on `cargo metadata`.
//!
//! 1. Layers as folders: a crate's layer is the top-level folder it lives in, core (0) <-
//!    runtime (1) <- host-tools (2) <- export (3) <- tests (4), and every normal or build
//!    dependency between workspace crates points to the same layer or one below. A
//!    dev-dependency may point up only where [`DEV_UP`] says why (a crate's tests making their
//!    fixtures with a crate above it; nothing that ships).
//! 2. Within the layers, the edges that must never exist, directly or through other workspace
//!    crates ([`FORBIDDEN`]). Normal and build dependencies count, optional ones included
//!    whatever the features.

use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::process::Command;

use serde_json::Value;

/// Workspace crate -> the workspace crates it depends on (normal or build), with the kind.
type Graph = BTreeMap<String, Vec<(String, &'static str)>>;

/// (crate, crates it must not reach, why).
const FORBIDDEN: &[(&str, &[&str], &str)] = &[
    ("lingo-export", &["lingo-host-tools"], "host-tools is never depended on by export or runtime"),
    (
        "lingo-runtime",
        &["lingo-host-tools"],
        "host-tools is never depended on by export or runtime",
    ),
    (
        "lingo-runtime",
        &["lingo-suite", "lingo-export"],
        "the runtime needs neither the benchmark suite nor training",
    ),
    (
        "lingo-runtime",
        &["lingo-bridge"],
        "the daemon and the IPC clients never compile zenoh: the bridge is a crate of its own",
    ),
    (
        "lingo-host-tools",
        &["lingo-bridge"],
        "the daemon and the IPC clients never compile zenoh: the bridge is a crate of its own",
    ),
    (
        "lingo-bridge",
        &["lingo-host-tools", "lingo-export", "lingo-suite"],
        "the bridge carries layouts: lingo-runtime (ipc feature only; scripts/check-bridge.sh checks that no tract is built)",
    ),
    (
        "lingo-ros2",
        &["lingo-host-tools", "lingo-export", "lingo-suite", "lingo-bridge"],
        "the ROS 2 node is a front end of the runtime's one pipeline: what runs beside the robot, no host tool, training or zenoh",
    ),
    (
        "lingo-runtime",
        &["lingo-ros2"],
        "the daemon and the IPC clients never compile DDS: the ROS 2 node is a crate of its own",
    ),
    (
        "lingo-host-tools",
        &["lingo-ros2"],
        "the daemon and the IPC clients never compile DDS: the ROS 2 node is a crate of its own",
    ),
    (
        "lingo-encoders",
        &["lingo-runtime", "lingo-suite", "lingo-export", "lingo-host-tools", "lingo-wordtools"],
        "the encoders crate is the runtime's layer: it sits below the runtime, the suite, training, the CLI and the word-table tools",
    ),
    (
        "lingo-runtime",
        &["lingo-wordtools"],
        "the runtime serves the committed word files and never compiles the tools that build them",
    ),
    (
        "lingo-wordtools",
        &["lingo-host-tools"],
        "the word-table tools are a library the `lingo` command runs, never the reverse",
    ),
    (
        "lingo-suite",
        &["lingo-runtime", "lingo-export", "lingo-host-tools"],
        "the suite crate sits below runtime, export and the CLI",
    ),
    (
        "lingo-parse",
        &[
            "lingo-runtime",
            "lingo-encoders",
            "lingo-suite",
            "lingo-export",
            "lingo-host-tools",
            "lingo-wordtools",
            "lingo-bridge",
            "lingo-ros2",
        ],
        "the rules parser needs lingo-core alone: a planner or the ROS 2 node parses without tract, iceoryx2 or the host tools",
    ),
];

/// The layers, bottom up: the top-level folder a crate lives in, and its layer.
const LAYERS: [(&str, u8); 5] =
    [("core", 0), ("runtime", 1), ("host-tools", 2), ("export", 3), ("tests", 4)];

/// The dev-dependencies that point up a layer, each with its reason; any other is an error.
const DEV_UP: &[(&str, &str, &str)] = &[
    (
        "lingo-runtime",
        "lingo-export",
        "the runtime's tests write small seeded estimator files and compare tract with candle",
    ),
    ("lingo-runtime", "lingo-suite", "the bench_ipc example reads examples/scene.json"),
    ("lingo-host-tools", "lingo-export", "the `lingo ground` tests write a seeded estimator file"),
    (
        "lingo-parse",
        "lingo-suite",
        "the parser's bench and tests read the suite's generated instructions",
    ),
];

/// One workspace crate as the layer rule sees it.
#[derive(Debug)]
struct Member {
    name: String,
    /// The top-level folder of its manifest (`core`, `runtime`, ...).
    folder: String,
    /// Its workspace dependencies: (name, kind), kind `normal`, `build` or `dev`.
    deps: Vec<(String, String)>,
}

/// The workspace's crates with their folders and workspace dependencies (every kind).
fn members_of(meta: &Value) -> Vec<Member> {
    let root = meta["workspace_root"].as_str().unwrap_or("");
    let members: BTreeSet<&str> = meta["workspace_members"]
        .as_array()
        .expect("workspace_members")
        .iter()
        .filter_map(Value::as_str)
        .collect();
    let packages: Vec<&Value> = meta["packages"]
        .as_array()
        .expect("packages")
        .iter()
        .filter(|p| p["id"].as_str().is_some_and(|id| members.contains(id)))
        .collect();
    let names: BTreeSet<&str> = packages.iter().filter_map(|p| p["name"].as_str()).collect();
    packages
        .iter()
        .map(|p| {
            let manifest = p["manifest_path"].as_str().unwrap_or("");
            let rel = manifest.strip_prefix(root).unwrap_or(manifest).trim_start_matches('/');
            let folder = rel.split('/').next().unwrap_or("").to_string();
            let deps = p["dependencies"]
                .as_array()
                .expect("dependencies")
                .iter()
                .filter_map(|d| {
                    let name = d["name"].as_str()?;
                    let kind = d["kind"].as_str().unwrap_or("normal").to_string();
                    names.contains(name).then(|| (name.to_string(), kind))
                })
                .collect();
            Member { name: p["name"].as_str().expect("name").to_string(), folder, deps }
        })
        .collect()
}

/// Every edge that points up a layer (and every crate outside the layers), one line each.
fn layer_violations(members: &[Member]) -> Vec<String> {
    let layer = |folder: &str| LAYERS.iter().find(|(f, _)| *f == folder).map(|(_, l)| *l);
    let mut found = Vec::new();
    for m in members {
        let Some(own) = layer(&m.folder) else {
            found.push(format!(
                "{} lives in {}/, which is not a layer ({:?})",
                m.name,
                m.folder,
                LAYERS.map(|(f, _)| f)
            ));
            continue;
        };
        for (dep, kind) in &m.deps {
            let Some(d) = members.iter().find(|x| &x.name == dep) else { continue };
            let Some(theirs) = layer(&d.folder) else { continue };
            let allowed = kind == "dev"
                && (dep == &m.name || DEV_UP.iter().any(|(a, b, _)| *a == m.name && b == dep));
            if theirs > own && !allowed {
                found.push(format!(
                    "arrow up: {} ({}/) -> {} ({}/, {kind}): a crate depends only on its own layer \
                     or the ones below (core <- runtime <- host-tools <- export <- tests)",
                    m.name, m.folder, dep, d.folder
                ));
            }
        }
    }
    found
}

/// The workspace's `cargo metadata --no-deps`.
fn workspace_metadata() -> Value {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let out = Command::new(&cargo)
        .args(["metadata", "--format-version", "1", "--no-deps"])
        .current_dir(root)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {cargo} metadata: {e}"));
    assert!(
        out.status.success(),
        "cargo metadata failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("cargo metadata prints JSON")
}

/// The workspace's own dependency edges, from `cargo metadata --no-deps` (the packages'
/// declared dependencies: no resolution, so optional dependencies are there whatever the
/// features, and nothing is downloaded).
fn workspace_graph() -> Graph {
    graph_of(&workspace_metadata())
}

fn graph_of(meta: &Value) -> Graph {
    let members: BTreeSet<&str> = meta["workspace_members"]
        .as_array()
        .expect("workspace_members")
        .iter()
        .filter_map(Value::as_str)
        .collect();
    let packages: Vec<&Value> = meta["packages"]
        .as_array()
        .expect("packages")
        .iter()
        .filter(|p| p["id"].as_str().is_some_and(|id| members.contains(id)))
        .collect();
    let names: BTreeSet<&str> = packages.iter().filter_map(|p| p["name"].as_str()).collect();
    packages
        .iter()
        .map(|p| {
            let deps = p["dependencies"]
                .as_array()
                .expect("dependencies")
                .iter()
                .filter_map(|d| {
                    // `name` is the package's own name even when the dependency is renamed.
                    let name = d["name"].as_str()?;
                    let kind = match d["kind"].as_str() {
                        None => "normal",
                        Some("build") => "build",
                        Some(_) => return None,
                    };
                    names.contains(name).then(|| (name.to_string(), kind))
                })
                .collect();
            (p["name"].as_str().expect("name").to_string(), deps)
        })
        .collect()
}

/// The path from `from` to the first crate of `targets` it reaches, as `a -> b (kind) -> c
/// (kind)`, or `None`.
fn path_to<'a>(graph: &'a Graph, from: &'a str, targets: &[&str]) -> Option<String> {
    let mut parent: BTreeMap<&str, (&str, &str)> = BTreeMap::new();
    let mut queue = VecDeque::from([from]);
    let mut seen = BTreeSet::from([from]);
    while let Some(at) = queue.pop_front() {
        if at != from && targets.contains(&at) {
            let mut hops = vec![];
            let mut cur = at;
            while let Some(&(up, kind)) = parent.get(cur) {
                hops.push(format!("{cur} ({kind})"));
                cur = up;
            }
            hops.push(from.to_string());
            hops.reverse();
            return Some(hops.join(" -> "));
        }
        for (dep, kind) in graph.get(at).into_iter().flatten() {
            let dep = dep.as_str();
            if seen.insert(dep) {
                parent.insert(dep, (at, *kind));
                queue.push_back(dep);
            }
        }
    }
    None
}

/// Every forbidden edge of `graph`, one line each.
fn violations(graph: &Graph) -> Vec<String> {
    let mut found = Vec::new();
    for &(from, targets, why) in FORBIDDEN {
        for &t in targets {
            if let Some(path) = path_to(graph, from, &[t]) {
                found.push(format!("forbidden: {path} ({why})"));
            }
        }
    }
    let others: Vec<&str> =
        graph.keys().map(String::as_str).filter(|&n| n != "lingo-core").collect();
    if let Some(path) = path_to(graph, "lingo-core", &others) {
        found.push(format!("forbidden: {path} (lingo-core depends on no other workspace crate)"));
    }
    found
}

#[test]
fn every_arrow_points_down_the_layers() {
    let members = members_of(&workspace_metadata());
    assert!(members.len() >= 9, "{members:#?}");
    let found = layer_violations(&members);
    assert!(found.is_empty(), "{}", found.join("\n"));
}

#[test]
fn the_layer_rule_finds_an_arrow_up_and_allows_the_listed_dev_dependencies() {
    let m = |name: &str, folder: &str, deps: &[(&str, &str)]| Member {
        name: name.into(),
        folder: folder.into(),
        deps: deps.iter().map(|(d, k)| (d.to_string(), k.to_string())).collect(),
    };
    let members = [
        m("lingo-core", "core", &[]),
        m("lingo-runtime", "runtime", &[("lingo-core", "normal"), ("lingo-export", "dev")]),
        m("lingo-export", "export", &[("lingo-runtime", "normal")]),
        m("lingo-host-tools", "host-tools", &[("lingo-export", "normal")]),
        m("stray", "vendor", &[]),
    ];
    let found = layer_violations(&members);
    assert_eq!(found.len(), 2, "{found:?}");
    assert!(
        found[0].starts_with(
            "arrow up: lingo-host-tools (host-tools/) -> lingo-export (export/, normal)"
        )
    );
    assert!(found[1].starts_with("stray lives in vendor/"));
}

#[test]
fn the_crate_graph_has_no_forbidden_edge() {
    let graph = workspace_graph();
    for name in [
        "lingo-core",
        "lingo-runtime",
        "lingo-export",
        "lingo-host-tools",
        "lingo-encoders",
        "lingo-suite",
        "lingo-wordtools",
        "lingo-bridge",
        "lingo-ros2",
        "lingo-parse",
    ] {
        assert!(
            graph.contains_key(name),
            "{name} is not a workspace member: update this test with the crate graph"
        );
    }
    let found = violations(&graph);
    assert!(found.is_empty(), "{}\ngraph: {graph:#?}", found.join("\n"));
}

#[test]
fn forbidden_edges_are_found_through_other_crates_and_dev_dependencies_are_not() {
    let meta = |runtime_deps: Value| {
        let pkg = |name: &str, deps: Value| serde_json::json!({"id": format!("path+file:///w#{name}@0.1.0"), "name": name, "dependencies": deps});
        let dep = |name: &str, kind: Value| serde_json::json!({"name": name, "kind": kind});
        serde_json::json!({
            "workspace_members": ["path+file:///w#lingo-core@0.1.0", "path+file:///w#lingo-runtime@0.1.0",
                                  "path+file:///w#lingo-encoders@0.1.0", "path+file:///w#lingo-host-tools@0.1.0"],
            "packages": [
                pkg("lingo-core", serde_json::json!([dep("libm", Value::Null)])),
                pkg("lingo-runtime", runtime_deps),
                pkg("lingo-encoders", serde_json::json!([dep("lingo-core", Value::Null), dep("lingo-host-tools", "build".into())])),
                pkg("lingo-host-tools", serde_json::json!([])),
            ]
        })
    };
    let dep = |name: &str, kind: Value| serde_json::json!({"name": name, "kind": kind});
    let ok = graph_of(&meta(serde_json::json!([
        dep("lingo-core", Value::Null),
        dep("lingo-host-tools", "dev".into())
    ])));
    let found = violations(&ok);
    // Only the encoders' build dependency is wrong here; the runtime's dev-dependency is allowed.
    assert_eq!(found.len(), 1, "{found:?}");
    assert!(
        found[0].starts_with("forbidden: lingo-encoders -> lingo-host-tools (build)"),
        "{found:?}"
    );
    let bad = graph_of(&meta(serde_json::json!([dep("lingo-encoders", Value::Null)])));
    let found = violations(&bad);
    assert!(
        found.iter().any(|l| l.starts_with(
            "forbidden: lingo-runtime -> lingo-encoders (normal) -> lingo-host-tools (build)"
        )),
        "{found:?}"
    );
}
