//! The offline rules parser, sentence level: which word order the instruction uses (a verb
//! first, a relation first, the object as the subject), the object to move, and the relations
//! joined by commas, "and" or repeated "and put it ..." clauses. Deterministic and table-driven
//! (`lexicon`); the phrases themselves (relations, references, distances, picks) are read by
//! `phrase` (docs/guides/parsing.md).

use lingo_core::Predicate;

use super::lexicon::{
    ADVERBS, ARTICLES, CLOSINGS, CONJUNCTIONS, COPULAS, FILLERS, MANNER, OPENINGS, PRONOUNS,
    PURPOSE, ROBOT, SELF_MOTION_VERBS, UNSUPPORTED, VERBS, relation_phrases,
};
use super::phrase::possessives;
use super::words::tokenize;
use super::{Parse, ParseError, Pick, Relation};

/// The rules parser; stateless, so one value serves every instruction.
#[derive(Clone, Copy, Debug, Default)]
pub struct RulesParser;

impl RulesParser {
    /// The parser's name as the command line spells it.
    pub const NAME: &'static str = "rules";

    /// Parses one instruction: every word read, or an error that names what was not.
    pub fn parse(&self, instruction: &str) -> Result<Parse, ParseError> {
        let tokens = possessives(tokenize(instruction));
        let parse = Reader::new(&tokens).instruction()?;
        match self_reference(&parse) {
            Some(phrase) => Err(ParseError::SelfReference { phrase }),
            None => Ok(parse),
        }
    }
}

/// The first reference that names the object being moved ("put the red apple left of the red
/// apple"): the same words as the source, plural endings aside. The robot has no such reference.
pub(crate) fn self_reference(parse: &Parse) -> Option<String> {
    if parse.source == super::lexicon::ROBOT {
        return None;
    }
    let words = |s: &str| -> Vec<String> { s.split_whitespace().map(str::to_string).collect() };
    let source = words(&parse.source);
    parse
        .target
        .iter()
        .flat_map(|r| std::iter::once(&r.reference).chain(r.and.as_ref()))
        .find(|r| super::words::same_phrase(&words(r), &source))
        .cloned()
}

/// Whether the tokens end with the given words.
fn ends_with(tokens: &[String], words: &[&str]) -> bool {
    words.len() <= tokens.len()
        && tokens[tokens.len() - words.len()..].iter().zip(words).all(|(t, w)| t == w)
}

/// What follows a separator.
pub(super) enum Next {
    /// A relation phrase.
    Relation,
    /// Another reference for the previous relation's predicate ("far from the ring and the
    /// bowl").
    SharedPredicate,
}

/// A cursor over the tokens of one instruction.
pub(super) struct Reader<'a> {
    pub(super) t: &'a [String],
    /// The instruction as normalised words, for error messages.
    pub(super) text: String,
    pub(super) i: usize,
    /// The last reference read, which "it" after a relation names ("left of the bowl and
    /// behind it").
    pub(super) last_reference: Option<(String, Option<Pick>)>,
    /// Where the object phrase after the verb started, for the error when no relation follows.
    pub(super) source_start: usize,
}

impl<'a> Reader<'a> {
    fn new(t: &'a [String]) -> Self {
        Reader { t, text: t.join(" "), i: 0, last_reference: None, source_start: 0 }
    }

    pub(super) fn word(&self, i: usize) -> Option<&str> {
        self.t.get(i).map(String::as_str)
    }

    /// Whether the tokens at `i` are `words`.
    pub(super) fn words_at(&self, i: usize, words: &[&str]) -> bool {
        words.iter().enumerate().all(|(k, w)| self.word(i + k) == Some(w))
    }

    /// The length of the first of `phrases` at token `i`, or 0.
    pub(super) fn phrase_at(&self, i: usize, phrases: &[&[&str]]) -> usize {
        phrases.iter().find(|p| self.words_at(i, p)).map_or(0, |p| p.len())
    }

    /// The longest relation phrase starting at token `i`: (predicate, number of tokens).
    pub(super) fn relation_at(&self, i: usize) -> Option<(Predicate, usize)> {
        let rest = self.t.get(i..)?;
        relation_phrases()
            .iter()
            .find(|(words, _)| {
                words.len() <= rest.len() && words.iter().zip(rest).all(|(w, t)| w == t)
            })
            .map(|(words, p)| (*p, words.len()))
    }

    pub(super) fn is_verb(&self, i: usize) -> bool {
        self.word(i).is_some_and(|w| VERBS.contains(&w))
    }

    pub(super) fn is_article(&self, i: usize) -> bool {
        self.word(i).is_some_and(|w| ARTICLES.contains(&w))
    }

    fn skip_fillers(&mut self) {
        while self.word(self.i).is_some_and(|w| FILLERS.contains(&w) || MANNER.contains(&w)) {
            self.i += 1;
        }
    }

