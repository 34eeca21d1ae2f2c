//! Text encoders: one interface for every way lingo turns a phrase into a vector.
//!
//! The estimator sees the reference phrase, the predicate and every object's visual feature as
//! vectors of the encoder's dimension. A model stores the encoder's `id` and `dim` in its
//! metadata so that it is never run with the wrong encoder.

/// A text encoder.
pub trait TextEncoder: Send + Sync {
    /// A stable identifier, e.g. `"minilm"`, `"static"` or `"hash"`, plus any version suffix.
    fn id(&self) -> &str;

    /// The length of every vector `encode` returns.
    fn dim(&self) -> usize;

    /// Encodes one phrase into a vector of length `dim()`.
    fn encode(&self, text: &str) -> anyhow::Result<Vec<f32>>;

    /// Encodes several phrases; the default encodes them one at a time.
    fn encode_batch(&self, texts: &[&str]) -> anyhow::Result<Vec<Vec<f32>>> {
        texts.iter().map(|t| self.encode(t)).collect()
    }
}

/// Cosine similarity of two vectors of equal length (0 when either is the zero vector).
pub fn cosine(a: &[f32], b: &[f32]) -> f32 {
    let (mut ab, mut aa, mut bb) = (0.0f32, 0.0f32, 0.0f32);
    for (x, y) in a.iter().zip(b) {
        ab += x * y;
        aa += x * x;
        bb += y * y;
    }
    if aa == 0.0 || bb == 0.0 { 0.0 } else { ab / (aa.sqrt() * bb.sqrt()) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cosine_of_known_vectors() {
        assert_eq!(cosine(&[1.0, 0.0], &[0.0, 1.0]), 0.0);
        assert!((cosine(&[1.0, 1.0], &[2.0, 2.0]) - 1.0).abs() < 1e-6);
        assert_eq!(cosine(&[0.0, 0.0], &[1.0, 0.0]), 0.0);
    }
}
