//! The IPC clients (docs/contracts/ipc.md, "Clients"): `lingo perceive` publishes a scene file as scene
//! graphs, `lingo send` parses, embeds and requests a goal, `lingo watch` prints the goals the
//! daemon publishes. They use lingo-runtime's message types and ports only.

pub mod embed;

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use anyhow::{Context, bail};
use lingo_core::status::Class;
use lingo_runtime::ipc::{
    DEFAULT_PREFIX, Endpoint, ErrorCode, GoalSubscriber, GroundClient, GroundReply, IpcError,
    REPLY_CONTAINED, REPLY_NO_ENTROPY, REPLY_SOURCE, REQUEST_NO_ENTROPY, ScenePublisher, now_ns,
};

use crate::encoders::load_by_id;
use crate::ground::failure;
use crate::parse::ROBOT_SOURCE;
use crate::parse::RulesParser;
use crate::scene_file::SceneFile;
use embed::{
    DEFAULT_ENCODER, embed_relations, embed_scene, fill_request, fill_text_request, text_scene,
};

/// The IPC client subcommands of `lingo`.
#[derive(clap::Subcommand, Debug)]
pub enum IpcCommand {
    /// Publish a scene file as scene graphs (a stand-in for a perception process).
    Perceive(PerceiveArgs),
    /// Parse and embed an instruction, ask the daemon for its goal and print it.
    Send(SendArgs),
    /// Print the goals the daemon publishes, one line each.
    Watch(WatchArgs),
}

/// `lingo perceive --scene FILE [--once | --rate HZ]`.
#[derive(clap::Args, Debug)]
pub struct PerceiveArgs {
    /// The scene file (docs/contracts/scene-file.md).
    #[arg(long)]
    pub scene: PathBuf,
    /// Publish one scene, then exit.
    #[arg(long, conflicts_with = "rate")]
    pub once: bool,
    /// Publish this many scenes per second, each with a fresh timestamp, until SIGINT or
    /// SIGTERM (default 10).
    #[arg(long)]
    pub rate: Option<f64>,
    /// The encoder for labels without a `feature`; must be the model's.
    #[arg(long, default_value = DEFAULT_ENCODER)]
    pub encoder: String,
    /// Text mode: send the labels and let the daemon embed them with its model's encoder
    /// (objects with a file `feature` still send it, with `--encoder`'s id).
    #[arg(long)]
    pub text: bool,
    /// Service-name prefix.
    #[arg(long, default_value = DEFAULT_PREFIX)]
    pub prefix: String,
}

/// `lingo send [--json] [--timeout S] "INSTRUCTION"`.
#[derive(clap::Args, Debug)]
pub struct SendArgs {
    /// The instruction, e.g. "put the red cube left of the green ring".
    pub instruction: String,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Seconds to wait for the reply.
    #[arg(long, default_value_t = 5.0)]
    pub timeout: f64,
    /// The encoder for the phrases; must be the model's.
    #[arg(long, default_value = DEFAULT_ENCODER)]
    pub encoder: String,
    /// Service-name prefix.
    #[arg(long, default_value = DEFAULT_PREFIX)]
    pub prefix: String,
    /// Ranked alternatives to ask for (0 to 8).
    #[arg(long, default_value_t = 3)]
    pub top_k: u32,
    /// The moved object's id in the scene (default: the parse's source, sent as a label for
    /// the daemon to match, unless the robot moves itself).
    #[arg(long, conflicts_with = "no_source")]
    pub source_id: Option<u32>,
    /// Name no moved object: the goal is a point (the daemon does not match the source).
    #[arg(long)]
    pub no_source: bool,
    /// Ask for no entropy (`REQUEST_NO_ENTROPY`): with `--top-k 0` the daemon searches the
    /// goal alone, without a pass over the whole grid.
    #[arg(long)]
    pub no_entropy: bool,
    /// Text mode: send the phrases and let the daemon embed them with its model's encoder.
    #[arg(long)]
    pub text: bool,
    /// The request's sequence number (default: derived from the clock).
    #[arg(long)]
    pub sequence: Option<u64>,
}

/// `lingo watch [--json] [--count N]`.
#[derive(clap::Args, Debug)]
pub struct WatchArgs {
    /// Print one JSON object per line instead of text.
    #[arg(long)]
    pub json: bool,
    /// Exit after this many goals.
    #[arg(long)]
    pub count: Option<u64>,
    /// Service-name prefix.
    #[arg(long, default_value = DEFAULT_PREFIX)]
    pub prefix: String,
}

