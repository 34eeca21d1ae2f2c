//! The ROS 2 node: its topics and their QoS, and the loop that moves messages between them and
//! [`crate::ground::ground`] (docs/guides/ros2.md, "Topics"). Every name is relative, so it
//! lands under the node's namespace. The spinner (discovery and the graph) runs on a thread of
//! its own, so that a long grounding never holds up discovery.

use std::time::Instant;

use async_signal::Signal;
use futures::StreamExt;
use ros2_client::qos::{Durability, History, QosProfile, WhenFull};
use ros2_client::{
    Context, ContextOptions, Name, NodeName, NodeOptions, Publisher, ReadError, Subscription,
};

use crate::ground::{Goal, ground};
use crate::msgs::{Detection3DArray, MarkerArray, PoseStamped, StringMsg, types};
use crate::params::{Reliability, Settings};
use crate::refusal::Refusal;
use crate::reply;
use crate::request;
use crate::scene::Scene;
use lingo_core::status::Status;
use lingo_runtime::pipeline::Pipeline;

/// The topics, relative to the node's namespace.
pub mod topic {
    /// In: the scene as vision_msgs/Detection3DArray.
    pub const SCENE: &str = "scene";
    /// In: the scene as visualization_msgs/MarkerArray (stacks without vision_msgs).
    pub const SCENE_MARKERS: &str = "scene_markers";
    /// In: requests, std_msgs/String with JSON.
    pub const REQUEST: &str = "request";
    /// Out: the goal, geometry_msgs/PoseStamped.
    pub const GOAL: &str = "goal";
    /// Out: the goal and its candidates for rviz, visualization_msgs/MarkerArray.
    pub const GOAL_MARKERS: &str = "goal_markers";
    /// Out: one status per request and scene, std_msgs/String with JSON.
    pub const STATUS: &str = "status";
}

/// Why the node could not start or stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum NodeError {
    /// A node, topic or namespace name is not a ROS name.
    #[error("{what} is not a valid ROS name: {message}")]
    Name {
        /// Which name.
        what: String,
        /// Why.
        message: String,
    },
    /// DDS refused to create an entity.
    #[error("cannot create the {what}: {message}")]
    Dds {
        /// What.
        what: String,
        /// ros2-client's message.
        message: String,
    },
}

/// Where the node lives on the ROS graph.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Identity {
    /// The ROS domain id.
    pub domain_id: u16,
    /// The node's namespace, `/` or `/a/b`.
    pub namespace: String,
    /// The node's name.
    pub name: String,
}

fn dds(what: &str) -> impl Fn(ros2_client::CreateError) -> NodeError + '_ {
    move |e| NodeError::Dds { what: what.to_string(), message: format!("{e:?}") }
}

fn qos(reliable: bool, latched: bool, depth: usize) -> QosProfile {
    let q = QosProfile::publisher_default();
    let q = if reliable {
        q.reliability_reliable(WhenFull::DEFAULT)
    } else {
        q.reliability_best_effort()
    };
    q.durability(if latched { Durability::TransientLocal } else { Durability::Volatile })
        .history(History::KeepLast { depth })
}

/// The publishers.
struct Outputs {
    goal: Publisher<PoseStamped>,
    markers: Publisher<MarkerArray>,
    status: Publisher<StringMsg>,
}

impl Outputs {
    fn status(&self, text: String) {
        if let Err(e) = self.status.publish(StringMsg { data: text }) {
            eprintln!("lingo-ros2: cannot publish a status: {e:?}");
        }
    }
}

/// What the node has answered, printed when it stops.
#[derive(Debug, Default)]
struct Counts {
    scenes: u64,
    refused_scenes: u64,
    goals: u64,
    refused_requests: u64,
}

/// The node's state between messages.
struct State<'a> {
    pipeline: &'a Pipeline,
    counts: Counts,
    settings: &'a Settings,
    latest: Option<Result<Scene, Refusal>>,
    out: Outputs,
}

