//! `lingo-soak`: the long IPC soak of issue 14 (scripts/soak-1m.sh runs it; not in CI, which
//! keeps the 10,000-request soak of tests/tests/ipc/soak.rs). One client sends `--requests`
//! grounding requests with sequence numbers to a real `lingo-runtime serve`, while a real
//! `lingo perceive` process publishes the scene; perception is restarted every
//! `--perception-every` requests and the daemon once, at `--daemon-restart-at`. Every reply must
//! carry its own sequence number, come once and give the first reply's goal; the daemon's
//! resident memory is read after the warm-up, before its restart, after it and at the end.
//! Exit status 0 only when nothing was lost, duplicated or wrong and memory stayed flat.

use std::collections::HashSet;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use clap::Parser;
use lingo_host_tools::encoders::{TextEncoder, load_by_id};
use lingo_host_tools::ipc::embed::{
    DEFAULT_ENCODER, EmbeddedRelation, embed_relations, fill_request,
};
use lingo_host_tools::parse::RulesParser;
use lingo_runtime::ipc::{Endpoint, ErrorCode, GroundClient, IpcError};

#[derive(Parser, Debug)]
#[command(
    name = "lingo-soak",
    about = "The long IPC soak: lost, duplicated and wrong replies, and daemon memory"
)]
struct Args {
    /// The daemon binary (release: target/release/lingo-runtime).
    #[arg(long)]
    daemon: PathBuf,
    /// The `lingo` binary, for `lingo perceive`.
    #[arg(long)]
    lingo: PathBuf,
    /// The estimator file.
    #[arg(long)]
    model: PathBuf,
    /// The scene file perception publishes.
    #[arg(long)]
    scene: PathBuf,
    /// The instruction every request carries.
    #[arg(long, default_value = "put the red apple left of the green mug")]
    instruction: String,
    /// Requests to send.
    #[arg(long, default_value_t = 1_000_000)]
    requests: u64,
    /// Restart perception every this many requests.
    #[arg(long, default_value_t = 100_000)]
    perception_every: u64,
    /// Restart the daemon once, after this many requests (0: half of --requests).
    #[arg(long, default_value_t = 0)]
    daemon_restart_at: u64,
    /// The daemon's grid, NXxNY.
    #[arg(long, default_value = "64x32")]
    grid: String,
    /// Requests before the first memory reading.
    #[arg(long, default_value_t = 2_000)]
    warmup: u64,
    /// Allowed VmRSS growth of one daemon process between its readings, kB.
    #[arg(long, default_value_t = 2_048)]
    rss_growth_kb: u64,
    /// Per-request timeout, seconds.
    #[arg(long, default_value_t = 10.0)]
    timeout_s: f64,
}

fn rss_kb(pid: u32) -> anyhow::Result<u64> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status"))
        .with_context(|| format!("/proc/{pid}/status"))?;
    let line = s.lines().find(|l| l.starts_with("VmRSS:")).context("no VmRSS line")?;
    line.split_whitespace().nth(1).and_then(|v| v.parse().ok()).context("VmRSS is not a number")
}

/// A child process that is killed when dropped (an early error leaves no daemon behind).
struct Proc(Child);

impl Drop for Proc {
    fn drop(&mut self) {
        if let Ok(None) = self.0.try_wait() {
            let _ = self.0.kill();
            let _ = self.0.wait();
        }
    }
}