/// Runs one IPC client subcommand: exit 0 on success; on failure one `error: ...` line on
/// stderr and exit status 2 for bad input (flags, files, encoders, a request the daemon refuses
/// as invalid), 1 for a failure of the daemon or the machine (a timeout, iceoryx2 failing, a
/// no-scene, stale-scene or grounding-failed reply): [`ipc_error`], [`refusal`].
pub fn run(cmd: IpcCommand) -> ExitCode {
    lingo_runtime::ipc::set_iceoryx2_log_level(lingo_runtime::ipc::IceoryxLogLevel::Error);
    crate::ground::exit(match cmd {
        IpcCommand::Perceive(a) => perceive(&a),
        IpcCommand::Send(a) => send(&a),
        IpcCommand::Watch(a) => watch(&a),
    })
}

/// An IPC error, classified: a bad prefix or a message that cannot be filled is bad input (2);
/// iceoryx2 failing to set up, send or receive, and a timeout, are failures (1).
pub fn ipc_error(e: IpcError) -> anyhow::Error {
    match e {
        IpcError::BadName { .. } | IpcError::Fill(_) => anyhow::Error::new(e),
        _ => failure(anyhow::Error::new(e)),
    }
}

/// The daemon's refusal of a request, classified by the status table's class of its code
/// (`lingo_core::status`): the request (or the published scene) being invalid is bad input (2);
/// the daemon's state (no scene yet, a stale scene) or its grounding failing is a failure (1),
/// as is a code this client does not know.
pub fn refusal(code: Option<ErrorCode>, message: String) -> anyhow::Error {
    let e = anyhow::anyhow!("{message}");
    match code.map(|c| c.status().class()) {
        Some(Class::BadInput) => e,
        _ => failure(e),
    }
}

fn node_name(what: &str) -> String {
    format!("lingo-{what}-{}", std::process::id())
}

/// `lingo perceive`.
pub fn perceive(a: &PerceiveArgs) -> anyhow::Result<()> {
    let file = SceneFile::read(&a.scene)?;
    let scene = if a.text {
        let encoder = if file.objects.iter().any(|o| o.feature.is_some()) {
            Some(load_by_id(&a.encoder)?)
        } else {
            None
        };
        text_scene(&file, encoder.as_deref())?
    } else {
        embed_scene(&file, load_by_id(&a.encoder)?.as_ref())?
    };
    let rate = a.rate.unwrap_or(10.0);
    if !(rate.is_finite() && rate > 0.0) {
        bail!("--rate {rate} must be a positive number of scenes per second");
    }
    let ep = Endpoint::new(&a.prefix, &node_name("perceive")).map_err(ipc_error)?;
    let publisher = ScenePublisher::new(&ep).map_err(ipc_error)?;
    let mut sequence = 1u64;
    publisher.publish(|s| scene.fill(sequence, now_ns(), s)).map_err(ipc_error)?;
    eprintln!(
        "published scene {sequence} ({} objects, encoder {}) on {}",
        scene.objects.len(),
        if scene.encoder_id.is_empty() { "none: labels only" } else { scene.encoder_id.as_str() },
        ep.names().scene
    );
    if a.once {
        // The daemon copies a scene when it is woken; staying a moment keeps the sample alive
        // for a subscriber that is just busy with a request.
        let _ = ep.node().wait(Duration::from_millis(200));
        return Ok(());
    }
    let period = Duration::from_secs_f64(1.0 / rate);
    // `Node::wait` sleeps for the period and fails on SIGINT or SIGTERM.
    while ep.node().wait(period).is_ok() {
        sequence += 1;
        publisher.publish(|s| scene.fill(sequence, now_ns(), s)).map_err(ipc_error)?;
    }
    eprintln!("stopped after {sequence} scenes");
    Ok(())
}

fn reply_json(reply: &GroundReply, parse: Option<&crate::parse::Parse>) -> serde_json::Value {
    let alternatives: Vec<serde_json::Value> = reply
        .alternatives()
        .iter()
        .map(|a| serde_json::json!({"goal": a.xy, "log_density": a.log_density, "mass_share": a.mass_share}))
        .collect();
    let mut v = serde_json::json!({
        "goal": reply.goal,
        "log_density": reply.log_density,
        "entropy": entropy(reply),
        "cell": reply.cell,
        "alternatives": alternatives,
        "request_sequence": reply.request_sequence,
        "scene_sequence": reply.scene_sequence,
        "steps": reply.step_count,
        "compute_us": reply.compute_us,
        "source_id": (reply.flags & REPLY_SOURCE != 0).then_some(reply.source_id),
        "contained": reply.flags & REPLY_CONTAINED != 0,
        "confidence": lingo_runtime::ipc::reply_confidence(reply.flags),
    });
    if let Some(p) = parse {
        v["parse"] = serde_json::to_value(p).unwrap_or(serde_json::Value::Null);
    }
    v
}