impl State<'_> {
    fn scene(&mut self, source: &str, scene: Result<Scene, Refusal>) {
        self.counts.scenes += 1;
        match &scene {
            Ok(s) => self.out.status(reply::scene_accepted(s, source)),
            Err(r) => {
                self.counts.refused_scenes += 1;
                self.out.status(reply::refused("scene", None, r))
            }
        }
        self.latest = Some(scene);
    }

    fn detections(&mut self, msg: Result<Detection3DArray, ReadError>) {
        let scene = msg.map_err(undecodable).and_then(|m| self.settings.scene.detections(&m));
        self.scene(topic::SCENE, scene);
    }

    fn markers(&mut self, msg: Result<MarkerArray, ReadError>) {
        let scene = msg.map_err(undecodable).and_then(|m| self.settings.scene.markers(&m));
        self.scene(topic::SCENE_MARKERS, scene);
    }

    fn request(&mut self, msg: Result<StringMsg, ReadError>) {
        let start = Instant::now();
        let parsed = match msg {
            Ok(m) => request::parse(&m.data),
            Err(e) => Err((None, Refusal::request(undecodable(e).reason))),
        };
        let req = match parsed {
            Ok(r) => r,
            Err((id, r)) => {
                self.counts.refused_requests += 1;
                return self.out.status(reply::refused("request", id, &r));
            }
        };
        let ws = self.settings.scene.workspace;
        match ground(self.pipeline, ws, self.latest.as_ref(), &req, &self.settings.placement) {
            Ok(goal) => {
                let Some(Ok(scene)) = &self.latest else { unreachable!("a goal needs a scene") };
                if self.publish_goal(req.id, scene, &goal, start) {
                    self.counts.goals += 1;
                }
            }
            Err(r) => {
                self.counts.refused_requests += 1;
                self.out.status(reply::refused("request", Some(req.id), &r))
            }
        }
    }

    /// Publishes the goal, its markers and its status; false when a publish failed (its
    /// status says so instead).
    fn publish_goal(&self, id: u64, scene: &Scene, goal: &Goal, start: Instant) -> bool {
        let z = self.settings.goal_z;
        let failed = |what: &str, e: String| {
            let r = Refusal::new(Status::Internal, format!("cannot publish the {what}: {e}"));
            self.out.status(reply::refused("request", Some(id), &r));
        };
        if let Err(e) = self.out.goal.publish(reply::goal_pose(scene, goal, z)) {
            failed("goal", format!("{e:?}"));
            return false;
        }
        if let Err(e) = self.out.markers.publish(reply::goal_markers(scene, goal, z)) {
            failed("markers", format!("{e:?}"));
            return false;
        }
        let ms = start.elapsed().as_secs_f64() * 1e3;
        self.out.status(reply::goal_status(id, scene, goal, ms));
        true
    }

    fn stopped(&self) {
        let c = &self.counts;
        eprintln!(
            "lingo-ros2: stopping on a termination signal: {} scenes ({} refused), {} goals, {} requests refused",
            c.scenes, c.refused_scenes, c.goals, c.refused_requests
        );
    }
}

fn undecodable(e: ReadError) -> Refusal {
    Refusal::scene(format!("the message could not be decoded: {e:?}"))
}

