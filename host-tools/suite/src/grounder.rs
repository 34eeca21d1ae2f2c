//! The grounders the suite evaluates: `oracle` (the episode's own goal), `rules` (hand-set polar
//! parameters per predicate, Kartmann-style, references resolved by text similarity) and
//! `lingo` (the trained estimator).

use std::fmt;

use lingo_core::{
    Aabb, ArgmaxError, Combination, Grid, GridError, Mixture, PlacementMask, Point, PolarComponent,
    Predicate, ValueError, Vector, argmax,
};

use super::episode::Episode;
use super::scene_file::SceneFileError;
use lingo_encoders::{EncodeError, TextEncoder, cosine};

/// Grounds an episode's instruction to a goal point (scene frame, metres).
pub trait Grounder: Sync {
    /// The name reports use.
    fn name(&self) -> &str;
    /// The goal for the episode's target object.
    fn ground(&self, ep: &Episode) -> Result<Point, GroundError>;
    /// The goal and the id of the object the grounder moved, when it chose one itself (a
    /// grounder that reads the instruction's text); `None` for one handed the target's id.
    /// The evaluation fails an episode whose moved object is not its target.
    fn ground_moved(&self, ep: &Episode) -> Result<(Point, Option<u32>), GroundError> {
        self.ground(ep).map(|p| (p, None))
    }
}

/// Why a grounder gave no goal for an episode (the evaluation counts it as a refusal).
#[derive(Debug)]
#[non_exhaustive]
pub enum GroundError {
    /// The moved object is not in the scene.
    MissingTarget {
        /// Its id.
        id: u32,
    },
    /// The scene breaks a rule of the scene file.
    Scene(SceneFileError),
    /// The text encoder failed on a label or a reference phrase.
    Encode(EncodeError),
    /// No object other than the moved one is left to refer to.
    NoReference,
    /// A relation's polar component is invalid.
    Component(ValueError),
    /// More candidate references than a mixture holds.
    TooManyCandidates,
    /// More relations than a combination holds.
    TooManyRelations,
    /// The placement mask could not be built.
    Mask(ArgmaxError),
    /// The goal grid could not be built.
    Grid(GridError),
    /// The goal search failed.
    Argmax(ArgmaxError),
    /// The grounder's own machinery failed (the `lingo` grounder's pipeline: its estimator,
    /// encoder or search), with that error.
    Pipeline(Box<dyn std::error::Error + Send + Sync>),
}

impl fmt::Display for GroundError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GroundError::MissingTarget { id } => write!(f, "target {id} missing from scene"),
            GroundError::Scene(e) => e.fmt(f),
            GroundError::Encode(e) => write!(f, "text encoder: {e}"),
            GroundError::NoReference => f.write_str("no object to refer to"),
            GroundError::Component(e) => write!(f, "polar component: {e}"),
            GroundError::TooManyCandidates => f.write_str("too many candidate references"),
            GroundError::TooManyRelations => {
                write!(f, "more than {} relations", lingo_core::MAX_STEPS)
            }
            GroundError::Mask(e) => write!(f, "mask: {e}"),
            GroundError::Grid(e) => write!(f, "grid: {e}"),
            GroundError::Argmax(e) => write!(f, "argmax: {e}"),
            GroundError::Pipeline(e) => e.fmt(f),
        }
    }
}

/// Each message includes the wrapped error's, so its own source is reported instead (an error
/// reporter that walks the chain prints each message once).
impl std::error::Error for GroundError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            GroundError::Scene(e) => e.source(),
            GroundError::Encode(e) => e.source(),
            GroundError::Component(e) => e.source(),
            GroundError::Mask(e) | GroundError::Argmax(e) => e.source(),
            GroundError::Grid(e) => e.source(),
            GroundError::Pipeline(e) => e.source(),
            _ => None,
        }
    }
}

impl From<SceneFileError> for GroundError {
    fn from(e: SceneFileError) -> Self {
        GroundError::Scene(e)
    }
}

impl From<EncodeError> for GroundError {
    fn from(e: EncodeError) -> Self {
        GroundError::Encode(e)
    }
}

/// The episode's own goal: scores 100 on every task by construction, so it checks the checkers
/// and the generators against each other.
#[derive(Clone, Copy, Debug, Default)]
pub struct Oracle;

impl Grounder for Oracle {
    fn name(&self) -> &str {
        "oracle"
    }
    fn ground(&self, ep: &Episode) -> Result<Point, GroundError> {
        Ok(Point::new(ep.goal[0], ep.goal[1]))
    }
}

/// Hand-set polar parameters of one predicate. Distances are measured from the reference
/// centre and grow with the two objects' half extents along the direction, so "left of a big
/// box" lands beyond the box's edge rather than inside it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RuleParams {
    /// Clearance beyond the touching distance, metres.
    pub clearance: f32,
    /// Standard deviation of the distance, metres.
    pub sigma_d: f32,
    /// Von Mises concentration (0: any angle).
    pub kappa: f32,
}

