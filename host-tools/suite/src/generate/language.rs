//! The language family (not in the paper; docs/guides/benchmark.md, "The language family"):
//! stated distances, "between", word orders outside the verb-first template, and objects picked
//! among same-named ones. Each goal is built from the geometry the instruction states (lingo-core's
//! `side_offset`, `ring_radius` and `Gap`, the rules the checkers read) and scored by the suite's
//! checkers, never by a grounder's own rules.

use lingo_core::{Gap, Point, Predicate, Side, Vector, ring_radius, side_offset};

use super::{Built, Draft, SHAPE_SIZE, Step, Wording, relation_words, shape_label, shape_of};
use crate::episode::{Check, Distance, Episode, FOUR, Metric, Pick};
use crate::rng::Rng;
use crate::task::{Language, Split};
use crate::vocab::{EVAL_COLORS, TRAIN_COLORS};

/// Every relation that a word-order or referring episode holds keeps this margin (metres).
const MARGIN: f32 = 0.02;

/// What a language episode adds to the plain episode [`Built`] makes: per parse step its
/// distance and pick, the checks (which replace the plain ones), the moved object's pick.
#[derive(Clone, Debug, Default)]
pub(super) struct Extras {
    /// The instruction's action as a parser should return it ("put"; "should go" for "the X
    /// should go ...").
    action: String,
    steps: Vec<(Option<Distance>, Option<Pick>)>,
    checks: Vec<CheckDraft>,
    target_pick: Option<Pick>,
}

/// A check in draft indices.
#[derive(Clone, Debug)]
struct CheckDraft {
    predicate: Predicate,
    references: Vec<usize>,
    and: Vec<usize>,
    distance: Option<Distance>,
}

impl CheckDraft {
    fn plain(predicate: Predicate, reference: usize) -> Self {
        CheckDraft { predicate, references: vec![reference], and: Vec::new(), distance: None }
    }
}

impl Extras {
    /// Writes the extras into `ep`, whose objects got the ids `id_of` (draft index to id).
    pub(super) fn apply(&self, ep: &mut Episode, id_of: &[u32]) {
        for (s, (distance, pick)) in ep.parse.iter_mut().zip(&self.steps) {
            s.distance = *distance;
            s.pick = pick.clone();
        }
        let ids = |v: &[usize]| v.iter().map(|&d| id_of[d]).collect::<Vec<u32>>();
        ep.checks = self
            .checks
            .iter()
            .map(|c| Check {
                distance: c.distance,
                and: ids(&c.and),
                ..Check::new(c.predicate, ids(&c.references))
            })
            .collect();
        ep.target_pick = self.target_pick.clone();
        ep.action = Some(self.action.clone());
    }
}

/// One language episode, with its extras.
pub(super) fn build(rng: &mut Rng, task: Language, split: Split) -> Option<(Built, Extras)> {
    let colors: &[&str] = if split == Split::Test { &EVAL_COLORS } else { &TRAIN_COLORS };
    match task {
        Language::Distances => distances(rng, colors),
        Language::Between => between(rng, colors),
        Language::WordOrders => word_orders(rng, colors),
        Language::Referring => referring(rng, colors),
    }
}

fn square(s: f32) -> Vector {
    Vector::new(s, s)
}

/// A verb the parser's action list and a robot user would both use.
fn verb(rng: &mut Rng) -> &'static str {
    rng.choose(&["put", "place", "move", "set"]).unwrap_or(&"put")
}

/// A distance and how an instruction may say it.
const DISTANCES: [(f32, &str); 16] = [
    (0.05, "5 cm"),
    (0.1, "10 cm"),
    (0.1, "10cm"),
    (0.1, "ten centimetres"),
    (0.15, "15 centimeters"),
    (0.1, "0.1 m"),
    (0.2, "20 cm"),
    (0.05, "50 mm"),
    (0.0508, "two inches"),
    (0.08, "8 cm"),
    (0.12, "12 cm"),
    (0.075, "7.5 cm"),
    (0.06, "six centimetres"),
    (0.03, "3 cm"),
    (0.25, "a quarter of a metre"),
    (0.04, "four centimeters"),
];

/// The moved object, one reference and two or three distractors of other shapes; the
/// reference 4-8 cm wide.
fn three_roles(rng: &mut Rng, colors: &[&str], d: &mut Draft) -> Option<(usize, usize)> {
    let ref_label = shape_label(rng, colors, &[], &[])?;
    let moved_label = shape_label(rng, colors, std::slice::from_ref(&ref_label), &[])?;
    let size = *rng.choose(&[0.04, 0.06, 0.08])?;
    let reference = d.place(rng, &ref_label, square(size), &[])?;
    let moved = d.place(rng, &moved_label, square(SHAPE_SIZE), &[])?;
    for _ in 0..rng.int(2, 3) {
        let label = shape_label(rng, colors, &d.labels, &[shape_of(&ref_label)])?;
        d.place(rng, &label, square(SHAPE_SIZE), &[])?;
    }
    Some((moved, reference))
}

