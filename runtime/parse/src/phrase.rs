//! The rules parser, phrase level: one relation (an optional stated distance, the relation
//! phrase, its reference or the two of "between", "by N cm"), one object phrase (its name and
//! how it is picked among same-named objects: "the rightmost cup", "the cup nearest the plate",
//! "the ring that is behind the cube") and the possessive sides ("the box's left") rewritten
//! before parsing (docs/guides/parsing.md).

use lingo_core::Predicate;

use super::lexicon::{
    ADVERBS, APPROXIMATELY, ARTICLES, EXTREMES, FILLERS, MANNER, ORDINALS, POLITE, PRONOUNS,
    PURPOSE, SIDE_WORDS, SIZES,
};
use super::quantity::{Length, is_number, length_at};
use super::rules::Reader;
use super::{Distance, ParseError, Pick, Relation, Side};

/// Side words a possessive names ("the box's left", "its back side").
const POSSESSIVE_SIDES: [&str; 6] = ["left", "right", "front", "back", "rear", "side"];

/// Rewrites possessive sides to the relation phrases they mean: "at the box's right" -> "at
/// the right of the box", "to its left" -> "to the left of it", "the tray's back side" -> "the
/// back side of the tray". The preposition before the possessor is kept ("to" when there is
/// none).
pub(crate) fn possessives(t: Vec<String>) -> Vec<String> {
    let mut out: Vec<String> = Vec::with_capacity(t.len() + 4);
    let mut i = 0;
    while i < t.len() {
        let side = t.get(i + 1).map(String::as_str);
        let owner = match t[i].as_str() {
            "its" | "their" => Some(vec!["it".to_string()]),
            w => w.strip_suffix("'s").filter(|s| !s.is_empty()).map(|s| vec![s.to_string()]),
        };
        match (owner, side) {
            (Some(mut owner), Some(s)) if POSSESSIVE_SIDES.contains(&s) && s != "side" => {
                // The possessor's name runs back to its article ("the red box's").
                let mut name_start = out.len();
                while name_start > 0 && !is_boundary(&out[name_start - 1]) {
                    name_start -= 1;
                }
                let mut name: Vec<String> = out.drain(name_start..).collect();
                name.append(&mut owner);
                if out.last().is_some_and(|w| ARTICLES.contains(&w.as_str())) {
                    name.insert(0, out.pop().unwrap_or_default());
                }
                if !out.last().is_some_and(|w| is_preposition(w)) {
                    out.push("to".into());
                }
                out.extend(["the".to_string(), s.to_string()]);
                i += 2;
                // "the box's left side", "its left hand side".
                while let Some(w) = t.get(i).filter(|w| matches!(w.as_str(), "side" | "hand")) {
                    out.push(w.clone());
                    i += 1;
                }
                out.push("of".into());
                out.extend(name);
            }
            _ => {
                out.push(t[i].clone());
                i += 1;
            }
        }
    }
    out
}

fn is_boundary(w: &str) -> bool {
    ARTICLES.contains(&w) || is_preposition(w) || w == "," || w == "and"
}

fn is_preposition(w: &str) -> bool {
    matches!(w, "to" | "at" | "on" | "in" | "towards" | "toward" | "by" | "onto")
}

/// A reference as read: its name and how it is picked.
type Named = (String, Option<Pick>);

