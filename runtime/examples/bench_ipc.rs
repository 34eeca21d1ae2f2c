//! Bench command behind scripts/bench-ipc.sh: the estimator step through tract (the other side,
//! onnxruntime, is scripts/bench_ort.py on the same file and the same inputs), and the daemon
//! end to end (scene published -> goal received) over iceoryx2.
//!
//! `bench_ipc prepare DIR`: writes DIR/model.onnx (the model `lingo-export init --encoder-dim
//! 384 --dh 64 --seed 42` writes), the step inputs for N = 7 and N = 32 as raw little-endian
//! files, and DIR/tract.json with the tract step times.
//! `bench_ipc e2e DIR DAEMON [NAME]`: starts `DAEMON serve --model DIR/model.onnx`, plays
//! perception and client at N = 7, M = 3, and writes DIR/NAME.json (default `e2e`: latency
//! percentiles, throughput, RSS); scripts/bench-ipc.sh runs it for a baseline daemon too.
//! The `init` model's weights are random, so its mixtures are broad: the goal search's
//! worst case, and the same file for every revision.
//! `bench_ipc e2e-shipped DIR DAEMON [NAME]`: the same on what a user runs, the shipped model
//! (models/lingo-default.onnx, or $LINGO_MODEL) in text mode: the 7 labelled objects of
//! examples/scene.json, "the cyan bowl" moved, and three text relations the daemon embeds
//! (its embedding cache warm after the first request, as in a running system). Writes
//! DIR/NAME.json (default `e2e-shipped`).

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode, Stdio};
use std::time::{Duration, Instant};

use lingo_core::{Aabb, Point, Vector, build_edges};
use lingo_core::{Grid, default_workspace};
use lingo_export::onnx::{self, ModelInfo};
use lingo_export::{
    DEFAULT_PREDICATES, Draws, EdgeTable, EstimatorConfig, Frame, Network, SplitMix64,
};
use lingo_runtime::ipc::{
    Endpoint, GroundClient, GroundReply, IceoryxLogLevel, IpcError, REQUEST_NO_ENTROPY,
    ScenePublisher, now_ns, set_iceoryx2_log_level,
};
use lingo_runtime::{
    EncoderSpec, Estimator, GroundOptions, Moved, ObjectInput, ObjectRef, Pipeline,
    PlacementOptions, RelationInput, SceneInput, Session, StepEmbeddings,
};
use lingo_suite::scene_file::SceneFile;

type Error = Box<dyn std::error::Error>;

const ENCODER: &str = "minilm-l3-v2";
const DIM: usize = 384;
const STEP_WARMUP: usize = 50;
const STEP_RUNS: usize = 1000;
const E2E_WARMUP: usize = 50;
const E2E_RUNS: usize = 1000;
const THROUGHPUT_FOR: Duration = Duration::from_secs(3);

fn model_bytes() -> Result<Vec<u8>, Error> {
    let seed = 42;
    let table = EdgeTable::placeholder(&DEFAULT_PREDICATES, DIM, seed ^ 0x5eed);
    let net = Network::seeded(EstimatorConfig::new(DIM, 64), table, seed)?;
    let info = ModelInfo {
        encoder_id: ENCODER.into(),
        frame: Frame::REFERENCE,
        training_data_digest: None,
        provenance: "bench_ipc".into(),
    };
    Ok(onnx::model_bytes(&net, &info)?)
}

/// N boxes on an 8 x 4 lattice over the table (neighbours are "near"), as bench_step.
fn boxes(n: usize) -> Vec<Aabb> {
    (0..n)
        .map(|i| {
            let (col, row) = ((i % 8) as f32, (i / 8) as f32);
            let c = Point::new(0.06 + 0.125 * col, 0.06 + 0.125 * row);
            Aabb::from_center_size(c, Vector::new(0.04, 0.04)).expect("box")
        })
        .collect()
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() as f64 - 1.0) * p).round() as usize]
}