/// Runs the node until SIGINT or SIGTERM: creates the topics, then answers every scene and
/// request. Prints `lingo-ros2: ready` on stderr once every topic exists, and a line of counts
/// when it stops.
///
/// Long because it is the node's wiring in one place: the context, the eight entities with
/// their QoS, and the one loop over the three inputs; split, the QoS of each topic would be
/// read apart from the topic.
pub fn run(id: &Identity, settings: &Settings, pipeline: &Pipeline) -> Result<(), NodeError> {
    let name = |what: &str, e: ros2_client::names::NameError| NodeError::Name {
        what: what.to_string(),
        message: e.to_string(),
    };
    let context = Context::with_options(ContextOptions::new().domain_id(id.domain_id))
        .map_err(dds("DDS participant"))?;
    let node_name = NodeName::new(&id.namespace, &id.name).map_err(|e| name("the node name", e))?;
    let mut node = context
        .new_node(node_name, NodeOptions::new().enable_rosout(false))
        .map_err(|e| NodeError::Dds { what: "node".into(), message: format!("{e:?}") })?;
    let spinner = node.spinner().map_err(dds("spinner"))?;
    std::thread::spawn(move || smol::block_on(spinner.spin()));

    let scene_reliable = settings.scene_reliability == Reliability::Reliable;
    let scene_qos = qos(scene_reliable, false, 1);
    let request_qos = qos(true, false, settings.request_depth);
    let latched = qos(true, true, 1);
    let status_qos = qos(true, false, 100);
    let topic = |base: &str, ty, q: &QosProfile| {
        let n = Name::new("", base).map_err(|e| name(base, e))?;
        node.create_topic(&n, ty, q).map_err(dds(base))
    };
    let t_scene = topic(topic::SCENE, types::detection_3d_array(), &scene_qos)?;
    let t_markers = topic(topic::SCENE_MARKERS, types::marker_array(), &scene_qos)?;
    let t_request = topic(topic::REQUEST, types::string(), &request_qos)?;
    let t_goal = topic(topic::GOAL, types::pose_stamped(), &latched)?;
    let t_goal_markers = topic(topic::GOAL_MARKERS, types::marker_array(), &latched)?;
    let t_status = topic(topic::STATUS, types::string(), &status_qos)?;
    let scenes: Subscription<Detection3DArray> =
        node.create_subscription(&t_scene, Some(scene_qos.clone())).map_err(dds(topic::SCENE))?;
    let markers: Subscription<MarkerArray> =
        node.create_subscription(&t_markers, Some(scene_qos)).map_err(dds(topic::SCENE_MARKERS))?;
    let requests: Subscription<StringMsg> =
        node.create_subscription(&t_request, Some(request_qos)).map_err(dds(topic::REQUEST))?;
    let out = Outputs {
        goal: node.create_publisher(&t_goal, Some(latched.clone())).map_err(dds(topic::GOAL))?,
        markers: node
            .create_publisher(&t_goal_markers, Some(latched))
            .map_err(dds(topic::GOAL_MARKERS))?,
        status: node.create_publisher(&t_status, Some(status_qos)).map_err(dds(topic::STATUS))?,
    };
    let mut state = State { pipeline, counts: Counts::default(), settings, latest: None, out };
    let signals = async_signal::Signals::new([Signal::Term, Signal::Int])
        .map_err(|e| NodeError::Dds { what: "signal handler".into(), message: e.to_string() })?;
    eprintln!(
        "lingo-ros2: ready: node {} in domain {}, model {}",
        node.fully_qualified_name(),
        id.domain_id,
        settings.model.display()
    );
    smol::block_on(async {
        let mut scene_stream = std::pin::pin!(scenes.async_stream());
        let mut marker_stream = std::pin::pin!(markers.async_stream());
        let mut request_stream = std::pin::pin!(requests.async_stream());
        let mut signals = signals.fuse();
        loop {
            futures::select! {
                _ = signals.next() => {
                    state.stopped();
                    break;
                },
                m = scene_stream.next() => match m {
                    Some(m) => state.detections(m.map(|(m, _)| m)),
                    None => break,
                },
                m = marker_stream.next() => match m {
                    Some(m) => state.markers(m.map(|(m, _)| m)),
                    None => break,
                },
                m = request_stream.next() => match m {
                    Some(m) => {
                        // A scene that arrived before the request is the latest scene for it.
                        while let Ok(Some((s, _))) = scenes.take() {
                            state.detections(Ok(s));
                        }
                        while let Ok(Some((s, _))) = markers.take() {
                            state.markers(Ok(s));
                        }
                        state.request(m.map(|(m, _)| m));
                    }
                    None => break,
                },
            }
        }
    });
    Ok(())
}
