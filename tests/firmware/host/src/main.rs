//! Writes the firmware's test vectors: seeded, realistic goal requests in lingo-core's wire
//! format and the replies that `lingo_core::wire::serve` computes for them on the host, which
//! the firmware must reproduce bit for bit.
//!
//! `lingo-firmware-host DIR` writes `DIR/requests.bin` (records of u32 little-endian length
//! and request bytes, in order) and `DIR/expected.txt` (one `VEC index reply-hex # what` line a
//! request). run.sh writes them to a scratch folder and fails if they differ from the committed
//! `vectors/`, so the committed vectors never go stale. `lingo-firmware-host --contract DIR`
//! checks the alternatives' mass shares and the entropy of DIR's replies against the dense
//! reference (`lingo_core::testing::goal_search_dense`): within 1e-3 and 1e-2 nats.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use lingo_core::rng::SplitMix64;
use lingo_core::wire::{self, GoalRequest, MAX_REPLY_BYTES, MAX_REQUEST_BYTES};
use lingo_core::{Aabb, Combination, Grid, Mixture, PlacementMask, Point, PolarComponent, Vector};

/// The one draw the cases need beyond lingo-core's [`SplitMix64::uniform`].
trait IntDraw {
    /// Uniform integer in [lo, hi].
    fn int(&mut self, lo: usize, hi: usize) -> usize;
}

impl IntDraw for SplitMix64 {
    fn int(&mut self, lo: usize, hi: usize) -> usize {
        lo + (self.next_u64() % (hi - lo + 1) as u64) as usize
    }
}

/// What kind of placement mask a case has.
#[derive(Clone, Copy)]
enum MaskKind {
    None,
    /// The footprint must stay inside the workspace; no obstacles.
    Inside,
    /// Obstacles (boxes of the scene's objects), inside or not.
    Obstacles,
    /// A footprint larger than the workspace: no cell is allowed (error case).
    BlocksAll,
}

/// How a case's encoded request is broken on purpose (the decoder's error paths).
#[derive(Clone, Copy, PartialEq, Debug)]
enum Damage {
    None,
    /// The version byte is not `WIRE_VERSION`.
    Version,
    /// The last bytes are cut off.
    Truncated,
    /// A byte is appended.
    Trailing,
    /// `top_k` (the byte before the separation and the entropy flag) is above `MAX_GOALS`.
    TooManyGoals,
    /// The last component's spread is negative: a value its type rejects, so that the
    /// decoder's diagnosis (the second, unchecked decoding that names it) runs.
    BadValue,
}

/// One case: grid size, relation steps, components per step and the options.
struct Case {
    name: &'static str,
    nx: u16,
    ny: u16,
    steps: usize,
    components: usize,
    mask: MaskKind,
    top_k: u8,
    entropy: bool,
    /// Every component has weight zero: the density is zero everywhere (error case).
    zero_weights: bool,
    /// A workspace other than the default one.
    workspace: Option<([f32; 2], [f32; 2])>,
    /// How the encoded request is broken, if at all.
    damage: Damage,
}

/// A case on the default workspace: `grid` is (nx, ny), `shape` (steps, components per step).
const fn case(
    name: &'static str,
    grid: (u16, u16),
    shape: (usize, usize),
    mask: MaskKind,
    top_k: u8,
    entropy: bool,
) -> Case {
    let ((nx, ny), (steps, components)) = (grid, shape);
    Case {
        name,
        nx,
        ny,
        steps,
        components,
        mask,
        top_k,
        entropy,
        zero_weights: false,
        workspace: None,
        damage: Damage::None,
    }
}

