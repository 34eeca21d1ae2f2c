"""The onnxruntime side of scripts/bench-ipc.sh, and the table.

Runs one estimator step with onnxruntime (one thread, all graph optimisations) on the model
file and the inputs `bench_ipc prepare DIR` wrote, checks that it computes what tract computed
(log_w within 1e-4), then prints the step comparison, the end-to-end figures of both workloads (DIR/e2e.json,
DIR/e2e-shipped.json, and DIR/baseline-*.json for a baseline daemon) and the daemon's memory as
one Markdown table set.
"""

import json
import sys
import time
from pathlib import Path

import numpy as np
import onnxruntime as ort

WARMUP = 50
RUNS = 1000


def load(base, name, dtype, shape):
    return np.fromfile(base.with_suffix("." + name), dtype=dtype).reshape(shape)


def main():
    d = Path(sys.argv[1])
    tract = json.loads((d / "tract.json").read_text())
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    opts.inter_op_num_threads = 1
    opts.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
    opts.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
    sess = ort.InferenceSession(str(d / "model.onnx"), opts, providers=["CPUExecutionProvider"])
    din, ds = tract["d_in"], tract["d_state"]
    print(f"onnxruntime {ort.__version__}, numpy {np.__version__}; model D_in {din}, D_S {ds}; "
          f"{RUNS} steps after {WARMUP} warm-up, one thread each")
    print()
    print("| N | E | tract p50 (us) | onnxruntime p50 (us) | tract p99 (us) | onnxruntime p99 (us) | onnxruntime / tract (p50) |")
    print("|---|---|---|---|---|---|---|")
    for row in tract["steps"]:
        n, e = row["n"], row["e"]
        base = d / f"n{n}"
        feeds = {
            "node_xy": load(base, "node_xy", np.float32, (n, 2)),
            "node_feat": load(base, "node_feat", np.float32, (n, din)),
            "ref_emb": load(base, "ref_emb", np.float32, (din,)),
            "pred_emb": load(base, "pred_emb", np.float32, (din,)),
            "state_in": load(base, "state_in", np.float32, (ds,)),
            "edge_index": load(base, "edge_index", np.int64, (2, e)),
            "edge_pred": load(base, "edge_pred", np.int64, (e,)),
        }
        want = load(base, "log_w", np.float32, (n,))
        got = sess.run(["log_w"], feeds)[0]
        diff = float(np.max(np.abs(got - want)))
        if not diff <= 1e-4:
            sys.exit(f"onnxruntime and tract disagree at N = {n}: max |log_w diff| = {diff}")
        times = []
        for i in range(WARMUP + RUNS):
            t0 = time.perf_counter()
            sess.run(None, feeds)
            if i >= WARMUP:
                times.append((time.perf_counter() - t0) * 1e6)
        times.sort()
        p50, p99 = times[len(times) // 2], times[round((len(times) - 1) * 0.99)]
        print(f"| {n} | {e} | {row['p50_us']:.1f} | {p50:.1f} | {row['p99_us']:.1f} | {p99:.1f} | {p50 / row['p50_us']:.2f} |")
    print()
    for workload, title in [("e2e", "the `init` model (random weights: broad mixtures, the goal search's worst case), "
                                     "random features and embeddings, embedded mode"),
                            ("e2e-shipped", "the shipped model (models/lingo-default.onnx), examples/scene.json's labels and "
                                            "three text relations, text mode (the daemon embeds, through its cache)")]:
        path = d / f"{workload}.json"
        if not path.exists():
            continue
        base_path = d / f"baseline-{workload}.json"
        base = json.loads(base_path.read_text()) if base_path.exists() else None
        print_e2e(title, json.loads(path.read_text()), base)


def print_e2e(title, e2e, base):
    print(f"End to end over iceoryx2 (scene published -> goal received), {title}; N = {e2e['n']}, M = {e2e['m']}, "
          f"grid {e2e['grid']}, {e2e['runs']} requests, one client:")
    print()
    print("| daemon | latency p50 (us) | latency p99 (us) | daemon compute p50 (us) | throughput (requests/s) | daemon VmRSS start / end (kB) | daemon VmHWM (kB) |")
    print("|---|---|---|---|---|---|---|")
    rows = ([("baseline", base)] if base else []) + [("this build", e2e)]
    for name, r in rows:
        print(f"| {name} | {r['p50_us']:.1f} | {r['p99_us']:.1f} | {r['compute_p50_us']:.1f} | {r['throughput_per_s']:.1f} "
              f"| {r['rss_start_kb']} / {r['rss_end_kb']} | {r['hwm_kb']} |")
    if base:
        print(f"| baseline / this build | {base['p50_us'] / e2e['p50_us']:.2f}x | {base['p99_us'] / e2e['p99_us']:.2f}x "
              f"| {base['compute_p50_us'] / e2e['compute_p50_us']:.2f}x | {e2e['throughput_per_s'] / base['throughput_per_s']:.2f}x | | |")
    print()
    print("The same with top_k 0, 1000 requests each: with the entropy, and without it (REQUEST_NO_ENTROPY: the goal alone):")
    print()
    print("| daemon | request | latency p50 (us) | latency p99 (us) | daemon compute p50 (us) |")
    print("|---|---|---|---|---|")
    for name, r in rows:
        print(f"| {name} | top_k 0 | {r['top0_p50_us']:.1f} | {r['top0_p99_us']:.1f} | {r['top0_compute_p50_us']:.1f} |")
        if "goal_only_p50_us" in r:
            print(f"| {name} | top_k 0, no entropy | {r['goal_only_p50_us']:.1f} | {r['goal_only_p99_us']:.1f} "
                  f"| {r['goal_only_compute_p50_us']:.1f} |")
        else:
            print(f"| {name} | top_k 0, no entropy | (no such request in that build) | | |")
    if base:
        print(f"| baseline / this build | top_k 0 | {base['top0_p50_us'] / e2e['top0_p50_us']:.2f}x | {base['top0_p99_us'] / e2e['top0_p99_us']:.2f}x "
              f"| {base['top0_compute_p50_us'] / e2e['top0_compute_p50_us']:.2f}x |")
    print()
    print(f"Transport (latency minus the daemon's compute, p50): {e2e['p50_us'] - e2e['compute_p50_us']:.1f} us.")
    print("The same grounding in this build, in one process, median of 20 (what the daemon's compute time is made of):")
    print()
    print("| 3 estimator steps (us) | goal search: goal + top-3 + entropy (us) |")
    print("|---|---|")
    print(f"| {e2e['steps_us']:.1f} | {e2e['argmax_us']:.1f} |")
    print()


if __name__ == "__main__":
    main()