/// "put the X 10 cm to the left of the Y", "... left of the Y by 10 cm", "... 10 cm from the
/// Y": the goal at the stated gap (a random angle on a ring), free and on the table.
fn distances(rng: &mut Rng, colors: &[&str]) -> Option<(Built, Extras)> {
    let mut d = Draft::default();
    let (moved, reference) = three_roles(rng, colors, &mut d)?;
    let (metres, words) = *rng.choose(&DISTANCES)?;
    let ring = rng.chance(0.25);
    let (rbox, fp) = (d.boxes[reference], d.placed[moved].1);
    let (rel, offset) = if ring {
        let a = rng.range(-std::f32::consts::PI, std::f32::consts::PI);
        let r = ring_radius(rbox.size(), fp, metres);
        (Predicate::Close, Vector::new(r * a.cos(), r * a.sin()))
    } else {
        let rel = *rng.choose(&FOUR)?;
        (rel, side_offset(rel, rbox.size(), fp, metres)?)
    };
    let c = rbox.center();
    let goal = Point::new(c.x + offset.x, c.y + offset.y);
    if !d.goal_is_free(moved, goal, &[]) {
        return None;
    }
    let (m, r) = (d.labels[moved].clone(), d.labels[reference].clone());
    let v = verb(rng);
    let instruction = if ring {
        let away = *rng.choose(&["from", "away from"])?;
        format!("{v} the {m} {words} {away} the {r}")
    } else if rng.chance(0.3) {
        format!("{v} the {m} {} the {r} by {words}", relation_words(Wording::Srem, rel))
    } else {
        format!("{v} the {m} {words} {} the {r}", relation_words(Wording::Srem, rel))
    };
    let distance = Some(Distance { metres, ring });
    let step = Step { phrase: r, reference, rel, accepted: vec![reference] };
    let extras = Extras {
        action: v.to_string(),
        steps: vec![(distance, None)],
        checks: vec![CheckDraft { distance, ..CheckDraft::plain(rel, reference) }],
        target_pick: None,
    };
    let built = Built {
        draft: d,
        moved,
        moved_phrase: m,
        steps: vec![step],
        goal,
        instruction,
        metric: Metric::Point,
    };
    Some((built, extras))
}

/// "put the X between the A and the B" (also "halfway between", "in the middle of"), with a
/// third relation to another object a third of the time: the goal in the middle of the gap
/// between the two footprints, with room for the moved one.
fn between(rng: &mut Rng, colors: &[&str]) -> Option<(Built, Extras)> {
    let mut d = Draft::default();
    let mut labels = Vec::new();
    for _ in 0..3 {
        labels.push(shape_label(rng, colors, &labels, &[])?);
    }
    let (sa, sb) = (*rng.choose(&[0.04, 0.06])?, *rng.choose(&[0.04, 0.06])?);
    let a = d.place(rng, &labels[0], square(sa), &[])?;
    let b = d.place(rng, &labels[1], square(sb), &[])?;
    let moved = d.place(rng, &labels[2], square(SHAPE_SIZE), &[])?;
    for _ in 0..rng.int(1, 3) {
        let label = shape_label(rng, colors, &d.labels, &[])?;
        d.place(rng, &label, square(SHAPE_SIZE), &[])?;
    }
    let gap = Gap::between(&d.boxes[a], &d.boxes[b])?;
    if gap.length() < 2.0 * SHAPE_SIZE + 0.04 {
        return None;
    }
    let goal = gap.middle();
    if !d.goal_is_free(moved, goal, &[]) {
        return None;
    }
    let words = *rng.choose(&["between", "halfway between", "in the middle of", "in between"])?;
    let (m, la, lb) = (labels[2].clone(), labels[0].clone(), labels[1].clone());
    let v = verb(rng);
    let mut instruction = format!("{v} the {m} {words} the {la} and the {lb}");
    let mut steps = vec![
        Step { phrase: la, reference: a, rel: Predicate::Between, accepted: vec![a] },
        Step { phrase: lb, reference: b, rel: Predicate::Between, accepted: vec![b] },
    ];
    let mut checks = vec![CheckDraft { and: vec![b], ..CheckDraft::plain(Predicate::Between, a) }];
    if rng.chance(0.33) {
        let others: Vec<usize> =
            (0..d.boxes.len()).filter(|i| ![a, b, moved].contains(i)).collect();
        let c = *rng.choose(&others)?;
        let held: Vec<Predicate> = [Predicate::Close, Predicate::Left, Predicate::Right]
            .into_iter()
            .chain([Predicate::Above, Predicate::Below])
            .filter(|&rel| d.holds(Metric::Point, rel, moved, goal, c, MARGIN))
            .collect();
        let rel = *rng.choose(&held)?;
        instruction.push_str(&format!(
            " and {} the {}",
            relation_words(Wording::Srem, rel),
            d.labels[c]
        ));
        steps.push(Step { phrase: d.labels[c].clone(), reference: c, rel, accepted: vec![c] });
        checks.push(CheckDraft::plain(rel, c));
    }
    let extras = Extras {
        action: v.to_string(),
        steps: vec![(None, None); steps.len()],
        checks,
        target_pick: None,
    };
    let built =
        Built { draft: d, moved, moved_phrase: m, steps, goal, instruction, metric: Metric::Point };
    Some((built, extras))
}

