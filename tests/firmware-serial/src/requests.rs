//! The requests the check sends: the committed vectors of tests/firmware (their wire bytes as
//! they are, broken ones included) and seeded requests generated here, each with the reply
//! `wire::serve` gives on this host.

use std::path::Path;

use lingo_core::rng::SplitMix64;
use lingo_core::testing::Realistic;
use lingo_core::wire::{self, GoalRequest, MAX_REQUEST_BYTES};
use lingo_core::{Aabb, Grid, PlacementMask, Point, Vector, default_workspace};

/// The committed requests: `requests.bin` is a sequence of (u32 little-endian length, bytes).
pub(crate) fn vectors(dir: &Path) -> Result<Vec<Vec<u8>>, String> {
    let path = dir.join("requests.bin");
    let bytes = std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut rest = &bytes[..];
    let mut out = Vec::new();
    while let Some((len, tail)) = rest.split_first_chunk::<4>() {
        let len = u32::from_le_bytes(*len) as usize;
        let rec = tail
            .get(..len)
            .ok_or_else(|| format!("{}: a record runs past the end", path.display()))?;
        out.push(rec.to_vec());
        rest = &tail[len..];
    }
    if !rest.is_empty() {
        return Err(format!("{}: {} bytes after the last record", path.display(), rest.len()));
    }
    Ok(out)
}

/// The expected replies of `expected.txt` (`VEC index reply-hex # name`), in order.
pub(crate) fn expected(dir: &Path) -> Result<Vec<Vec<u8>>, String> {
    let path = dir.join("expected.txt");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    text.lines()
        .filter(|l| l.starts_with("VEC "))
        .map(|l| {
            let hex = l.split_whitespace().nth(2).ok_or("a VEC line without a reply")?;
            (0..hex.len())
                .step_by(2)
                .map(|i| u8::from_str_radix(&hex[i..i + 2], 16).map_err(|e| e.to_string()))
                .collect()
        })
        .collect()
}

/// How large the generated requests may be.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Size {
    /// Up to 160 x 80 cells, 4 steps of 8 components, masks and obstacles: the 1,000 requests
    /// checked bit for bit.
    Broad,
    /// Up to 48 x 24 cells and 2 steps of 5: the fault cases.
    Small,
    /// Up to 32 x 16 cells and 1 step of 2: the long run, whose length QEMU's UART decides (its
    /// model takes about 18 KB/s from the host, one byte per turn of QEMU's main loop).
    Tiny,
}

/// Request `i` of the seeded set `seed`, its wire bytes.
pub(crate) fn generated(seed: u64, i: u64, size: Size) -> Vec<u8> {
    let mut rng = SplitMix64::new(seed ^ i.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    let mut pick = |n: u64| (rng.next_u64() % n) as usize;
    let (max_grid, max_steps, max_comps) = match size {
        Size::Broad => (160, 4, 8),
        Size::Small => (48, 2, 5),
        Size::Tiny => (32, 1, 2),
    };
    let nx = 8 + pick(max_grid - 7) as u16;
    let ny = (nx / 2).max(1);
    let (steps, comps) = (1 + pick(max_steps), 1 + pick(max_comps));
    let top_k = pick(4) as u8;
    let entropy = pick(2) == 1;
    let masked = matches!(size, Size::Broad) && pick(3) == 0;
    let comb = Realistic::new(steps, comps).combination(seed ^ (i << 8)).expect("within capacity");
    let mask = masked.then(|| {
        let centre = Point::new(0.2 + 0.6 * pick(100) as f32 / 100.0, 0.25);
        let obstacle = Aabb::from_center_size(centre, Vector::new(0.08, 0.06)).expect("a box");
        PlacementMask::new(Vector::new(0.04, 0.04), pick(2) == 1, &[obstacle]).expect("a mask")
    });
    let req = GoalRequest {
        request_id: (i as u32).wrapping_mul(2_654_435_761).max(1),
        grid: Grid::new(default_workspace(), nx, ny).expect("a grid"),
        mask,
        combination: comb,
        top_k,
        min_separation: 0.03 + 0.01 * pick(5) as f32,
        with_entropy: entropy,
    };
    let mut buf = vec![0u8; MAX_REQUEST_BYTES];
    wire::encode_request(&req, &mut buf).expect("a valid request").to_vec()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generated_requests_are_seeded_and_valid() {
        for i in 0..200 {
            for size in [Size::Broad, Size::Small, Size::Tiny] {
                let a = generated(7, i, size);
                assert_eq!(a, generated(7, i, size));
                assert!(wire::decode_request(&a).is_ok());
            }
        }
    }
}