impl Reader<'_> {
    /// Whether a relation starts at `i`: a relation phrase, maybe after adverbs, a distance
    /// ("10 cm left of", "about 2 inches from"), or both.
    pub(crate) fn clause_starts_relation(&self, i: usize) -> bool {
        let mut k = i;
        while self.word(k).is_some_and(|w| APPROXIMATELY.contains(&w)) {
            k += 1;
        }
        if let Some(l) = length_at(self.t, k) {
            k += l.len;
            if self.words_at(k, &["from"]) || self.words_at(k, &["away", "from"]) {
                return true;
            }
        } else if k > i {
            return false;
        }
        self.relation_at(k).is_some() || self.adverbs_then_relation(k)
    }

    /// Reads the object phrase after the verb, up to the first relation (or the end, or a
    /// purpose clause, or "and" before a verb): its name and pick. The name may be empty (a
    /// self-motion verb, or "it").
    pub(crate) fn source(&mut self) -> Result<Named, ParseError> {
        let start = self.i;
        self.source_start = start;
        // Where the last pick after the name ends: an adverb before the relation is trimmed
        // back to there at most ("on the right" keeps its "right").
        let mut picked = start;
        while self.i < self.t.len() {
            if self.i > start
                && let Some((_, len)) = self.pick_suffix_at(self.i)
            {
                self.i += len;
                picked = self.i;
                continue;
            }
            let w = self.t[self.i].as_str();
            if self.clause_starts_relation(self.i)
                || self.phrase_at(self.i, &PURPOSE) > 0 && self.purpose_follows(self.i)
                || w == "and" && self.is_verb(self.i + 1)
            {
                break;
            }
            if w == "," {
                if self.is_verb(self.i + 1) || self.clause_starts_relation(self.i + 1) {
                    break;
                }
                return Err(self.unread(start));
            }
            self.i += 1;
        }
        let mut end = self.i;
        while end > picked
            && (ADVERBS.contains(&self.t[end - 1].as_str())
                || MANNER.contains(&self.t[end - 1].as_str()))
        {
            end -= 1;
        }
        self.name_phrase(start, end)
    }

    /// Whether a purpose clause ("so that it sits", "so it's") starts at `i`.
    fn purpose_follows(&self, i: usize) -> bool {
        let k = i + self.phrase_at(i, &PURPOSE);
        matches!(self.word(k), Some("it" | "they" | "it's" | "they're"))
    }

    /// Reads one relation: an optional distance before it, the relation phrase, its reference
    /// (two for "between"), and an optional "by N cm" after it.
    pub(crate) fn relation(&mut self) -> Result<Relation, ParseError> {
        while self.word(self.i).is_some_and(|w| APPROXIMATELY.contains(&w)) {
            self.i += 1;
        }
        let before = length_at(self.t, self.i);
        if let Some(l) = &before {
            self.i += l.len;
        }
        // Adverbs before the relation phrase ("just behind"); "right of" is itself one.
        if self.relation_at(self.i).is_none() && self.adverbs_then_relation(self.i) {
            while self.word(self.i).is_some_and(|w| ADVERBS.contains(&w)) {
                self.i += 1;
            }
        }
        // "10 cm from the plate", "10 cm away from the plate": a ring.
        let from =
            [&["from"][..], &["away", "from"]].into_iter().find(|p| self.words_at(self.i, p));
        let ring = before.is_some() && from.is_some();
        if ring {
            self.i += from.map_or(0, <[&str]>::len);
        }
        let (predicate, words) = if ring {
            (Predicate::Close, "from".to_string())
        } else {
            let Some((predicate, len)) = self.relation_at(self.i) else {
                return Err(self.unread(self.i));
            };
            let words = self.t[self.i..self.i + len].join(" ");
            self.i += len;
            (predicate, words)
        };
        let mut relation = if predicate == Predicate::Between {
            self.between(&words)?
        } else {
            let (reference, pick) = self.reference(&words)?;
            let mut r = Relation::new(reference, predicate);
            r.pick = pick;
            // "in the middle of the bowl and the plate": two references make it "between".
            if predicate == Predicate::Center && self.word(self.i) == Some("and") {
                let k = self.i + 1;
                if self.is_article(k) {
                    self.i = k;
                    let (second, second_pick) = self.reference(&words)?;
                    r = self.two(r.reference, r.pick, second, second_pick)?;
                }
            }
            r
        };
        let after = if before.is_none() && self.words_at(self.i, &["by"]) {
            let l = length_at(self.t, self.i + 1);
            if let Some(l) = &l {
                self.i += 1 + l.len;
            }
            l
        } else {
            None
        };
        if let Some(l) = before.or(after) {
            relation.distance = Some(distance(&l, relation.predicate, ring)?);
        }
        Ok(relation)
    }

    /// Reads the two references of "between": the first runs to the first "and" that an
    /// article follows (else the first "and"), the second as any reference.
    fn between(&mut self, words: &str) -> Result<Relation, ParseError> {
        let start = self.i;
        let split = (start..self.t.len())
            .find(|&k| self.t[k] == "and" && self.is_article(k + 1))
            .or_else(|| (start..self.t.len()).find(|&k| self.t[k] == "and"));
        let Some(split) = split else {
            return Err(ParseError::Between {
                part: self.t[start..].join(" "),
                problem: "it needs two references joined by \"and\" (\"between the bowl and the \
                          plate\")",
            });
        };
        let (first, first_pick) = self.name_phrase(start, split)?;
        if first.is_empty() {
            return Err(ParseError::NoReference { relation: words.to_string() });
        }
        self.i = split + 1;
        let (second, second_pick) = self.reference(words)?;
        self.two(first, first_pick, second, second_pick)
    }

    /// The relation "between `first` and `second`".
    fn two(
        &self,
        first: String,
        first_pick: Option<Pick>,
        second: String,
        second_pick: Option<Pick>,
    ) -> Result<Relation, ParseError> {
        if first == second && first_pick == second_pick {
            return Err(ParseError::Between {
                part: format!("{first} and {second}"),
                problem: "it names the same object twice",
            });
        }
        if second_pick.is_some() {
            // One pick per relation: the second reference's would be lost.
            return Err(self.unread(self.i.saturating_sub(1)));
        }
        let mut r = Relation::new(first, Predicate::Between);
        r.pick = first_pick;
        r.and = Some(second);
        Ok(r)
    }

    /// Reads a reference that shares the previous relation's predicate. A reference holding
    /// "of" is refused: it is more likely an unknown relation phrase ("and the blorp of the
    /// cube") than a name.
    pub(crate) fn shared(&mut self, predicate: Predicate) -> Result<Relation, ParseError> {
        let start = self.i;
        let (reference, pick) = self.reference("")?;
        if reference.is_empty() || reference.split(' ').any(|w| w == "of") {
            return Err(self.unread(start));
        }
        let mut r = Relation::new(reference, predicate);
        r.pick = pick;
        Ok(r)
    }

    /// Reads a reference after relation phrase `words`: "it"/"them" for the last reference
    /// read, or an object phrase up to a separator, the next relation, a manner adverb, "by N
    /// cm" or a pick.
    fn reference(&mut self, words: &str) -> Result<Named, ParseError> {
        if let Some(w) = self.word(self.i).filter(|w| PRONOUNS.contains(w)) {
            let w = w.to_string();
            self.i += 1;
            let named = self.last_reference.clone();
            return named.ok_or(ParseError::DanglingPronoun { word: w });
        }
        let start = self.i;
        while self.i < self.t.len() {
            // A pick after the name ends the phrase ("the cup nearest the plate").
            if self.i > start
                && let Some((_, len)) = self.pick_suffix_at(self.i)
            {
                self.i += len;
                break;
            }
            if self.reference_ends(start) {
                break;
            }
            self.i += 1;
        }
        let named = self.name_phrase(start, self.i)?;
        if named.0.is_empty() {
            return Err(ParseError::NoReference { relation: words.to_string() });
        }
        self.last_reference = Some(named.clone());
        Ok(named)
    }

    /// Whether the reference that started at `start` ends before token `self.i`.
    fn reference_ends(&self, start: usize) -> bool {
        let i = self.i;
        let w = self.t[i].as_str();
        if w == ","
            || POLITE.contains(&w)
            || MANNER.contains(&w)
            || self.conjunction_at(i) > 0
            || w == "by" && length_at(self.t, i + 1).is_some()
        {
            return true;
        }
        // "then" or "now" before a relation or a verb starts the next clause ("left of the cup
        // then behind the plate").
        if FILLERS.contains(&w) && self.clause_starts(i + 1) {
            return true;
        }
        // "and" inside a name ("black and blue sneakers") is followed by a plain word; before
        // a relation, a verb, an article or "then" it joins two relations.
        if w == "and" {
            let n = i + 1;
            return self.clause_starts_relation(n)
                || self.is_verb(n)
                || self.is_article(n)
                || self.word(n).is_some_and(|w| FILLERS.contains(&w) || MANNER.contains(&w));
        }
        // A relation phrase (or a distance) right after a name starts the next relation
        // ("left of the ring above the bowl"); a reference never opens with one. A pick that
        // follows the name ("nearest the plate", "on the left") is read with the name.
        i > start && self.clause_starts_relation(i) && self.pick_suffix_at(i).is_none()
    }

    /// The name and pick of the object phrase `t[start..end]`: leading articles and a pick
    /// word before the name ("the second", "the leftmost", "the larger"), the name, and a pick
    /// after it ("on the left", "from the front", "nearest the plate", "that is behind the
    /// cube"). A number or a length inside the name is an error.
    pub(crate) fn name_phrase(&self, start: usize, end: usize) -> Result<Named, ParseError> {
        let mut k = start;
        while k < end && ARTICLES.contains(&self.t[k].as_str()) {
            k += 1;
        }
        let mut pick = None;
        let mut ordinal = None;
        if let Some(w) = self.t.get(k).filter(|_| k < end).map(String::as_str) {
            if let Some((_, n)) = ORDINALS.iter().find(|(o, _)| *o == w) {
                ordinal = Some(*n);
                k += 1;
            } else if w == "last" {
                ordinal = Some(0);
                k += 1;
            } else if let Some((_, side)) = EXTREMES.iter().find(|(e, _)| *e == w) {
                pick = Some(Pick::Order { from: *side, n: 1 });
                k += 1;
            } else if let Some((_, larger)) = SIZES.iter().find(|(s, _)| *s == w) {
                pick = Some(Pick::Size { larger: *larger });
                k += 1;
            }
        }
        let name_start = k;
        let mut name_end = end;
        if let Some(at) = (name_start + 1..end).find(|&j| self.pick_suffix_at(j).is_some()) {
            let (suffix, len) = self.pick_suffix_at(at).expect("found above");
            if at + len != end {
                return Err(self.unread(at + len));
            }
            name_end = at;
            pick = match (suffix, ordinal) {
                (Suffix::From(side), Some(n)) if n > 0 => Some(Pick::Order { from: side, n }),
                (Suffix::From(side), Some(_)) => Some(Pick::Order { from: opposite(side), n: 1 }),
                (Suffix::From(_), None) => return Err(self.unread(at)),
                (Suffix::Pick(p), None) if pick.is_none() => Some(p),
                _ => return Err(self.unread(at)),
            };
        } else if ordinal.is_some() {
            // "the second cup" without "from the left".
            return Err(self.unread(start));
        }
        let name: Vec<&str> = self.t[name_start..name_end].iter().map(String::as_str).collect();
        if let Some(bad) = number_in(&self.t[name_start..name_end]) {
            return Err(ParseError::NumberInName { words: bad, name: name.join(" ") });
        }
        Ok((name.join(" "), pick))
    }

    /// A pick that follows a name at `i` and runs to the end of the phrase: what it is and
    /// how many tokens it takes.
    fn pick_suffix_at(&self, i: usize) -> Option<(Suffix, usize)> {
        let side_at = |k: usize| {
            self.word(k).and_then(|w| SIDE_WORDS.iter().find(|(s, _)| *s == w)).map(|(_, s)| *s)
        };
        // "from the front" (after an ordinal), "on the left", "at the back": a side not
        // followed by "of" (which would make a relation phrase).
        for (prep, from) in [("from", true), ("on", false), ("at", false), ("to", false)] {
            if self.words_at(i, &[prep, "the"])
                && let Some(side) = side_at(i + 2)
                && !matches!(self.word(i + 3), Some("of" | "side" | "hand" | "corner"))
            {
                // "on the far left".
                let far = self.word(i + 2) == Some("far") && side_at(i + 3).is_some();
                let (side, len) = if far { (side_at(i + 3)?, 4) } else { (side, 3) };
                return Some((
                    if from {
                        Suffix::From(side)
                    } else {
                        Suffix::Pick(Pick::Order { from: side, n: 1 })
                    },
                    len,
                ));
            }
        }
        // "nearest (to) the plate", "closest to the plate", "farthest (away) from the plate".
        let near: [(&[&str], bool); 8] = [
            (&["nearest", "to"], false),
            (&["nearest"], false),
            (&["closest", "to"], false),
            (&["closest"], false),
            (&["farthest", "from"], true),
            (&["furthest", "from"], true),
            (&["farthest", "away", "from"], true),
            (&["furthest", "away", "from"], true),
        ];
        if let Some((words, farthest)) = near.iter().find(|(w, _)| self.words_at(i, w)) {
            let (reference, len) = self.trailing_name(i + words.len())?;
            return Some((
                Suffix::Pick(Pick::Nearness { reference, farthest: *farthest }),
                words.len() + len,
            ));
        }
        // "that is behind the cube", "which is left of the plate", "that's near the bowl".
        let rel: [&[&str]; 6] = [
            &["that", "is"],
            &["which", "is"],
            &["that's"],
            &["that", "sits"],
            &["which", "sits"],
            &["that", "stands"],
        ];
        let n = self.phrase_at(i, &rel);
        if n > 0
            && let Some((predicate, plen)) = self.relation_at(i + n)
            && predicate != Predicate::Between
        {
            let (reference, len) = self.trailing_name(i + n + plen)?;
            return Some((Suffix::Pick(Pick::Relation { predicate, reference }), n + plen + len));
        }
        None
    }

    /// The name after a pick's words at `k`, up to the end of the current phrase: (name without
    /// articles, tokens read). `None` when there is none.
    fn trailing_name(&self, k: usize) -> Option<(String, usize)> {
        let mut end = k;
        while end < self.t.len() {
            let w = self.t[end].as_str();
            if w == ","
                || POLITE.contains(&w)
                || MANNER.contains(&w)
                || w == "and" && (self.is_article(end + 1) || self.clause_starts(end + 1))
                || end > k && self.clause_starts_relation(end)
            {
                break;
            }
            end += 1;
        }
        let mut s = k;
        while s < end && ARTICLES.contains(&self.t[s].as_str()) {
            s += 1;
        }
        (s < end).then(|| (self.t[s..end].join(" "), end - k))
    }
}