/// The relations a word-order or referring episode may state: the four sides and "close".
const RELATIONS: [Predicate; 5] =
    [Predicate::Left, Predicate::Right, Predicate::Above, Predicate::Below, Predicate::Close];

/// How a sentence outside the verb-first template says "{verb} the X {clauses}".
fn word_order(rng: &mut Rng, m: &str, clauses: &str) -> (String, String) {
    let v = verb(rng);
    let mut action = v.to_string();
    let instruction = match rng.int(0, 5) {
        0 => {
            let down = if rng.chance(0.5) { " down" } else { "" };
            let mut first = clauses.to_string();
            if let Some(c) = first.get_mut(..1) {
                c.make_ascii_uppercase();
            }
            format!("{first}, {v} the {m}{down}")
        }
        1 => {
            let copula =
                *rng.choose(&["belongs", "goes", "should go", "should be", "needs to go"]).unwrap();
            action = copula.to_string();
            format!("the {m} {copula} {clauses}")
        }
        2 => {
            let (so, sits) = (
                *rng.choose(&["so that", "so"]).unwrap(),
                *rng.choose(&["it sits", "it is", "it ends up", "it stands"]).unwrap(),
            );
            format!("{v} the {m} {so} {sits} {clauses}")
        }
        3 => format!("{v} the {m} somewhere {clauses}"),
        4 => format!("pick up the {m} and {v} it {clauses}"),
        _ => {
            let how = *rng.choose(&["carefully", "gently", "slowly"]).unwrap();
            format!("{how} {v} the {m} {clauses}")
        }
    };
    (instruction, action)
}

/// One or two relations, each to a different object, said in a word order outside the
/// verb-first template ([`word_order`]), or with a possessive side or a pronoun.
fn word_orders(rng: &mut Rng, colors: &[&str]) -> Option<(Built, Extras)> {
    let mut d = Draft::default();
    let n = rng.int(4, 6);
    for _ in 0..n {
        let label = shape_label(rng, colors, &d.labels, &[])?;
        d.place(rng, &label, square(SHAPE_SIZE), &[])?;
    }
    let moved = 0;
    let goal = d.sample_goal(rng, moved, Draft::workspace(), &[], |_| true)?;
    let mut held: Vec<(usize, Predicate)> = Vec::new();
    for i in 1..n {
        for rel in RELATIONS {
            if d.holds(Metric::Point, rel, moved, goal, i, MARGIN) {
                held.push((i, rel));
            }
        }
    }
    rng.shuffle(&mut held);
    let (first, rel1) = *held.first()?;
    let m = d.labels[moved].clone();
    let words = |rel| relation_words(Wording::Srem, rel);
    let mut steps = vec![Step {
        phrase: d.labels[first].clone(),
        reference: first,
        rel: rel1,
        accepted: vec![first],
    }];
    let action: String;
    let instruction = match rng.int(0, 3) {
        // A pronoun: a second relation to the same object ("... and behind it").
        0 => {
            let (_, rel2) = *held.iter().find(|(i, r)| *i == first && *r != rel1)?;
            steps.push(Step { rel: rel2, ..steps[0].clone() });
            let it = format!("{} the {} and {} it", words(rel1), d.labels[first], words(rel2));
            let v = verb(rng);
            action = v.to_string();
            format!("{v} the {m} {it}")
        }
        // A possessive side: "at the Y's left".
        1 if matches!(rel1, Predicate::Left | Predicate::Right) => {
            let side = if rel1 == Predicate::Left { "left" } else { "right" };
            let at = *rng.choose(&["at", "on", "to"])?;
            let v = verb(rng);
            action = v.to_string();
            format!("{v} the {m} {at} the {}'s {side}", d.labels[first])
        }
        _ => {
            let mut clauses = format!("{} the {}", words(rel1), d.labels[first]);
            if let Some(&(second, rel2)) =
                held.iter().find(|(i, _)| *i != first).filter(|_| rng.chance(0.5))
            {
                clauses.push_str(&format!(" and {} the {}", words(rel2), d.labels[second]));
                steps.push(Step {
                    phrase: d.labels[second].clone(),
                    reference: second,
                    rel: rel2,
                    accepted: vec![second],
                });
            }
            let (instruction, verb) = word_order(rng, &m, &clauses);
            action = verb;
            instruction
        }
    };
    let checks = steps.iter().map(|s| CheckDraft::plain(s.rel, s.reference)).collect();
    let extras =
        Extras { action, steps: vec![(None, None); steps.len()], checks, target_pick: None };
    let built =
        Built { draft: d, moved, moved_phrase: m, steps, goal, instruction, metric: Metric::Point };
    Some((built, extras))
}