    /// The whole instruction, in any of its word orders.
    fn instruction(mut self) -> Result<Parse, ParseError> {
        self.trim();
        if let Some(w) = self.t.iter().find(|w| UNSUPPORTED.contains(&w.as_str())) {
            return Err(ParseError::Unsupported { word: w.clone() });
        }
        if self.i >= self.t.len() {
            return Err(ParseError::Empty);
        }
        if self.clause_starts_relation(self.i) {
            return self.relation_first();
        }
        if self.is_verb(self.i) || self.words_at(self.i, &["pick", "up"]) {
            let (action, source, source_pick) = self.verb_clause()?;
            let target = self.relations(&source)?;
            return Ok(Parse { action, source, source_pick, target });
        }
        self.subject_first()
    }

    /// Drops the closings from the end and the openings from the front (the words the parser
    /// reads as politeness and nothing else).
    fn trim(&mut self) {
        while let Some(c) = CLOSINGS.iter().find(|c| ends_with(self.t, c)) {
            self.t = &self.t[..self.t.len() - c.len()];
        }
        while let Some(o) = OPENINGS.iter().find(|o| {
            o.len() <= self.t.len() - self.i && o.iter().zip(&self.t[self.i..]).all(|(a, b)| a == b)
        }) {
            self.i += o.len();
        }
        // A manner adverb may open the instruction ("carefully put ...").
        while self.word(self.i).is_some_and(|w| MANNER.contains(&w)) {
            self.i += 1;
        }
    }

    /// "VERB [source]": the action, the object to move and how it is picked. "pick up X and
    /// put it ..." names the object with "pick up" and the action with the second verb. A
    /// self-motion verb without an object moves the robot.
    fn verb_clause(&mut self) -> Result<(String, String, Option<Pick>), ParseError> {
        let mut action = self.t[self.i].clone();
        self.i += 1;
        let picked_up = action == "pick" && self.word(self.i) == Some("up");
        if picked_up {
            self.i += 1;
        }
        while self.word(self.i).is_some_and(|w| MANNER.contains(&w)) {
            self.i += 1;
        }
        let (mut source, mut pick) = self.source()?;
        if picked_up {
            // "... and put it left of the plate": the second verb is the action.
            if self.word(self.i) == Some("and") && self.is_verb(self.i + 1) {
                action = self.t[self.i + 1].clone();
                self.i += 2;
                let (again, again_pick) = self.source()?;
                if !again.is_empty() && !PRONOUNS.contains(&again.as_str()) && again != source {
                    return Err(ParseError::TwoSources { first: source, second: again });
                }
                pick = pick.or(again_pick);
            } else {
                return Err(self.unread(self.i));
            }
        }
        self.purpose()?;
        if source.is_empty() || PRONOUNS.contains(&source.as_str()) {
            if !SELF_MOTION_VERBS.contains(&action.as_str()) {
                return Err(ParseError::NoSource { instruction: self.text.clone() });
            }
            source = ROBOT.to_string();
        }
        Ok((action, source, pick))
    }

    /// A purpose clause after the object: "so that it sits", "so it is", "such that it ends up"
    /// before the relations. Read and left out: the relations that follow are the instruction's.
    fn purpose(&mut self) -> Result<(), ParseError> {
        let n = self.phrase_at(self.i, &PURPOSE);
        if n == 0 {
            return Ok(());
        }
        let mut k = self.i + n;
        match self.word(k) {
            Some("it's" | "they're") => k += 1,
            Some("it" | "they") => {
                k += 1;
                let c = self.phrase_at(k, &COPULAS);
                if c == 0 {
                    return Err(self.unread(self.i));
                }
                k += c;
            }
            _ => return Err(self.unread(self.i)),
        }
        self.i = k;
        Ok(())
    }

    /// "RELATIONS, VERB SOURCE [RELATIONS]": "Next to the plate, set the cup down".
    fn relation_first(&mut self) -> Result<Parse, ParseError> {
        let mut target = vec![self.relation()?];
        loop {
            let comma = self.word(self.i) == Some(",");
            if comma && self.is_verb(self.i + 1) {
                self.i += 1;
                break;
            }
            if self.i >= self.t.len() {
                return Err(ParseError::NoAction { word: self.text.clone() });
            }
            match self.separator("")? {
                Next::Relation => target.push(self.relation()?),
                Next::SharedPredicate => {
                    let predicate = target[target.len() - 1].predicate;
                    target.push(self.shared(predicate)?);
                }
            }
        }
        let (action, source, source_pick) = self.verb_clause()?;
        if self.i < self.t.len() {
            target.extend(self.relations(&source)?);
        }
        Ok(Parse { action, source, source_pick, target })
    }