fn write_f32(path: &Path, v: &[f32]) -> Result<(), Error> {
    Ok(std::fs::write(path, v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>())?)
}

fn write_i64(path: &Path, v: &[i64]) -> Result<(), Error> {
    Ok(std::fs::write(path, v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>())?)
}

fn prepare(dir: &Path) -> Result<(), Error> {
    std::fs::create_dir_all(dir)?;
    let bytes = model_bytes()?;
    std::fs::write(dir.join("model.onnx"), &bytes)?;
    let est = Estimator::from_bytes(&bytes, EncoderSpec { id: ENCODER, dim: DIM })?;
    let meta = est.metadata().clone();
    let mut rng = SplitMix64::new(3);
    let mut v = |len: usize| -> Vec<f32> { (0..len).map(|_| rng.normal() as f32).collect() };
    let mut rows = Vec::new();
    for n in [7usize, 32] {
        let b = boxes(n);
        let xy: Vec<[f32; 2]> =
            b.iter().map(|x| meta.to_model([x.center().x, x.center().y])).collect();
        let edges: Vec<(usize, usize, usize)> = build_edges(&b)?
            .iter()
            .map(|e| {
                (
                    usize::from(e.src),
                    usize::from(e.dst),
                    meta.predicate_id(e.predicate.name()).expect("pred"),
                )
            })
            .collect();
        let (feat, r, p, state) = (v(n * DIM), v(DIM), v(DIM), vec![0.0f32; meta.d_state]);
        let graph = est.graph_inputs(&xy, &feat, &edges)?;
        let mut times = Vec::with_capacity(STEP_RUNS);
        let mut out = None;
        for i in 0..STEP_WARMUP + STEP_RUNS {
            let start = Instant::now();
            let o = est.run_step(&graph, &r, &p, &state, 0)?;
            if i >= STEP_WARMUP {
                times.push(start.elapsed().as_secs_f64() * 1e6);
            }
            out = Some(o);
        }
        times.sort_by(f64::total_cmp);
        let base = dir.join(format!("n{n}"));
        write_f32(&base.with_extension("node_xy"), &xy.concat())?;
        write_f32(&base.with_extension("node_feat"), &feat)?;
        write_f32(&base.with_extension("ref_emb"), &r)?;
        write_f32(&base.with_extension("pred_emb"), &p)?;
        write_f32(&base.with_extension("state_in"), &state)?;
        let mut index: Vec<i64> = edges.iter().map(|e| e.0 as i64).collect();
        index.extend(edges.iter().map(|e| e.1 as i64));
        write_i64(&base.with_extension("edge_index"), &index)?;
        write_i64(
            &base.with_extension("edge_pred"),
            &edges.iter().map(|e| e.2 as i64).collect::<Vec<_>>(),
        )?;
        // tract's log_w, so the Python side can check it ran the same computation.
        write_f32(&base.with_extension("log_w"), &out.expect("ran").log_w)?;
        rows.push(format!(
            "{{\"n\": {n}, \"e\": {}, \"p50_us\": {:.2}, \"p99_us\": {:.2}, \"mean_us\": {:.2}}}",
            edges.len(),
            percentile(&times, 0.5),
            percentile(&times, 0.99),
            times.iter().sum::<f64>() / times.len() as f64
        ));
    }
    let json = format!(
        "{{\"d_in\": {DIM}, \"d_state\": {}, \"steps\": [{}]}}",
        meta.d_state,
        rows.join(", ")
    );
    std::fs::write(dir.join("tract.json"), json)?;
    Ok(())
}

fn rss(pid: u32) -> Result<(u64, u64), Error> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status"))?;
    let kb = |key: &str| -> u64 {
        s.lines()
            .find(|l| l.starts_with(key))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|v| v.parse().ok())
            .unwrap_or(0)
    };
    Ok((kb("VmRSS:"), kb("VmHWM:")))
}