fn stop(proc: &mut Proc) -> anyhow::Result<()> {
    let child = &mut proc.0;
    let pid = child.id().to_string();
    Command::new("kill").args(["-TERM", &pid]).status().context("kill")?;
    let start = Instant::now();
    while child.try_wait()?.is_none() {
        if start.elapsed() > Duration::from_secs(15) {
            child.kill()?;
            bail!("process {pid} did not stop within 15 s of SIGTERM");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    Ok(())
}

/// One soak: its arguments, its iceoryx2 prefix, and what every request carries.
struct Soak {
    args: Args,
    prefix: String,
    enc: Box<dyn TextEncoder>,
    rels: Vec<EmbeddedRelation>,
}

/// What the soak counted: replies lost, duplicated or wrong, the daemons' VmRSS readings, the
/// restarts (perception, daemon) and the seconds the requests took.
#[derive(Default)]
struct Tally {
    lost: u64,
    duplicated: u64,
    wrong: u64,
    rss: Vec<(&'static str, u64)>,
    restarts: (u32, u32),
    elapsed: f64,
}

impl Soak {
    fn daemon(&self) -> anyhow::Result<Proc> {
        let model = self.args.model.display().to_string();
        Command::new(&self.args.daemon)
            .args(["serve", "--model", &model, "--prefix", &self.prefix, "--grid", &self.args.grid])
            .args(["--staleness-ms", "86400000", "--log-level", "warn"])
            .stdout(Stdio::null())
            .spawn()
            .map(Proc)
            .context("start the daemon")
    }

    fn perception(&self) -> anyhow::Result<Proc> {
        let scene = self.args.scene.display().to_string();
        Command::new(&self.args.lingo)
            .args(["perceive", "--prefix", &self.prefix, "--scene", &scene, "--rate", "20"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .map(Proc)
            .context("start lingo perceive")
    }

    /// Waits until the daemon answers request `seq` with a goal (it has a scene).
    fn ready(&self, client: &GroundClient, seq: u64) -> anyhow::Result<()> {
        let start = Instant::now();
        loop {
            match client.request(
                |r| fill_request(&self.rels, self.enc.as_ref(), seq, 0, r),
                Duration::from_millis(500),
            ) {
                Ok(r) if r.is_ok() => return Ok(()),
                Ok(r) if r.code() == Some(ErrorCode::NoScene) => {}
                Ok(r) => bail!("warm-up request: {:?}", r.message),
                Err(IpcError::Timeout { .. }) => {}
                Err(e) => return Err(e.into()),
            }
            if start.elapsed() > Duration::from_secs(60) {
                bail!("the daemon did not serve a goal within 60 s");
            }
        }
    }

    /// Starts the daemon and perception, sends every request (restarting perception and the
    /// daemon on schedule, reading the daemon's memory), and stops both.
    fn run(&self, ep: &Endpoint) -> anyhow::Result<Tally> {
        let a = &self.args;
        let restart_at =
            if a.daemon_restart_at == 0 { a.requests / 2 } else { a.daemon_restart_at };
        let timeout = Duration::from_secs_f64(a.timeout_s);
        let mut daemon = self.daemon()?;
        let mut perception = self.perception()?;
        let client = &GroundClient::new(ep)?;
        // Warm-up requests use sequence numbers above the soak's, so they never collide.
        let mut probe = u64::MAX / 2;
        self.ready(client, probe)?;
        let mut t = Tally::default();
        let mut seen = HashSet::with_capacity(a.requests as usize);
        let mut goal = None;
        let start = Instant::now();
        for seq in 1..=a.requests {
            if seq > 1 && (seq - 1) % a.perception_every == 0 {
                stop(&mut perception)?;
                perception = self.perception()?;
                t.restarts.0 += 1;
            }
            if seq == restart_at + 1 {
                t.rss.push(("daemon 1, before its restart", rss_kb(daemon.0.id())?));
                stop(&mut daemon)?;
                daemon = self.daemon()?;
                probe += 1;
                self.ready(client, probe)?;
                t.restarts.1 += 1;
            }
            match client
                .request(|r| fill_request(&self.rels, self.enc.as_ref(), seq, 0, r), timeout)
            {
                Ok(r) => {
                    if r.request_sequence != seq
                        || !r.is_ok()
                        || *goal.get_or_insert(r.goal) != r.goal
                    {
                        t.wrong += 1;
                        eprintln!(
                            "request {seq}: reply for {} ({:?}) goal {:?}",
                            r.request_sequence, r.message, r.goal
                        );
                    }
                    if !seen.insert(r.request_sequence) {
                        t.duplicated += 1;
                    }
                }
                Err(IpcError::Timeout { .. }) => t.lost += 1,
                Err(e) => return Err(e).with_context(|| format!("request {seq}")),
            }
            if seq == a.warmup {
                t.rss.push(("daemon 1, after the warm-up", rss_kb(daemon.0.id())?));
            }
            if seq == restart_at + a.warmup {
                t.rss.push(("daemon 2, after its warm-up", rss_kb(daemon.0.id())?));
            }
            if seq % 50_000 == 0 {
                eprintln!(
                    "{seq} requests, {:.0} s, lost {} duplicated {} wrong {}",
                    start.elapsed().as_secs_f64(),
                    t.lost,
                    t.duplicated,
                    t.wrong
                );
            }
        }
        t.rss.push(("daemon 2, at the end", rss_kb(daemon.0.id())?));
        t.elapsed = start.elapsed().as_secs_f64();
        stop(&mut perception)?;
        stop(&mut daemon)?;
        Ok(t)
    }
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    lingo_runtime::ipc::set_iceoryx2_log_level(lingo_runtime::ipc::IceoryxLogLevel::Error);
    let prefix = format!("soak{}", std::process::id());
    let ep = Endpoint::new(&prefix, "lingo-soak").context("endpoint")?;
    let enc = load_by_id(DEFAULT_ENCODER)?;
    let parse = RulesParser.parse(&args.instruction)?;
    let rels = embed_relations(&parse, enc.as_ref())?;
    let soak = Soak { args, prefix, enc, rels };
    let tally = soak.run(&ep)?;
    report(&soak.args, &tally)
}

/// The two tables on stdout; an error when a reply was lost, duplicated or wrong, or a
/// daemon's memory grew past the limit.
fn report(a: &Args, t: &Tally) -> anyhow::Result<()> {
    let Tally { lost, duplicated, wrong, ref rss, restarts, elapsed } = *t;
    println!(
        "| requests | time | rate | perception restarts | daemon restarts | lost | duplicated | wrong |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    println!(
        "| {} | {elapsed:.0} s | {:.0}/s | {} | {} | {lost} | {duplicated} | {wrong} |",
        a.requests,
        a.requests as f64 / elapsed,
        restarts.0,
        restarts.1
    );
    println!("\n| daemon VmRSS | kB |\n|---|---|");
    for (when, kb) in rss {
        println!("| {when} | {kb} |");
    }
    let growth = |from: usize, to: usize| {
        rss.get(to).zip(rss.get(from)).map(|(b, a)| b.1.saturating_sub(a.1))
    };
    let grew = [growth(0, 1), growth(2, 3)].into_iter().flatten().max().unwrap_or(0);
    if lost + duplicated + wrong > 0 {
        bail!("soak FAILED: lost {lost}, duplicated {duplicated}, wrong {wrong}");
    }
    if grew > a.rss_growth_kb {
        bail!("soak FAILED: a daemon's VmRSS grew by {grew} kB (limit {} kB)", a.rss_growth_kb);
    }
    println!(
        "\nsoak passed: every reply once, its own, the same goal; VmRSS growth at most {grew} kB per daemon"
    );
    Ok(())
}