/// The twins' label and the two twins (draft indices); sizes differ when `sizes` is set.
fn twins(
    rng: &mut Rng,
    colors: &[&str],
    d: &mut Draft,
    sizes: bool,
) -> Option<(String, [usize; 2])> {
    let label = shape_label(rng, colors, &d.labels, &[])?;
    let (s0, s1) = if sizes { (0.04, 0.07) } else { (SHAPE_SIZE, SHAPE_SIZE) };
    let a = d.place(rng, &label, square(s0), &[])?;
    let b = d.place(rng, &label, square(s1), &[])?;
    Some((label, [a, b]))
}

/// A pick that separates the twins, its words after "the" ("leftmost {L}", "{L} nearest the
/// Z"), and the twin it picks; `other` is an object a nearness or relation pick may name.
fn pick(
    rng: &mut Rng,
    d: &Draft,
    label: &str,
    t: [usize; 2],
    other: usize,
    sizes: bool,
) -> Option<(Pick, String, usize)> {
    let c = |i: usize| d.boxes[i].center();
    if sizes {
        let larger = rng.chance(0.5);
        let word = if larger {
            *rng.choose(&["larger", "bigger", "largest"])?
        } else {
            *rng.choose(&["smaller", "smallest"])?
        };
        return Some((
            Pick::Size { larger },
            format!("{word} {label}"),
            if larger { t[1] } else { t[0] },
        ));
    }
    let z = &d.labels[other];
    match rng.int(0, 2) {
        0 => order_pick(rng, d, label, t),
        1 => {
            let dist = |i: usize| {
                let v = c(i) - c(other);
                (v.x * v.x + v.y * v.y).sqrt()
            };
            let (da, db) = (dist(t[0]), dist(t[1]));
            if da.max(db) < 1.5 * da.min(db) {
                return None;
            }
            let farthest = rng.chance(0.3);
            let near = if da < db { t[0] } else { t[1] };
            let chosen = if farthest { if near == t[0] { t[1] } else { t[0] } } else { near };
            let words = if farthest {
                format!("{label} farthest from the {z}")
            } else {
                format!("{label} {} the {z}", rng.choose(&["nearest", "closest to", "nearest to"])?)
            };
            Some((Pick::Nearness { reference: z.clone(), farthest }, words, chosen))
        }
        _ => {
            let holds = |rel, i| d.holds(Metric::Point, rel, i, c(i), other, MARGIN);
            let rels: Vec<Predicate> =
                FOUR.into_iter().filter(|&r| holds(r, t[0]) != holds(r, t[1])).collect();
            let rel = *rng.choose(&rels)?;
            let chosen = if holds(rel, t[0]) { t[0] } else { t[1] };
            // A relation pick says "that is" or "which is": "left of the ring behind the cube"
            // reads as two relations, for a person as for the parser.
            let that = if rng.chance(0.5) { "that is " } else { "which is " };
            let words = format!("{label} {that}{} the {z}", relation_words(Wording::Srem, rel));
            Some((Pick::Relation { predicate: rel, reference: z.clone() }, words, chosen))
        }
    }
}