    /// "SOURCE COPULA RELATIONS": "the cup belongs next to the plate", "the mug should go left
    /// of the tray". The copula is the action.
    fn subject_first(&mut self) -> Result<Parse, ParseError> {
        let start = self.i;
        let Some(at) = (self.i..self.t.len()).find(|&k| self.phrase_at(k, &COPULAS) > 0) else {
            return Err(ParseError::NoAction {
                word: self.word(self.i).unwrap_or_default().to_string(),
            });
        };
        let (source, source_pick) = self.name_phrase(start, at)?;
        if source.is_empty() {
            return Err(ParseError::NoAction { word: self.t[at].clone() });
        }
        let n = self.phrase_at(at, &COPULAS);
        let action = self.t[at..at + n].join(" ");
        self.i = at + n;
        let target = self.relations(&source)?;
        Ok(Parse { action, source, source_pick, target })
    }

    /// The first relation and every one joined to it, to the end of the instruction.
    fn relations(&mut self, source: &str) -> Result<Vec<Relation>, ParseError> {
        self.skip_fillers();
        if self.i >= self.t.len() {
            return Err(self.no_relation(self.source_start));
        }
        let mut target: Vec<Relation> = vec![self.relation()?];
        loop {
            // A manner adverb after a reference ("next to the plate quickly") is read and left
            // out.
            while self.word(self.i).is_some_and(|w| MANNER.contains(&w)) {
                self.i += 1;
            }
            if self.i >= self.t.len() {
                break;
            }
            let next = match self.separator(source)? {
                Next::Relation => self.relation()?,
                Next::SharedPredicate => {
                    // The loop always holds at least the first relation.
                    let predicate = target[target.len() - 1].predicate;
                    self.shared(predicate)?
                }
            };
            target.push(next);
        }
        Ok(target)
    }

    /// The length of the conjunction other than "and" ("but", "as well as") at token `i`, or 0.
    pub(super) fn conjunction_at(&self, i: usize) -> usize {
        self.phrase_at(i, &CONJUNCTIONS)
    }

    /// Whether a relation phrase (maybe after adverbs or a distance) or a verb starts at `i`.
    pub(super) fn clause_starts(&self, i: usize) -> bool {
        self.clause_starts_relation(i) || self.is_verb(i)
    }

    /// Whether adverbs start at token `i` and a relation phrase follows them.
    pub(super) fn adverbs_then_relation(&self, i: usize) -> bool {
        let mut k = i;
        while self.word(k).is_some_and(|w| ADVERBS.contains(&w)) {
            k += 1;
        }
        k > i && self.relation_at(k).is_some()
    }

    /// Reads what joins two relations: a comma, "and", "but", "then", "now", "also", and an
    /// optional repeated "put the X" whose object must be the first clause's. A comma or
    /// "and" followed by an article starts another reference for the same predicate.
    fn separator(&mut self, source: &str) -> Result<Next, ParseError> {
        let mut joined = false;
        if self.word(self.i) == Some(",") {
            self.i += 1;
            joined = true;
        }
        if self.word(self.i) == Some("and") {
            self.i += 1;
            joined = true;
        } else if self.conjunction_at(self.i) > 0 {
            // "as well as the bowl" shares the predicate; "but the bowl" is read as an error.
            joined = self.word(self.i) != Some("but");
            self.i += self.conjunction_at(self.i);
        }
        self.skip_fillers();
        if self.clause_starts_relation(self.i) {
            return Ok(Next::Relation);
        }
        if self.is_verb(self.i) {
            self.i += 1;
            let (again, _) = self.source()?;
            if !again.is_empty() && !PRONOUNS.contains(&again.as_str()) && again != source {
                return Err(ParseError::TwoSources { first: source.to_string(), second: again });
            }
            self.purpose()?;
            return Ok(Next::Relation);
        }
        if joined && self.is_article(self.i) {
            return Ok(Next::SharedPredicate);
        }
        Err(self.unread(self.i))
    }

    /// The error for an unreadable part starting at `start`, up to the next comma.
    pub(super) fn unread(&self, start: usize) -> ParseError {
        let end =
            (start..self.t.len()).find(|&k| k > start && self.t[k] == ",").unwrap_or(self.t.len());
        ParseError::UnreadRelation { part: self.t[start.min(end)..end].join(" ") }
    }

    /// No relation phrase after the verb: when an "of" shows where one was meant ("the
    /// blorp of the ring"), the error names that part, otherwise the whole instruction.
    pub(super) fn no_relation(&self, start: usize) -> ParseError {
        let Some(of) = (start + 1..self.t.len()).find(|&k| self.t[k] == "of") else {
            return ParseError::NoRelation { instruction: self.text.clone() };
        };
        let mut from = of - 1;
        while from > start + 1
            && matches!(self.t[from - 1].as_str(), "the" | "a" | "an" | "to" | "at" | "on" | "in")
        {
            from -= 1;
        }
        ParseError::UnreadRelation { part: self.t[from..].join(" ") }
    }
}

#[cfg(test)]
mod tests;