/// The cases, in order. The first is the single-goal benchmark that the firmware also times
/// (160 x 80, 3 steps of 7 components, no mask): keep it first.
fn cases() -> Vec<Case> {
    use MaskKind::*;
    vec![
        case("bench-160x80-m3-n7", (160, 80), (3, 7), None, 0, false),
        case("tiny-16x8-m1-n1", (16, 8), (1, 1), None, 0, false),
        case("inside-32x16-m1-n2", (32, 16), (1, 2), Inside, 1, true),
        case("obstacles-40x20-m2-n3", (40, 20), (2, 3), Obstacles, 2, true),
        case("topk3-64x32-m2-n5", (64, 32), (2, 5), None, 3, true),
        case("masked-80x40-m3-n4", (80, 40), (3, 4), Obstacles, 0, true),
        case("m4-100x50-n6", (100, 50), (4, 6), None, 2, false),
        case("m5-120x60-n8-masked", (120, 60), (5, 8), Obstacles, 1, true),
        case("full-160x80-m6-n10", (160, 80), (6, 10), Obstacles, 3, true),
        case("n10-48x24-m1", (48, 24), (1, 10), Inside, 3, true),
        case("flat-24x12-m2-n2", (24, 12), (2, 2), None, 2, true),
        case("single-160x80-m1-n1", (160, 80), (1, 1), None, 1, true),
        case("obstacles-128x64-m3-n7", (128, 64), (3, 7), Obstacles, 2, false),
        Case {
            workspace: Some(([0.2, 0.1], [0.8, 0.4])),
            ..case("workspace-30x15-m2-n4", (30, 15), (2, 4), Inside, 2, true)
        },
        case("error-mask-blocks-all", (40, 20), (2, 3), BlocksAll, 2, true),
        Case { zero_weights: true, ..case("error-zero-density", (32, 16), (1, 3), None, 1, true) },
        Case {
            damage: Damage::Version,
            ..case("error-wire-version", (16, 8), (1, 2), None, 0, false)
        },
        Case {
            damage: Damage::Truncated,
            ..case("error-truncated", (16, 8), (2, 2), Obstacles, 1, true)
        },
        Case {
            damage: Damage::Trailing,
            ..case("error-trailing-byte", (16, 8), (1, 2), None, 0, true)
        },
        Case {
            damage: Damage::TooManyGoals,
            ..case("error-top-k-9", (16, 8), (1, 2), None, 3, false)
        },
        Case {
            damage: Damage::BadValue,
            ..case("error-bad-sigma", (160, 80), (3, 7), Obstacles, 3, true)
        },
    ]
}

/// A seeded, realistic request for `c`: objects on the table, each step a mixture over some of
/// them with softmax weights, distances of a few centimetres to a few decimetres.
fn request(c: &Case, id: u32, seed: u64) -> GoalRequest {
    let mut rng = SplitMix64::new(seed);
    let (lo, hi) = c.workspace.unwrap_or(([0.0, 0.0], [1.0, 0.5]));
    let ws =
        Aabb::new(Point::new(lo[0], lo[1]), Point::new(hi[0], hi[1])).expect("valid workspace");
    let objects: Vec<(Point, Vector)> = (0..c.components.max(3))
        .map(|_| {
            let size = Vector::new(rng.uniform(0.03, 0.08), rng.uniform(0.03, 0.08));
            let p = Point::new(
                rng.uniform(lo[0] + 0.05, hi[0] - 0.05),
                rng.uniform(lo[1] + 0.05, hi[1] - 0.05),
            );
            (p, size)
        })
        .collect();
    let flat = c.name.starts_with("flat");
    let mut steps = Vec::new();
    for _ in 0..c.steps {
        let logits: Vec<f32> = (0..c.components).map(|_| rng.uniform(-2.0, 2.0)).collect();
        let m = logits.iter().cloned().fold(f32::NEG_INFINITY, f32::max);
        let lse = m + logits.iter().map(|l| (l - m).exp()).sum::<f32>().ln();
        let comps: Vec<PolarComponent> = logits
            .iter()
            .enumerate()
            .map(|(j, l)| {
                let center = objects[j % objects.len()].0;
                let log_weight = if c.zero_weights { f32::NEG_INFINITY } else { l - lse };
                let (mu_d, sigma_d, kappa) = if flat {
                    (0.0, rng.uniform(2.0, 5.0), 0.0)
                } else {
                    // Mostly moderate concentrations, now and then a very sharp one.
                    let kappa = if rng.int(0, 5) == 0 {
                        rng.uniform(100.0, 2000.0)
                    } else {
                        rng.uniform(0.0, 20.0)
                    };
                    (rng.uniform(0.05, 0.3), rng.uniform(0.01, 0.08), kappa)
                };
                let mu_phi = rng.uniform(-std::f32::consts::PI, std::f32::consts::PI);
                PolarComponent::new(center, log_weight, mu_d, sigma_d, mu_phi, kappa)
                    .expect("valid component")
            })
            .collect();
        steps.push(Mixture::from_components(&comps).expect("within capacity"));
    }
    let combination = Combination::from_steps(&steps).expect("within capacity");
    let footprint = Vector::new(rng.uniform(0.03, 0.07), rng.uniform(0.03, 0.07));
    let mask = match c.mask {
        MaskKind::None => None,
        MaskKind::Inside => Some(PlacementMask::new(footprint, true, &[]).expect("valid mask")),
        MaskKind::Obstacles => {
            let n = rng.int(1, objects.len().min(6));
            let boxes: Vec<Aabb> = objects[..n]
                .iter()
                .map(|(p, s)| Aabb::from_center_size(*p, *s).expect("valid box"))
                .collect();
            let inside = rng.int(0, 1) == 1;
            Some(PlacementMask::new(footprint, inside, &boxes).expect("valid mask"))
        }
        MaskKind::BlocksAll => {
            Some(PlacementMask::new(ws.size() * 2.0, true, &[]).expect("valid mask"))
        }
    };
    GoalRequest {
        request_id: id,
        grid: Grid::new(ws, c.nx, c.ny).expect("valid grid"),
        mask,
        combination,
        top_k: c.top_k,
        min_separation: rng.uniform(0.03, 0.1),
        with_entropy: c.entropy,
    }
}