/// An order pick ("the leftmost {L}", "the second {L} from the right", "the {L} on the
/// left") when the twins are 8 cm apart or more towards the side drawn.
fn order_pick(
    rng: &mut Rng,
    d: &Draft,
    label: &str,
    t: [usize; 2],
) -> Option<(Pick, String, usize)> {
    let c = |i: usize| d.boxes[i].center();
    let from = *rng.choose(&[Side::Left, Side::Right, Side::Front, Side::Back])?;
    let (ka, kb) = (from.toward(c(t[0])), from.toward(c(t[1])));
    if (ka - kb).abs() < 0.08 {
        return None;
    }
    let first = if ka > kb { t[0] } else { t[1] };
    let second = if first == t[0] { t[1] } else { t[0] };
    let most = match from {
        Side::Left => "leftmost",
        Side::Right => "rightmost",
        Side::Front => "frontmost",
        Side::Back => "backmost",
    };
    Some(match rng.int(0, 2) {
        0 => (Pick::Order { from, n: 1 }, format!("{most} {label}"), first),
        1 => {
            (Pick::Order { from, n: 2 }, format!("second {label} from the {}", from.name()), second)
        }
        _ if matches!(from, Side::Left | Side::Right) => {
            (Pick::Order { from, n: 1 }, format!("{label} on the {}", from.name()), first)
        }
        _ => (Pick::Order { from, n: 1 }, format!("{most} {label}"), first),
    })
}

/// Two objects of one name, one picked by order, side, nearness, size or a relation; the picked
/// one is the reference (the relation must fail for the other) or the object to move.
fn referring(rng: &mut Rng, colors: &[&str]) -> Option<(Built, Extras)> {
    let mut d = Draft::default();
    let sizes = rng.chance(0.2);
    let (label, t) = twins(rng, colors, &mut d, sizes)?;
    let shapes = [shape_of(&label)];
    let other_label = shape_label(rng, colors, &d.labels, &shapes)?;
    let other = d.place(rng, &other_label, square(SHAPE_SIZE), &[])?;
    let third_label = shape_label(rng, colors, &d.labels, &shapes)?;
    let third = d.place(rng, &third_label, square(SHAPE_SIZE), &[])?;
    // Reference picks are kept less often (the other twin must fail the relation), so they
    // are drafted more often: about half the episodes end up each way.
    let source = rng.chance(0.15);
    let (pick, words, chosen) = pick(rng, &d, &label, t, other, sizes)?;
    // The moved object and the relation's reference.
    let (moved, reference) = if source { (chosen, third) } else { (third, chosen) };
    let goal = d.sample_goal(rng, moved, Draft::workspace(), &[], |_| true)?;
    let twin = if chosen == t[0] { t[1] } else { t[0] };
    let rels: Vec<Predicate> = RELATIONS
        .into_iter()
        .filter(|&r| d.holds(Metric::Point, r, moved, goal, reference, MARGIN))
        .filter(|&r| source || !d.holds(Metric::Point, r, moved, goal, twin, 0.0))
        .collect();
    let rel = *rng.choose(&rels)?;
    // The episode tells the twins apart only if a goal beside the other twin fails it.
    if !source
        && d.holds(Metric::Point, rel, moved, decoy(&d, rel, twin, chosen, moved), chosen, 0.0)
    {
        return None;
    }
    let rw = relation_words(Wording::Srem, rel);
    let v = verb(rng);
    let (instruction, moved_phrase, phrase) = if source {
        (format!("{v} the {words} {rw} the {third_label}"), label.clone(), third_label.clone())
    } else {
        (format!("{v} the {third_label} {rw} the {words}"), third_label.clone(), label.clone())
    };
    let step = Step { phrase, reference, rel, accepted: vec![reference] };
    let extras = Extras {
        action: v.to_string(),
        steps: vec![(None, (!source).then(|| pick.clone()))],
        checks: vec![CheckDraft::plain(rel, reference)],
        target_pick: source.then_some(pick),
    };
    let built = Built {
        draft: d,
        moved,
        moved_phrase,
        steps: vec![step],
        goal,
        instruction,
        metric: Metric::Point,
    };
    Some((built, extras))
}

/// A goal that a grounder which took `twin` for the reference would pick: just past `twin` on
/// `rel`'s side (for "close", on the side away from `chosen`).
fn decoy(d: &Draft, rel: Predicate, twin: usize, chosen: usize, moved: usize) -> Point {
    let (c, o) = (d.boxes[twin].center(), d.boxes[chosen].center());
    let v = rel.direction().unwrap_or_else(|| {
        let (dx, dy) = (c.x - o.x, c.y - o.y);
        let n = (dx * dx + dy * dy).sqrt().max(1e-6);
        Vector::new(dx / n, dy / n)
    });
    let reach =
        (d.boxes[twin].size().x.max(d.boxes[twin].size().y) + d.placed[moved].1.x) * 0.5 + 0.03;
    Point::new(c.x + v.x * reach, c.y + v.y * reach)
}