/// What a pick after a name says.
enum Suffix {
    /// "from the left": counts from that side (with an ordinal before the name).
    From(Side),
    /// A complete pick.
    Pick(Pick),
}

fn opposite(s: Side) -> Side {
    match s {
        Side::Left => Side::Right,
        Side::Right => Side::Left,
        Side::Front => Side::Back,
        Side::Back => Side::Front,
    }
}

/// The first number, or length, among a name's words, as written.
fn number_in(words: &[String]) -> Option<String> {
    (0..words.len()).find_map(|k| match length_at(words, k) {
        Some(l) if is_number(&words[k]) => Some(l.text),
        _ => is_number(&words[k]).then(|| words[k].clone()),
    })
}

/// The stated distance of a relation with `predicate`: more than zero, and with a direction or
/// a ring.
fn distance(l: &Length, predicate: Predicate, ring: bool) -> Result<Distance, ParseError> {
    if l.metres.is_nan() || l.metres <= 0.0 || !l.metres.is_finite() {
        return Err(ParseError::BadDistance { text: l.text.clone() });
    }
    if !ring && !predicate.is_directional() {
        return Err(ParseError::DistanceWithout { text: l.text.clone(), predicate });
    }
    // To a tenth of a millimetre, the resolution the IPC requests carry
    // (docs/contracts/ipc.md), so that every front end reads the same value.
    Ok(Distance { metres: ((l.metres * 1e4).round() / 1e4) as f32, ring })
}
