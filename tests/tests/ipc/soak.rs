//! A bounded soak: 10,000 requests with sequence numbers through one client, none lost, none
//! duplicated, every reply the same goal, and the daemon's resident memory flat. The daemon
//! searches a 32 x 16 grid: the debug build's goal search on the usual 64 x 32 test grid would
//! double the run time, and the soak is about the transport and the daemon's memory (its 3.1 cm
//! cells are still narrower than the scene's 5 cm objects, as the resolution contract asks).

use std::collections::BTreeSet;
use std::time::Duration;

use lingo_host_tools::encoders::load_by_id;
use lingo_host_tools::ipc::embed::{DEFAULT_ENCODER, embed_relations, embed_scene, fill_request};
use lingo_host_tools::parse::RulesParser;
use lingo_host_tools::scene_file::SceneFile;
use lingo_runtime::ipc::{GroundClient, ScenePublisher, now_ns};

use crate::common;

const WARMUP: u64 = 200;
const REQUESTS: u64 = 10_000;
/// Allowed growth of the daemon's VmRSS between the end of the warm-up and the end, kB.
const RSS_GROWTH_KB: u64 = 1024;

#[test]
fn ten_thousand_requests_none_lost_none_duplicated_memory_flat() {
    let prefix = common::prefix("soak");
    let mut daemon = common::daemon_on_grid(&prefix, 3_600_000, (32, 16));
    let ep = common::endpoint(&prefix, "test-soak");
    let client = GroundClient::new(&ep).unwrap();
    let enc = load_by_id(DEFAULT_ENCODER).unwrap();
    let scene = embed_scene(&SceneFile::parse(common::SCENE3).unwrap(), enc.as_ref()).unwrap();
    // The publisher lives as long as the test: a dropped publisher takes its samples with it.
    let publisher = ScenePublisher::new(&ep).unwrap();
    publisher.publish(|s| scene.fill(1, now_ns(), s)).unwrap();
    let parse = RulesParser.parse("put the red cube left of the green ring").unwrap();
    let rels = embed_relations(&parse, enc.as_ref()).unwrap();

    let mut seen = BTreeSet::new();
    let mut goal = None;
    let mut rss_start = 0;
    let start = std::time::Instant::now();
    for seq in 1..=WARMUP + REQUESTS {
        let reply = client
            .request(|r| fill_request(&rels, enc.as_ref(), seq, 1, r), Duration::from_secs(20))
            .unwrap_or_else(|e| panic!("request {seq}: {e}"));
        assert!(reply.is_ok(), "request {seq}: {:?}", reply.message);
        assert_eq!(reply.request_sequence, seq, "a reply for another request");
        assert!(seen.insert(reply.request_sequence), "duplicate reply {seq}");
        assert_eq!(*goal.get_or_insert(reply.goal), reply.goal, "request {seq}");
        if seq == WARMUP {
            rss_start = common::rss_kb(daemon.pid());
        }
    }
    let rss_end = common::rss_kb(daemon.pid());
    assert_eq!(seen.len() as u64, WARMUP + REQUESTS);
    eprintln!(
        "soak: {} requests in {:.1} s; daemon VmRSS {rss_start} kB after {WARMUP}, {rss_end} kB after {REQUESTS} more",
        WARMUP + REQUESTS,
        start.elapsed().as_secs_f64()
    );
    assert!(rss_end <= rss_start + RSS_GROWTH_KB, "VmRSS grew from {rss_start} kB to {rss_end} kB");

    daemon.signal("TERM");
    assert!(daemon.wait_exit(Duration::from_secs(10)).success());
    let total =
        format!("stopping on a termination signal: {} requests (0 errors)", WARMUP + REQUESTS);
    assert!(daemon.log().iter().any(|l| l.contains(&total)), "{:?}", daemon.log().last());
}