/// What the daemon is asked to ground.
#[derive(Clone, Copy, PartialEq)]
enum Workload {
    /// The `init` model (DIR/model.onnx), random features and embeddings, embedded mode.
    Init,
    /// The shipped model, examples/scene.json's labels and text relations, text mode.
    Shipped,
}

/// The shipped workload's scene file, read with the scene-file parser.
fn scene_file() -> Result<SceneFile, Error> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/scene.json");
    Ok(SceneFile::parse(&std::fs::read_to_string(&path)?)?)
}

/// The moved object's label and the three relations: "put the cyan bowl above the chocolate,
/// left of the silver spoon and below the green mug".
const MOVED: &str = "cyan bowl";
const RELATIONS: [(&str, lingo_core::Predicate); 3] = [
    ("chocolate", lingo_core::Predicate::Above),
    ("silver spoon", lingo_core::Predicate::Left),
    ("green mug", lingo_core::Predicate::Below),
];

fn e2e(dir: &Path, daemon_bin: &Path, name: &str, workload: Workload) -> Result<(), Error> {
    set_iceoryx2_log_level(IceoryxLogLevel::Error);
    let prefix = format!("lingo-bench-{}", std::process::id());
    let log_path = dir.join(format!("{name}.daemon.log"));
    let log = std::fs::File::create(&log_path)?;
    let model = match workload {
        Workload::Init => dir.join("model.onnx"),
        Workload::Shipped => lingo_runtime::pipeline::default_model_path(),
    };
    let mut daemon = Command::new(daemon_bin)
        .args(["serve", "--model"])
        .arg(&model)
        .args(["--prefix", &prefix, "--staleness-ms", "3600000"])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(log)
        .spawn()?;
    let result = drive(&prefix, &mut daemon, &log_path, dir, name, workload, &model);
    let _ = daemon.kill();
    let _ = daemon.wait();
    result
}

/// Plays perception and client against the daemon `pid` at `prefix` and writes
/// DIR/NAME.json.
fn drive(
    prefix: &str,
    daemon: &mut std::process::Child,
    log: &Path,
    dir: &Path,
    name: &str,
    workload: Workload,
    model: &Path,
) -> Result<(), Error> {
    let ep = Endpoint::new(prefix, "bench-ipc")?;
    let publisher = ScenePublisher::new(&ep)?;
    let client = GroundClient::new(&ep)?;
    let data = Data::new()?;
    let mut d = Driver { publisher, client, workload, data: &data, scene_seq: 0 };
    d.warm_up(daemon, log)?;
    let pid = daemon.id();
    let (rss_start, _) = rss(pid)?;
    // Where the daemon's time goes: the same grounding in this process, split by phase.
    let [steps_us, argmax_us, ranking_us] = phase_times(workload, model, &data)?;
    let mut seq = 1u64;
    let (latency, compute) = d.measure(3, 0, &mut seq)?;
    // The same with top_k 0: the goal and the entropy.
    let (goal_latency, goal_compute) = d.measure(0, 0, &mut seq)?;
    // top_k 0 without the entropy (REQUEST_NO_ENTROPY): the goal alone, no mass pass.
    let (only_latency, only_compute) = d.measure(0, REQUEST_NO_ENTROPY, &mut seq)?;
    let (per_s, done) = d.throughput(&mut seq)?;
    let (rss_end, hwm) = rss(pid)?;
    let json = format!(
        "{{\"n\": 7, \"m\": 3, \"grid\": \"640x320\", \"runs\": {E2E_RUNS}, \"p50_us\": {:.1}, \"p99_us\": {:.1}, \
         \"compute_p50_us\": {:.1}, \"throughput_per_s\": {per_s:.1}, \"throughput_requests\": {done}, \
         \"rss_start_kb\": {rss_start}, \"rss_end_kb\": {rss_end}, \"hwm_kb\": {hwm}, \
         \"steps_us\": {:.1}, \"argmax_us\": {:.1}, \"ranking_us\": {:.1}, \
         \"top0_p50_us\": {:.1}, \"top0_p99_us\": {:.1}, \"top0_compute_p50_us\": {:.1}, \
         \"goal_only_p50_us\": {:.1}, \"goal_only_p99_us\": {:.1}, \"goal_only_compute_p50_us\": {:.1}, \
         \"model\": \"{}\"}}",
        percentile(&latency, 0.5),
        percentile(&latency, 0.99),
        percentile(&compute, 0.5),
        percentile(&steps_us, 0.5),
        percentile(&argmax_us, 0.5),
        percentile(&ranking_us, 0.5),
        percentile(&goal_latency, 0.5),
        percentile(&goal_latency, 0.99),
        percentile(&goal_compute, 0.5),
        percentile(&only_latency, 0.5),
        percentile(&only_latency, 0.99),
        percentile(&only_compute, 0.5),
        match workload {
            Workload::Init => "init",
            Workload::Shipped => "shipped",
        }
    );
    std::fs::write(dir.join(format!("{name}.json")), json)?;
    Ok(())
}