/// The parameters the `rules` grounder uses for `pred`, set by hand. The directional sigma was
/// picked from four settings (0.04, 0.15 and 0.25 m; kappa 2, 4, 8) on validation splits of
/// composite, comp-one-step and paragon-compositional; a broad distance term lets several
/// relations about references far apart agree, while the angle term keeps the direction.
pub fn rule_params(pred: Predicate) -> RuleParams {
    match pred {
        p if p.is_directional() => RuleParams { clearance: 0.06, sigma_d: 0.15, kappa: 8.0 },
        Predicate::In | Predicate::Center => {
            RuleParams { clearance: 0.0, sigma_d: 0.02, kappa: 0.0 }
        }
        Predicate::Close => RuleParams { clearance: 0.04, sigma_d: 0.05, kappa: 0.0 },
        // Far: a broad ring well beyond the 0.469 m threshold.
        _ => RuleParams { clearance: 0.60, sigma_d: 0.15, kappa: 0.0 },
    }
}

/// The Kartmann-style baseline: one polar component per candidate reference, candidates being
/// the objects whose label embedding is most similar to the reference phrase (ties share the
/// weight, so identical objects all count), combined over steps and maximised on the grid with
/// lingo-core's placement mask.
pub struct Rules<'a> {
    encoder: &'a dyn TextEncoder,
    nx: u16,
    ny: u16,
}

impl<'a> Rules<'a> {
    /// A rules grounder on the default 640 x 320 grid.
    pub fn new(encoder: &'a dyn TextEncoder) -> Self {
        Rules { encoder, nx: lingo_core::DEFAULT_NX, ny: lingo_core::DEFAULT_NY }
    }

    /// The same grounder on an `nx` x `ny` grid.
    pub fn with_grid(encoder: &'a dyn TextEncoder, nx: u16, ny: u16) -> Self {
        Rules { encoder, nx, ny }
    }

    /// The objects `phrase` most likely refers to (never the moved object).
    fn candidates(
        &self,
        ep: &Episode,
        phrase: &str,
        labels: &[Vec<f32>],
    ) -> Result<Vec<usize>, GroundError> {
        let q = self.encoder.encode(phrase)?;
        let sims: Vec<f32> = labels.iter().map(|l| cosine(&q, l)).collect();
        let best = ep
            .scene
            .objects
            .iter()
            .zip(&sims)
            .filter(|(o, _)| o.id != ep.target)
            .map(|(_, s)| *s)
            .fold(f32::NEG_INFINITY, f32::max);
        if !best.is_finite() {
            return Err(GroundError::NoReference);
        }
        Ok((0..sims.len())
            .filter(|&i| ep.scene.objects[i].id != ep.target && sims[i] >= best - 1e-4)
            .collect())
    }
}

impl Grounder for Rules<'_> {
    fn name(&self) -> &str {
        "rules"
    }

    fn ground(&self, ep: &Episode) -> Result<Point, GroundError> {
        let objects = &ep.scene.objects;
        let texts: Vec<&str> = objects.iter().map(|o| o.label.as_str()).collect();
        let labels = self.encoder.encode_batch(&texts)?;
        let target =
            ep.scene.object(ep.target).ok_or(GroundError::MissingTarget { id: ep.target })?;
        let half_t = Vector::new(target.size[0], target.size[1]) * 0.5;
        let mut comb = Combination::new();
        let mut entered: Vec<usize> = Vec::new();
        for step in &ep.parse {
            let cands = self.candidates(ep, &step.reference, &labels)?;
            let params = rule_params(step.predicate);
            let log_w = -(cands.len() as f32).ln();
            let mut mix = Mixture::new();
            for &i in &cands {
                let b = objects[i].bbox()?;
                let half_r = b.size() * 0.5;
                let (mu_d, mu_phi) = match step.predicate.direction() {
                    // The touching distance along a unit direction v: where the two boxes'
                    // support functions meet.
                    Some(v) => {
                        let touch =
                            v.x.abs() * (half_r.x + half_t.x) + v.y.abs() * (half_r.y + half_t.y);
                        (touch + params.clearance, v.y.atan2(v.x))
                    }
                    None if step.predicate == Predicate::Close => {
                        (half_r.x.max(half_r.y) + half_t.x.max(half_t.y) + params.clearance, 0.0)
                    }
                    None => (params.clearance, 0.0),
                };
                let c = PolarComponent::new(
                    b.center(),
                    log_w,
                    mu_d,
                    params.sigma_d,
                    mu_phi,
                    params.kappa,
                )
                .map_err(GroundError::Component)?;
                mix.push(c).map_err(|_| GroundError::TooManyCandidates)?;
            }
            if step.predicate.enters_reference() {
                entered.extend(&cands);
            }
            comb.push(mix).map_err(|_| GroundError::TooManyRelations)?;
        }
        let obstacles: Vec<Aabb> = objects
            .iter()
            .enumerate()
            .filter(|(i, o)| o.id != ep.target && !entered.contains(i))
            .map(|(_, o)| o.bbox())
            .collect::<Result<_, _>>()?;
        let mask = PlacementMask::new(half_t * 2.0, true, &obstacles).map_err(GroundError::Mask)?;
        let grid =
            Grid::new(ep.scene.workspace_box()?, self.nx, self.ny).map_err(GroundError::Grid)?;
        let goal = argmax(&comb, &grid, Some(&mask)).map_err(GroundError::Argmax)?;
        Ok(goal.point)
    }
}