/// The reply's entropy, `None` when the request asked for none.
fn entropy(reply: &GroundReply) -> Option<f32> {
    (reply.flags & REPLY_NO_ENTROPY == 0).then_some(reply.entropy)
}

fn reply_line(reply: &GroundReply) -> String {
    let entropy = entropy(reply).map_or_else(|| "-".to_string(), |h| format!("{h:.3}"));
    let confidence = lingo_runtime::ipc::reply_confidence(reply.flags)
        .map_or_else(String::new, |c| format!(" confidence {c:.3}"));
    format!(
        "goal ({:.4}, {:.4}) log-density {:.3} entropy {entropy}{confidence} request {} scene {}",
        reply.goal[0],
        reply.goal[1],
        reply.log_density,
        reply.request_sequence,
        reply.scene_sequence
    )
}

/// `lingo send`.
pub fn send(a: &SendArgs) -> anyhow::Result<()> {
    if !(a.timeout.is_finite() && a.timeout > 0.0) {
        bail!("--timeout {} must be a positive number of seconds", a.timeout);
    }
    let parse = RulesParser.parse(&a.instruction)?;
    embed::carried(&parse)?;
    let encoder = if a.text { None } else { Some(load_by_id(&a.encoder)?) };
    let relations = match &encoder {
        Some(e) => embed_relations(&parse, e.as_ref())?,
        None => Vec::new(),
    };
    let ep = Endpoint::new(&a.prefix, &node_name("send")).map_err(ipc_error)?;
    let client = GroundClient::new(&ep).map_err(ipc_error)?;
    let sequence = a.sequence.unwrap_or_else(|| now_ns() / 1000);
    let reply = client
        .request(
            |r| {
                match &encoder {
                    Some(e) => fill_request(&relations, e.as_ref(), sequence, a.top_k, r)?,
                    None => fill_text_request(&parse, sequence, a.top_k, r)?,
                }
                if let Some(id) = a.source_id {
                    r.set_source_id(id);
                } else if !a.no_source && parse.source != ROBOT_SOURCE {
                    r.set_source_label(&parse.source)?;
                }
                if a.no_entropy {
                    r.options |= REQUEST_NO_ENTROPY;
                }
                Ok(())
            },
            Duration::from_secs_f64(a.timeout),
        )
        .map_err(|e| match e {
            IpcError::Timeout { .. } => failure(anyhow::anyhow!("{e}")),
            other => ipc_error(other).context("the request failed"),
        })?;
    if !reply.is_ok() {
        let code = reply.code().map_or_else(|| format!("error {}", reply.error), |c| c.to_string());
        // A bridge (docs/guides/bridge.md), not the daemon, answers bridge-failed.
        let who = if reply.code() == Some(ErrorCode::BridgeFailed) {
            "the bridge could not carry the request"
        } else {
            "the daemon refused the request"
        };
        return Err(refusal(reply.code(), format!("{who}: {code}: {}", reply.message.display())));
    }
    if reply.request_sequence != sequence {
        return Err(failure(anyhow::anyhow!(
            "the reply is for request {}, not {sequence}",
            reply.request_sequence
        )));
    }
    if a.json {
        println!("{}", reply_json(&reply, Some(&parse)));
    } else {
        println!("{}", reply_line(&reply));
        for (i, alt) in reply.alternatives().iter().enumerate() {
            println!(
                "  alternative {}: ({:.4}, {:.4}) mass share {:.3}",
                i + 1,
                alt.xy[0],
                alt.xy[1],
                alt.mass_share
            );
        }
    }
    Ok(())
}

/// `lingo watch`.
pub fn watch(a: &WatchArgs) -> anyhow::Result<()> {
    let ep = Endpoint::new(&a.prefix, &node_name("watch")).map_err(ipc_error)?;
    let goals = GoalSubscriber::new(&ep).map_err(ipc_error)?;
    eprintln!("watching {}", ep.names().goal);
    let mut seen = 0u64;
    loop {
        if a.count.is_some_and(|n| seen >= n) {
            return Ok(());
        }
        match goals
            .next(Some(Duration::from_millis(500)))
            .map_err(ipc_error)
            .context("receiving goals")?
        {
            Some(g) => {
                seen += 1;
                if a.json {
                    println!("{}", reply_json(&g, None));
                } else {
                    println!("{}", reply_line(&g));
                }
            }
            // The half-second wake-up only checks for SIGINT or SIGTERM.
            None => {
                if ep.node().wait(Duration::ZERO).is_err() {
                    return Ok(());
                }
            }
        }
    }
}