/// The wire bytes of case `c`'s request, broken as the case says.
fn encode(c: &Case, req: &GoalRequest) -> Vec<u8> {
    let mut buf = vec![0u8; MAX_REQUEST_BYTES];
    let mut bytes = wire::encode_request(req, &mut buf).expect("valid request encodes").to_vec();
    match c.damage {
        Damage::None => {}
        Damage::Version => bytes[0] = wire::WIRE_VERSION + 1,
        Damage::Truncated => bytes.truncate(bytes.len() - 5),
        Damage::Trailing => bytes.push(0),
        Damage::TooManyGoals => {
            // The request ends with top_k (one byte), the separation (f32) and the flag.
            let at = bytes.len() - 6;
            assert_eq!(bytes[at], c.top_k, "top_k sits before the separation and the flag");
            bytes[at] = 9;
        }
        Damage::BadValue => {
            // Before top_k, the separation and the flag (6 bytes) ends the last component:
            // ... sigma_d, mu_phi, kappa (4 bytes each).
            let at = bytes.len() - 6 - 12;
            let last = req
                .combination
                .steps()
                .last()
                .and_then(|m| m.components().last())
                .expect("a component");
            assert_eq!(
                bytes[at..at + 4],
                last.sigma_d().to_le_bytes(),
                "sigma_d sits 18 bytes from the end"
            );
            bytes[at..at + 4].copy_from_slice(&(-1.0f32).to_le_bytes());
        }
    }
    bytes
}

/// The reply bytes that `wire::serve` gives for `request` on the host.
fn serve(request: &[u8]) -> Vec<u8> {
    let mut out = [0u8; MAX_REPLY_BYTES];
    wire::serve(request, &mut out).expect("MAX_REPLY_BYTES holds every reply").to_vec()
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().fold(String::new(), |mut s, b| {
        let _ = write!(s, "{b:02x}");
        s
    })
}

/// The accuracy contract of the goal search's mass pass on a microcontroller (issue 38, item
/// 5): every mass share within this of the dense reference's...
const SHARE_TOLERANCE: f32 = 1e-3;
/// ...and the entropy within this many nats.
const ENTROPY_TOLERANCE: f32 = 1e-2;

/// The largest share and entropy errors of `wire::serve`'s replies against
/// `testing::goal_search_dense` over every request that decodes and asks for alternatives or
/// the entropy, and how many there were.
fn contract_errors(requests: &[Vec<u8>]) -> (f32, f32, usize) {
    let (mut share, mut entropy, mut n) = (0f32, 0f32, 0);
    for bytes in requests {
        let Ok(req) = wire::decode_request(bytes) else { continue };
        if req.top_k == 0 && !req.with_entropy {
            continue;
        }
        let options = lingo_core::SearchOptions {
            top_k: usize::from(req.top_k),
            min_separation: req.min_separation,
            entropy: req.with_entropy,
        };
        let dense = lingo_core::testing::goal_search_dense(
            &req.combination,
            &req.grid,
            req.mask.as_ref(),
            &options,
        );
        let Ok(reply) = wire::decode_reply(&serve(bytes)) else { continue };
        let (Ok(dense), Ok(got)) = (dense, reply.result) else { continue };
        n += 1;
        for (a, b) in got.alternatives.iter().zip(dense.alternatives.iter()) {
            share = share.max((a.mass_share - b.mass_share).abs());
        }
        if let (Some(a), Some(b)) = (got.entropy, dense.entropy) {
            entropy = entropy.max((a - b).abs());
        }
    }
    (share, entropy, n)
}