/// The last lines of a daemon's log, or a note that it is empty.
fn log_tail(log: &Path) -> String {
    let text = std::fs::read_to_string(log).unwrap_or_default();
    let lines: Vec<&str> = text.lines().collect();
    if lines.is_empty() {
        return "  (empty)".into();
    }
    lines[lines.len().saturating_sub(10)..]
        .iter()
        .map(|l| format!("  {l}"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// What the requests are made of: the `init` workload's boxes, features and embeddings
/// (seeded), the shipped workload's scene file and moved object.
struct Data {
    boxes: Vec<Aabb>,
    features: Vec<Vec<f32>>,
    relations: Vec<(Vec<f32>, Vec<f32>)>,
    file: SceneFile,
    moved_id: u32,
}

impl Data {
    fn new() -> Result<Self, Error> {
        let mut rng = SplitMix64::new(5);
        let mut v = |len: usize| -> Vec<f32> { (0..len).map(|_| rng.normal() as f32).collect() };
        let features: Vec<Vec<f32>> = (0..7).map(|_| v(DIM)).collect();
        let relations: Vec<(Vec<f32>, Vec<f32>)> = (0..3).map(|_| (v(DIM), v(DIM))).collect();
        let file = scene_file()?;
        let moved_id = file
            .objects
            .iter()
            .find(|o| o.label == MOVED)
            .map(|o| o.id)
            .ok_or("examples/scene.json has no cyan bowl")?;
        Ok(Data { boxes: boxes(7), features, relations, file, moved_id })
    }
}

/// Perception and the client of one bench run.
struct Driver<'a> {
    publisher: ScenePublisher,
    client: GroundClient,
    workload: Workload,
    data: &'a Data,
    /// The last scene published.
    scene_seq: u64,
}

impl Driver<'_> {
    /// Publishes the workload's scene as scene `seq`.
    fn publish(&self, seq: u64) -> Result<(), IpcError> {
        let d = self.data;
        self.publisher.publish(|s| match self.workload {
            Workload::Init => {
                s.begin(seq, now_ns(), ([0.0, 0.0], [1.0, 0.5]), ENCODER, DIM)?;
                for (i, (bx, f)) in d.boxes.iter().zip(&d.features).enumerate() {
                    let (c, z) = (bx.center(), bx.size());
                    s.push_object(i as u32, [c.x, c.y], [z.x, z.y], f)?;
                }
                Ok(())
            }
            Workload::Shipped => {
                s.begin(seq, now_ns(), (d.file.workspace.min, d.file.workspace.max), "", 0)?;
                for o in &d.file.objects {
                    s.push_labelled(o.id, o.center, o.size, &o.label, None)?;
                }
                Ok(())
            }
        })
    }

    /// Sends request `seq` of the workload's relations, for a scene of at least `min_scene`.
    fn ask(
        &self,
        seq: u64,
        min_scene: u64,
        top_k: u32,
        options: u32,
    ) -> Result<GroundReply, IpcError> {
        let d = self.data;
        self.client.request(
            |r| {
                match self.workload {
                    Workload::Init => {
                        r.begin(seq, ENCODER, DIM)?;
                        for (re, pe) in &d.relations {
                            r.push_relation("object", lingo_core::Predicate::Left, re, pe)?;
                        }
                    }
                    Workload::Shipped => {
                        r.begin(seq, "", 0)?;
                        r.set_source_id(d.moved_id);
                        for (reference, predicate) in RELATIONS {
                            r.push_text_relation(reference, predicate)?;
                        }
                    }
                }
                r.min_scene_sequence = min_scene;
                r.top_k = top_k;
                r.options = options;
                Ok(())
            },
            Duration::from_secs(30),
        )
    }

    /// The daemon may still be loading the model: the first request waits for it.
    /// Waits for the daemon's first good reply. When the daemon exits first (its model or
    /// encoder files missing, say), or never answers, the error is the daemon's own: the last
    /// lines of its log, rather than a timeout.
    fn warm_up(&mut self, daemon: &mut std::process::Child, log: &Path) -> Result<(), Error> {
        let start = Instant::now();
        loop {
            if let Some(status) = daemon.try_wait()? {
                return Err(format!(
                    "the daemon exited ({status}) before it answered; its log ({}):\n{}",
                    log.display(),
                    log_tail(log)
                )
                .into());
            }
            self.scene_seq += 1;
            self.publish(self.scene_seq)?;
            match self.ask(0, self.scene_seq, 3, 0) {
                Ok(r) if r.is_ok() => return Ok(()),
                Ok(r) => {
                    return Err(
                        format!("the daemon refused the warm-up: {}", r.message.display()).into()
                    );
                }
                Err(_) if start.elapsed() < Duration::from_secs(60) => continue,
                Err(e) => {
                    return Err(format!(
                        "{e}; the daemon's log ({}):\n{}",
                        log.display(),
                        log_tail(log)
                    )
                    .into());
                }
            }
        }
    }

    /// Latency and the daemon's compute time over E2E_RUNS requests after a warm-up, each with
    /// a fresh scene, sorted.
    fn measure(
        &mut self,
        top_k: u32,
        options: u32,
        seq: &mut u64,
    ) -> Result<(Vec<f64>, Vec<f64>), Error> {
        let mut latency = Vec::with_capacity(E2E_RUNS);
        let mut compute = Vec::with_capacity(E2E_RUNS);
        for i in 0..E2E_WARMUP + E2E_RUNS {
            self.scene_seq += 1;
            *seq += 1;
            let t0 = Instant::now();
            self.publish(self.scene_seq)?;
            let reply = self.ask(*seq, self.scene_seq, top_k, options)?;
            let dt = t0.elapsed();
            if !reply.is_ok()
                || reply.scene_sequence != self.scene_seq
                || reply.request_sequence != *seq
            {
                return Err(format!("bad reply at {i} (top_k {top_k}): {:?}", reply.message).into());
            }
            if i >= E2E_WARMUP {
                latency.push(dt.as_secs_f64() * 1e6);
                compute.push(f64::from(reply.compute_us));
            }
        }
        latency.sort_by(f64::total_cmp);
        compute.sort_by(f64::total_cmp);
        Ok((latency, compute))
    }

    /// Requests (top 3, any scene) one after another for THROUGHPUT_FOR: the rate and count.
    fn throughput(&self, seq: &mut u64) -> Result<(f64, u64), Error> {
        let start = Instant::now();
        let mut done = 0u64;
        while start.elapsed() < THROUGHPUT_FOR {
            *seq += 1;
            let reply = self.ask(*seq, 0, 3, 0)?;
            if !reply.is_ok() || reply.request_sequence != *seq {
                return Err("bad reply in the throughput run".into());
            }
            done += 1;
        }
        Ok((done as f64 / start.elapsed().as_secs_f64(), done))
    }
}

/// The estimator steps', goal search's and ranking's times (us, sorted) of 20 groundings in
/// this process, the daemon's own way for `workload`.
fn phase_times(workload: Workload, model: &Path, data: &Data) -> Result<[Vec<f64>; 3], Error> {
    let (mut steps_us, mut argmax_us, mut ranking_us) = (Vec::new(), Vec::new(), Vec::new());
    match workload {
        Workload::Init => {
            let est = Estimator::load(model, EncoderSpec { id: ENCODER, dim: DIM })?;
            let grid = Grid::new(default_workspace(), 640, 320)?;
            for _ in 0..20 {
                let mut session = Session::from_boxes(&est, &data.boxes, &data.features.concat())?;
                for (re, pe) in &data.relations {
                    session.step(StepEmbeddings { ref_emb: re, pred_emb: pe })?;
                }
                let g = session.ground(&GroundOptions::new(grid))?;
                steps_us.push(g.step_times.iter().map(|t| t.as_secs_f64() * 1e6).sum::<f64>());
                argmax_us.push(g.argmax_time.as_secs_f64() * 1e6);
                ranking_us.push(g.ranking_time.as_secs_f64() * 1e6);
            }
        }
        Workload::Shipped => {
            // The daemon's own path: the pipeline with the service's default options.
            let pipeline = Pipeline::load(model)?;
            let file = &data.file;
            let objects: Vec<ObjectInput<'_>> = file
                .objects
                .iter()
                .map(|o| ObjectInput {
                    id: o.id,
                    center: o.center,
                    size: o.size,
                    label: Some(&o.label),
                    feature: None,
                    score: None,
                })
                .collect();
            let scene = SceneInput { workspace: file.workspace_box()?, objects: &objects };
            let moved =
                Moved { object: Some(ObjectRef::Id(data.moved_id)), footprint: None, pick: None };
            let rels: Vec<RelationInput<'_>> =
                RELATIONS.iter().map(|&(r, p)| RelationInput::text(p, r)).collect();
            let options = PlacementOptions::default();
            for _ in 0..20 {
                let placed = pipeline.ground(&scene, &moved, &rels, &options)?;
                steps_us
                    .push(placed.steps.iter().map(|s| s.elapsed.as_secs_f64() * 1e6).sum::<f64>());
                argmax_us.push(placed.grounding.argmax_time.as_secs_f64() * 1e6);
                ranking_us.push(placed.grounding.ranking_time.as_secs_f64() * 1e6);
            }
        }
    }
    for v in [&mut steps_us, &mut argmax_us, &mut ranking_us] {
        v.sort_by(f64::total_cmp);
    }
    Ok([steps_us, argmax_us, ranking_us])
}

/// Exit status 0, 2 for bad arguments, 1 when the bench fails; one `error: ...` line on stderr.
fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.as_slice() {
        [cmd, dir] if cmd == "prepare" => prepare(&PathBuf::from(dir)),
        [cmd, dir, daemon] if cmd == "e2e" => {
            e2e(&PathBuf::from(dir), &PathBuf::from(daemon), "e2e", Workload::Init)
        }
        [cmd, dir, daemon] if cmd == "e2e-shipped" => {
            e2e(&PathBuf::from(dir), &PathBuf::from(daemon), "e2e-shipped", Workload::Shipped)
        }
        [cmd, dir, daemon, name]
            if (cmd == "e2e" || cmd == "e2e-shipped")
                && !name.is_empty()
                && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-') =>
        {
            let workload = if cmd == "e2e" { Workload::Init } else { Workload::Shipped };
            e2e(&PathBuf::from(dir), &PathBuf::from(daemon), name, workload)
        }
        _ => {
            eprintln!(
                "error: usage: bench_ipc prepare DIR | bench_ipc e2e|e2e-shipped DIR DAEMON [NAME (letters, digits, -)]"
            );
            return ExitCode::from(2);
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