/// A bag-of-words text encoder: each lowercase word hashed (FNV-1a) into one of `dim` buckets.
/// The suite's stand-in until the encoders of `lingo_host_tools::encoders` land; identical
/// phrases map to identical vectors and shared words give positive similarity, which is all
/// label matching needs when the reference phrase uses the label's words.
#[derive(Clone, Copy, Debug)]
pub struct BagOfWords {
    dim: usize,
}

impl BagOfWords {
    /// A bag of words with `dim` buckets (at least 1).
    pub fn new(dim: usize) -> Self {
        BagOfWords { dim: dim.max(1) }
    }
}

impl TextEncoder for BagOfWords {
    fn id(&self) -> &str {
        "bow"
    }
    fn dim(&self) -> usize {
        self.dim
    }
    fn encode(&self, text: &str) -> Result<Vec<f32>, EncodeError> {
        let mut v = vec![0.0f32; self.dim];
        for w in text.split(|c: char| !c.is_alphanumeric()).filter(|w| !w.is_empty()) {
            let mut h: u64 = 0xcbf2_9ce4_8422_2325;
            for b in w.to_lowercase().bytes() {
                h ^= u64::from(b);
                h = h.wrapping_mul(0x0100_0000_01b3);
            }
            v[(h % self.dim as u64) as usize] += 1.0;
        }
        Ok(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::check::score_placement;
    use crate::dataset::generate_split;
    use crate::task::{Colors, Split, Task};

    #[test]
    fn oracle_returns_the_goal() {
        let ep = &generate_split(Task::Composite, Split::Test, 1, None).unwrap()[0];
        assert_eq!(Oracle.ground(ep).unwrap(), Point::new(ep.goal[0], ep.goal[1]));
    }

    #[test]
    fn bag_of_words_matches_shared_words() {
        let e = BagOfWords::new(256);
        let a = e.encode("red cube").unwrap();
        assert_eq!(a, e.encode("Red  cube").unwrap());
        assert!(cosine(&a, &e.encode("red bowl").unwrap()) > 0.4);
        assert!(cosine(&a, &e.encode("cube red").unwrap()) > 0.99);
    }

    #[test]
    fn rules_solve_plain_single_relation_tasks() {
        // On a coarse grid the rules baseline should still place "left of" and "pack in" right
        // almost always; this guards the angle convention and the mask.
        let enc = BagOfWords::new(512);
        let rules = Rules::with_grid(&enc, 160, 80);
        for task in [
            Task::Srem(Predicate::Left, Colors::Seen),
            Task::Srem(Predicate::Above, Colors::Seen),
            Task::Packing(crate::task::Packing::SeenGoogle),
        ] {
            let eps = generate_split(task, Split::Test, 20, None).unwrap();
            let mean: f32 =
                eps.iter().map(|e| score_placement(e, rules.ground(e).unwrap()).score).sum::<f32>()
                    / 20.0;
            assert!(mean >= 0.9, "{task}: {mean}");
        }
    }

    #[test]
    fn identical_candidates_share_the_weight() {
        let enc = BagOfWords::new(512);
        let rules = Rules::new(&enc);
        let ep = generate_split(Task::ParagonSimple, Split::Test, 30, None)
            .unwrap()
            .into_iter()
            .find(|e| e.checks[0].references.len() > 1)
            .expect("an episode with an identical reference");
        let labels = enc
            .encode_batch(&ep.scene.objects.iter().map(|o| o.label.as_str()).collect::<Vec<_>>())
            .unwrap();
        let c = rules.candidates(&ep, &ep.parse[0].reference, &labels).unwrap();
        let ids: Vec<u32> = c.iter().map(|&i| ep.scene.objects[i].id).collect();
        assert_eq!(ids.len(), ep.checks[0].references.len());
        assert!(ids.iter().all(|id| ep.checks[0].references.contains(id)));
    }
}