/// `--contract DIR`: checks the committed requests of DIR against the contract; prints
/// `CONTRACT n max-share-error max-entropy-error` and fails when either is over.
fn contract(dir: &std::path::Path) -> ExitCode {
    let bytes = match std::fs::read(dir.join("requests.bin")) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("error: cannot read {}: {e}", dir.join("requests.bin").display());
            return ExitCode::FAILURE;
        }
    };
    let (mut rest, mut requests) = (&bytes[..], Vec::new());
    while let Some((len, tail)) = rest.split_first_chunk::<4>() {
        let len = (u32::from_le_bytes(*len) as usize).min(tail.len());
        requests.push(tail[..len].to_vec());
        rest = &tail[len..];
    }
    let (share, entropy, n) = contract_errors(&requests);
    println!("CONTRACT {n} {share:e} {entropy:e}");
    if share <= SHARE_TOLERANCE && entropy <= ENTROPY_TOLERANCE {
        ExitCode::SUCCESS
    } else {
        eprintln!(
            "error: over the contract (shares {SHARE_TOLERANCE:e}, entropy {ENTROPY_TOLERANCE:e} nats)"
        );
        ExitCode::FAILURE
    }
}

fn main() -> ExitCode {
    let mut args = std::env::args_os().skip(1);
    let first = args.next();
    if first.as_deref() == Some(std::ffi::OsStr::new("--contract")) {
        return match args.next() {
            Some(dir) => contract(std::path::Path::new(&dir)),
            None => {
                eprintln!("error: usage: lingo-firmware-host --contract DIR");
                ExitCode::from(2)
            }
        };
    }
    let Some(dir) = first.map(PathBuf::from) else {
        eprintln!(
            "error: usage: lingo-firmware-host DIR (writes DIR/requests.bin and DIR/expected.txt)"
        );
        return ExitCode::from(2);
    };
    let mut requests = Vec::new();
    let mut expected = String::from(
        "# VEC index reply-hex # case: written by host/ (lingo-firmware-host); do not edit\n",
    );
    for (i, c) in cases().iter().enumerate() {
        let bytes = encode(c, &request(c, i as u32, 0x11C0_0000 + i as u64));
        requests.extend_from_slice(&(bytes.len() as u32).to_le_bytes());
        requests.extend_from_slice(&bytes);
        let _ = writeln!(expected, "VEC {i} {} # {}", hex(&serve(&bytes)), c.name);
    }
    if let Err(e) = std::fs::create_dir_all(&dir)
        .and_then(|_| std::fs::write(dir.join("requests.bin"), &requests))
        .and_then(|_| std::fs::write(dir.join("expected.txt"), &expected))
    {
        eprintln!("error: cannot write {}: {e}", dir.display());
        return ExitCode::FAILURE;
    }
    ExitCode::SUCCESS
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rng_is_seeded_and_in_range() {
        let (mut a, mut b) = (SplitMix64::new(7), SplitMix64::new(7));
        for _ in 0..1000 {
            let x = a.uniform(-1.0, 2.0);
            assert_eq!(x, b.uniform(-1.0, 2.0));
            assert!((-1.0..2.0).contains(&x));
            assert!((3..=5).contains(&a.int(3, 5)));
            b.int(3, 5);
        }
    }

    #[test]
    fn requests_round_trip_and_the_bench_case_is_first() {
        let all = cases();
        let bench = &all[0];
        assert_eq!((bench.nx, bench.ny, bench.steps, bench.components), (160, 80, 3, 7));
        assert!(matches!(bench.mask, MaskKind::None) && bench.damage == Damage::None);
        for (i, c) in all.iter().enumerate().filter(|(_, c)| c.damage == Damage::None) {
            let req = request(c, i as u32, i as u64);
            assert_eq!(wire::decode_request(&encode(c, &req)).unwrap(), req, "{}", c.name);
            assert_eq!(req.combination.steps().len(), c.steps);
        }
    }

    #[test]
    fn error_cases_reply_with_their_codes() {
        use wire::ErrorCode as E;
        let want = [
            ("error-mask-blocks-all", E::NoFeasibleCell),
            ("error-zero-density", E::ZeroDensity),
            ("error-wire-version", E::VersionMismatch),
            ("error-truncated", E::Truncated),
            ("error-trailing-byte", E::TrailingBytes),
            ("error-top-k-9", E::TooManyGoals),
            ("error-bad-sigma", E::InvalidValue),
        ];
        let all = cases();
        for (name, code) in want {
            let c = all.iter().find(|c| c.name == name).unwrap();
            let reply = wire::decode_reply(&serve(&encode(c, &request(c, 5, 1)))).unwrap();
            assert_eq!(reply.result.map(|_| ()), Err(code), "{name}");
        }
        // Every other case gets an answer.
        for c in all.iter().filter(|c| !c.name.starts_with("error")) {
            let reply = wire::decode_reply(&serve(&encode(c, &request(c, 5, 1)))).unwrap();
            assert!(reply.result.is_ok(), "{}", c.name);
        }
    }
}
