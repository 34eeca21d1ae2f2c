//! The lexicon as label matching reads and uses it: which words can name which, made from
//! WordNet 3.0 (issue 13 item 2) and compiled in from models/lexicon.tsv. Label
//! matching by cosine alone cannot tell "scarlet crate" for "red box" from "blue box" for "red
//! box" (the shared noun dominates both phrase vectors); the lexicon says outright that scarlet
//! is a kind of red and a crate a kind of box, and that blue is neither.
//!
//! # What it holds
//! For every word (or compound of up to [`MAX_KEY_WORDS`] words) of the retrofit's domain
//! (colours, shapes, solids, containers, tableware, furniture, coverings, devices, toys, and the
//! colour adjectives), the words it can name, each with its depth: 0 for a synonym, 1 to
//! [`MAX_DEPTH`] for a hypernym that many steps up ("crimson" names "red" at depth 1). The rules
//! that read it out of WordNet and the XKCD colour survey's names are lingo-wordtools' (its
//! `lexicon` module, run by `lingo encoders lexicon`); this module only reads the file they
//! write and matches phrases to labels with it, which is all the runtime needs.
//!
//! # File format (`models/lexicon.tsv`, compiled in)
//! UTF-8 text. Lines starting with `#` are comments (the provenance: the WordNet files' sha256,
//! the roots, the depth). Every other line is `key TAB name:depth,name:depth,...`: keys lower
//! case, single spaces between words, strictly ascending (byte order), no key twice; a key's
//! names strictly ascending by (depth, name), each depth 0 to [`MAX_DEPTH`], the key itself
//! never listed. Any other line is an error naming the line. `lingo encoders lexicon` writes
//! it, deterministically; `scripts/check-words.sh` rebuilds it in CI and compares the bytes.
//!
//! # Matching a phrase to a label ([`Lexicon::cover`])
//! Both are split into units: lower case, whitespace-separated words, the articles "the", "a"
//! and "an" dropped, and the longest run of up to three words that is a key taken as one unit
//! ("mobile phone"); a text with such a compound is also read as its plain words ("black box"
//! is WordNet's flight recorder, and a box that is black), and the cheapest cover over the
//! readings wins (the compound reading on a tie). The phrase covers the label when its units
//! pair one to one with the label's units, the last unit (the head noun) with the last, each
//! pair linked: the same word; the phrase word
//! names the label word (`crimson` names `red` at depth 1: a kind of red); or the label word
//! names the phrase word (`vessel` for `bowl`: the phrase is more general). The cover's cost ranks matches: 0 for the
//! same word, 1 for a synonym, 1 + depth for a kind of the label word, 3 + depth for a more
//! general word, summed over the pairs; the cheapest pairing is kept.

use std::collections::HashMap;
use std::fmt;
use std::sync::OnceLock;

use serde::Serialize;

use crate::words::MAX_KEY_WORDS;

/// The most hypernym steps a name is reached by (the greatest depth the file may hold).
pub const MAX_DEPTH: u8 = 2;

/// The most units a phrase or label may have for a cover to be searched (pairings are tried
/// exhaustively: 5! = 120).
pub const MAX_UNITS: usize = 5;

/// The committed lexicon, compiled in.
const EMBEDDED: &str = include_str!("../../../models/lexicon.tsv");

/// Words never counted as units.
const ARTICLES: [&str; 3] = ["the", "a", "an"];

/// How a phrase word names a label word.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Naming {
    /// The same word.
    Same,
    /// Words of one WordNet synset ("grey" for "gray").
    Synonym,
    /// The phrase word is a kind of the label word, `depth` hypernym steps below it ("crimson"
    /// for "red").
    KindOf,
    /// The phrase word is more general, the label word `depth` steps below it ("vessel" for
    /// "bowl").
    MoreGeneral,
}

impl fmt::Display for Naming {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Naming::Same => "the same word",
            Naming::Synonym => "a synonym",
            Naming::KindOf => "a kind of it",
            Naming::MoreGeneral => "more general",
        })
    }
}

/// One pair of a cover.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Link {
    /// The phrase's unit.
    pub phrase: String,
    /// The label's unit.
    pub label: String,
    /// How they relate.
    pub relation: Naming,
    /// Hypernym steps between them (0 for the same word and synonyms).
    pub depth: u8,
}

impl Link {
    fn cost(&self) -> u32 {
        let d = u32::from(self.depth);
        match self.relation {
            Naming::Same => 0,
            Naming::Synonym => 1,
            Naming::KindOf => 1 + d,
            Naming::MoreGeneral => 3 + d,
        }
    }
}

impl fmt::Display for Link {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.relation {
            Naming::Same => write!(f, "{:?}", self.label),
            _ => write!(f, "{:?} for {:?}: {}", self.phrase, self.label, self.relation),
        }
    }
}

/// A phrase's word-by-word cover of a label.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Cover {
    /// One link per label unit, in the label's order.
    pub links: Vec<Link>,
    /// The sum of the links' costs (lower is closer; 0 only for the same words), plus what
    /// the matcher adds for `unstated` words.
    pub cost: u32,
    /// The phrase's words that the label leaves unstated and that the cover therefore does not
    /// pair (lingo-runtime's colourless labels: "red cup" for a detector's "cup"); empty for a
    /// cover of every word.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub unstated: Vec<String>,
}

impl fmt::Display for Cover {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let parts: Vec<String> =
            self.links.iter().filter(|l| l.relation != Naming::Same).map(Link::to_string).collect();
        if parts.is_empty() {
            f.write_str("the same words")?;
        } else {
            write!(f, "lexicon: {}", parts.join("; "))?;
        }
        if !self.unstated.is_empty() {
            write!(f, "; {} not stated by the label", self.unstated.join(", "))?;
        }
        Ok(())
    }
}

/// The lexicon: key -> (name, depth) in ascending (depth, name) order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Lexicon {
    names: HashMap<String, Vec<(String, u8)>>,
    longest: usize,
}

/// Why a lexicon file was refused.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum LexiconError {
    /// A line breaks the file format (module docs, "File format").
    Line {
        /// The 1-based line number.
        line: usize,
        /// What is wrong with it.
        what: &'static str,
        /// The line as read.
        text: String,
    },
    /// The file has comments only, or nothing.
    Empty,
}

impl fmt::Display for LexiconError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Line { line, what, text } => write!(f, "lexicon line {line}: {what}: {text:?}"),
            Self::Empty => f.write_str("the lexicon has no entries"),
        }
    }
}

impl std::error::Error for LexiconError {}

/// A label's words as the lexicon's keys spell them: lower case; a parenthesised qualifier
/// dropped (LVIS's "tape_(sticky_cloth_or_paper)", Open Images' "Drill (Tool)": the head is
/// what people say); underscores, hyphens, slashes and other punctuation but the apostrophe as
/// spaces; a CamelCase word split at each lower-to-upper step ("TrafficLight"); single spaces.
/// The one spelling of a detector's class name for the lexicon's builder and for the
/// pipeline's label normalisation (which also makes plurals singular).
pub fn label_words(label: &str) -> String {
    let mut spaced = String::with_capacity(label.len() + 4);
    let mut prev_lower = false;
    let mut depth = 0usize;
    for c in label.chars() {
        match c {
            '(' => {
                depth += 1;
                spaced.push(' ');
                prev_lower = false;
                continue;
            }
            ')' if depth > 0 => {
                depth -= 1;
                spaced.push(' ');
                prev_lower = false;
                continue;
            }
            _ if depth > 0 => continue,
            _ => {}
        }
        if c.is_uppercase() && prev_lower {
            spaced.push(' ');
        }
        prev_lower = c.is_lowercase() || c.is_ascii_digit();
        if c.is_alphanumeric() || c == '\'' {
            spaced.extend(c.to_lowercase());
        } else {
            spaced.push(' ');
        }
    }
    let words = spaced.split_whitespace().collect::<Vec<_>>().join(" ");
    // An unclosed parenthesis qualifies nothing, nor does one around the whole label: their
    // text is kept as words.
    if (depth > 0 || words.is_empty()) && label.contains('(') {
        return label_words(&label.replace(['(', ')'], " "));
    }
    words
}

/// Whether `key` may be a key or a name of the lexicon file: one to [`MAX_KEY_WORDS`] non-empty
/// words joined by single spaces, of lower-case ASCII letters, digits, `-`, `'` and `.` only.
/// The reader refuses anything else, so the builder (lingo-wordtools) keeps only words that pass.
pub fn well_formed(key: &str) -> bool {
    !key.is_empty()
        && key.split(' ').all(|w| !w.is_empty())
        && key.split(' ').count() <= MAX_KEY_WORDS
        && key.chars().all(|c| {
            c == ' '
                || c == '-'
                || c == '\''
                || c == '.'
                || c.is_ascii_lowercase()
                || c.is_ascii_digit()
        })
}

impl Lexicon {
    /// The committed lexicon (models/lexicon.tsv), parsed once.
    pub fn embedded() -> &'static Lexicon {
        static LEXICON: OnceLock<Lexicon> = OnceLock::new();
        // The committed file is checked by this crate's tests and by CI's rebuild.
        LEXICON.get_or_init(|| Lexicon::parse(EMBEDDED).expect("models/lexicon.tsv is well formed"))
    }

    /// Parses a lexicon file strictly (any malformed line is an error naming it).
    pub fn parse(text: &str) -> Result<Self, LexiconError> {
        let mut names = HashMap::new();
        let mut last: Option<&str> = None;
        let mut longest = 1;
        for (i, line) in text.lines().enumerate() {
            if line.starts_with('#') {
                continue;
            }
            let bad = |what: &'static str| LexiconError::Line {
                line: i + 1,
                what,
                text: line.to_string(),
            };
            let (key, list) = line.split_once('\t').ok_or_else(|| bad("no tab"))?;
            if !well_formed(key) {
                return Err(bad("malformed key"));
            }
            if last.is_some_and(|l| l >= key) {
                return Err(bad("keys out of order or repeated"));
            }
            last = Some(key);
            let mut entries: Vec<(String, u8)> = Vec::new();
            for item in list.split(',') {
                let (name, depth) =
                    item.rsplit_once(':').ok_or_else(|| bad("a name without its depth"))?;
                let depth: u8 = depth.parse().map_err(|_| bad("a depth that is not a number"))?;
                if depth > MAX_DEPTH || !well_formed(name) || name == key {
                    return Err(bad("a bad name or depth"));
                }
                if entries.last().is_some_and(|(n, d)| (*d, n.as_str()) >= (depth, name)) {
                    return Err(bad("names out of order or repeated"));
                }
                entries.push((name.to_string(), depth));
            }
            longest = longest.max(key.split(' ').count());
            names.insert(key.to_string(), entries);
        }
        if names.is_empty() {
            return Err(LexiconError::Empty);
        }
        Ok(Lexicon { names, longest })
    }

    /// Writes entries (key -> names, keys ascending) in the file format, with `comments`
    /// first: the writer beside the reader, so that the format is defined in one place (the
    /// builder in lingo-wordtools makes the entries, `lingo encoders lexicon` writes them).
    pub fn format(comments: &[String], entries: &[Entry]) -> String {
        let mut out = String::new();
        for c in comments {
            out.push_str("# ");
            out.push_str(c);
            out.push('\n');
        }
        for (key, list) in entries {
            out.push_str(key);
            out.push('\t');
            let items: Vec<String> = list.iter().map(|(n, d)| format!("{n}:{d}")).collect();
            out.push_str(&items.join(","));
            out.push('\n');
        }
        out
    }

    /// Number of keys.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// Whether there are no keys (never, for a parsed lexicon).
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// Whether `word` (one unit) is a key of the lexicon: a word whose names it knows.
    pub fn knows(&self, word: &str) -> bool {
        self.names.contains_key(word)
    }

    /// The least depth at which `word` names `name` (0 for a synonym), if it does.
    pub fn names(&self, word: &str, name: &str) -> Option<u8> {
        self.names.get(word)?.iter().find(|(n, _)| n == name).map(|(_, d)| *d)
    }

    /// How phrase unit `p` relates to label unit `l`, if at all.
    pub fn link(&self, p: &str, l: &str) -> Option<Link> {
        let link = |relation, depth| {
            Some(Link { phrase: p.to_string(), label: l.to_string(), relation, depth })
        };
        if p == l {
            return link(Naming::Same, 0);
        }
        match (self.names(p, l), self.names(l, p)) {
            (Some(0), _) | (_, Some(0)) => link(Naming::Synonym, 0),
            (Some(d), _) => link(Naming::KindOf, d),
            (None, Some(d)) => link(Naming::MoreGeneral, d),
            (None, None) => None,
        }
    }

    /// `text` as units: lower-case words without articles, the longest key run as one unit.
    pub fn units(&self, text: &str) -> Vec<String> {
        let words = plain_words(text);
        let mut out = Vec::new();
        let mut i = 0;
        while i < words.len() {
            let n = (2..=self.longest.min(words.len() - i))
                .rev()
                .find(|&n| self.names.contains_key(&words[i..i + n].join(" ")))
                .unwrap_or(1);
            out.push(words[i..i + n].join(" "));
            i += n;
        }
        out
    }

    /// `text`'s readings: its [`Lexicon::units`], and, when a compound key took several words
    /// as one unit, its plain words too ("black box" is WordNet's flight recorder and also a
    /// box that is black).
    fn readings(&self, text: &str) -> Vec<Vec<String>> {
        let units = self.units(text);
        let words = plain_words(text);
        if words == units { vec![units] } else { vec![units, words] }
    }

    /// The cheapest word-by-word cover of `label` by `phrase`, if every unit of each pairs
    /// with a linked unit of the other, the last (the head noun) with the last, over both texts' readings ([`Lexicon::readings`]; the
    /// compound reading first, which wins a tie).
    pub fn cover(&self, phrase: &str, label: &str) -> Option<Cover> {
        let mut best: Option<Cover> = None;
        for p in self.readings(phrase) {
            for l in self.readings(label) {
                if let Some(c) = self.cover_units(&p, &l)
                    && best.as_ref().is_none_or(|b| c.cost < b.cost)
                {
                    best = Some(c);
                }
            }
        }
        best
    }

    /// The cheapest cover of the label's units `l` by the phrase's units `p`.
    fn cover_units(&self, p: &[String], l: &[String]) -> Option<Cover> {
        if p.len() != l.len() || p.is_empty() || p.len() > MAX_UNITS {
            return None;
        }
        // links[i][j]: label unit i with phrase unit j.
        let links: Vec<Vec<Option<Link>>> =
            l.iter().map(|lw| p.iter().map(|pw| self.link(pw, lw)).collect()).collect();
        let mut best: Option<(u32, Vec<usize>)> = None;
        let mut order: Vec<usize> = (0..p.len()).collect();
        let head = p.len() - 1;
        permute(&mut order, 0, &mut |perm| {
            // Head noun with head noun: "tote bag" pairs "bag" with "bag", never "tote" with
            // "bag" and "bag" with "duffel" (each linked, the pairing wrong).
            if perm[head] != head {
                return;
            }
            let mut cost = 0;
            for (i, &j) in perm.iter().enumerate() {
                match &links[i][j] {
                    Some(link) => cost += link.cost(),
                    None => return,
                }
            }
            if best.as_ref().is_none_or(|(c, _)| cost < *c) {
                best = Some((cost, perm.to_vec()));
            }
        });
        let (cost, perm) = best?;
        let links = perm
            .iter()
            .enumerate()
            .map(|(i, &j)| links[i][j].clone().expect("a linked pair"))
            .collect();
        Some(Cover { links, cost, unstated: Vec::new() })
    }
}

/// `text`'s lower-case words, the articles dropped: its units with no compound taken as one.
pub fn plain_words(text: &str) -> Vec<String> {
    text.to_lowercase()
        .split_whitespace()
        .filter(|w| !ARTICLES.contains(w))
        .map(str::to_string)
        .collect()
}

/// One key of the lexicon and the words it names, each with its depth.
pub type Entry = (String, Vec<(String, u8)>);

/// Calls `f` with every permutation of `v[k..]` (Heap-free recursive swaps; `v` is restored).
fn permute(v: &mut Vec<usize>, k: usize, f: &mut dyn FnMut(&[usize])) {
    if k == v.len() {
        f(v);
        return;
    }
    for i in k..v.len() {
        v.swap(k, i);
        permute(v, k + 1, f);
        v.swap(k, i);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = "# a test lexicon\n\
        bowl\tvessel:1,container:2\n\
        crimson\tred:1\n\
        grey\tgray:0\n\
        mobile phone\tcellphone:0,phone:2\n\
        scarlet\tred:0\n\
        vessel\tcontainer:1\n";

    #[test]
    fn label_words_spell_detector_class_names_as_keys() {
        for (label, words) in [
            ("Dining_Table", "dining table"),
            ("TrafficLight", "traffic light"),
            ("hair drier", "hair drier"),
            ("tape_(sticky_cloth_or_paper)", "tape"),
            ("Drill (Tool)", "drill"),
            ("Barrel/bucket", "barrel bucket"),
            ("Hot-air balloon", "hot air balloon"),
            ("(red cube)", "red cube"),
            ("cap (headwear", "cap headwear"),
            ("robin's egg", "robin's egg"),
            ("  ", ""),
        ] {
            assert_eq!(label_words(label), words, "{label:?}");
        }
    }

    #[test]
    fn strict_parse_names_the_line() {
        let bad = [
            ("b\tx:0\na\ty:0\n", "out of order"),
            ("a\tx:3\n", "bad name or depth"),
            ("a\tx\n", "without its depth"),
            ("a x\n", "no tab"),
            ("A\tx:0\n", "malformed key"),
            ("a\ty:1,x:1\n", "names out of order"),
            ("a\ta:1\n", "bad name or depth"),
            ("# only comments\n", "no entries"),
        ];
        for (text, what) in bad {
            let e = Lexicon::parse(text).unwrap_err().to_string();
            assert!(e.contains(what), "{text:?}: {e}");
        }
        let e = Lexicon::parse("# c\nb\tx:0\na\tx:0\n").unwrap_err();
        assert_eq!(
            e,
            LexiconError::Line {
                line: 3,
                what: "keys out of order or repeated",
                text: "a\tx:0".into()
            }
        );
        assert_eq!(e.to_string(), "lexicon line 3: keys out of order or repeated: \"a\\tx:0\"");
        assert_eq!(Lexicon::parse("").unwrap_err(), LexiconError::Empty);
    }

    #[test]
    fn what_format_writes_parses_back() {
        let entries: Vec<Entry> = vec![
            ("bowl".into(), vec![("vessel".into(), 1), ("container".into(), 2)]),
            ("grey".into(), vec![("gray".into(), 0)]),
        ];
        let text = Lexicon::format(&["a comment".to_string()], &entries);
        assert_eq!(text, "# a comment\nbowl\tvessel:1,container:2\ngrey\tgray:0\n");
        let lex = Lexicon::parse(&text).unwrap();
        assert_eq!(
            (lex.len(), lex.names("bowl", "container"), lex.names("grey", "gray")),
            (2, Some(2), Some(0))
        );
        assert!(well_formed("mobile phone") && !well_formed("Mobile") && !well_formed("a  b"));
    }

    fn small() -> Lexicon {
        Lexicon::parse(SMALL).unwrap()
    }

    #[test]
    fn covers_pair_every_unit_and_rank_by_cost() {
        let lex = small();
        let c = lex.cover("the scarlet bowl", "red bowl").unwrap();
        assert_eq!(
            (c.cost, c.links[0].relation, c.links[1].relation),
            (1, Naming::Synonym, Naming::Same)
        );
        assert_eq!(lex.cover("crimson bowl", "red bowl").unwrap().cost, 2);
        let general = lex.cover("red vessel", "red bowl").unwrap();
        assert_eq!((general.links[1].relation, general.cost), (Naming::MoreGeneral, 4));
        assert_eq!(lex.cover("blue bowl", "red bowl"), None);
        assert_eq!(lex.cover("red", "red bowl"), None, "every label unit needs a partner");
        assert_eq!(lex.cover("red bowl cup", "red bowl"), None, "and every phrase unit");
        assert_eq!(
            lex.cover("grey scarlet bowl", "red gray bowl").unwrap().cost,
            2,
            "modifiers in any order"
        );
        assert_eq!(lex.cover("bowl scarlet", "red bowl"), None, "the head with the head");
        assert_eq!(lex.units("A Mobile Phone"), ["mobile phone"]);
        assert_eq!(lex.cover("grey mobile phone", "gray phone").unwrap().cost, 4);
        assert_eq!(lex.cover("red bowl", "red bowl").unwrap().to_string(), "the same words");
        assert_eq!(
            lex.cover("crimson bowl", "red bowl").unwrap().to_string(),
            "lexicon: \"crimson\" for \"red\": a kind of it"
        );
    }

    #[test]
    fn the_committed_lexicon_parses_and_knows_the_suite_colours() {
        let lex = Lexicon::embedded();
        assert!(lex.len() > 1000);
        assert!(lex.cover("scarlet crate", "red box").is_some());
        assert!(lex.cover("blue box", "red box").is_none());
        assert!(lex.cover("red cube", "red box").is_none());
        // Colour modifiers and artifacts outside the domain.
        assert!(lex.cover("coal bowl", "black bowl").is_some());
        assert!(lex.cover("cobalt cube", "blue cube").is_some());
        assert!(lex.cover("hoop", "ring").is_some());
        assert_eq!(
            lex.cover("scarlet hexahedron", "red cube").map(|c| c.links[1].relation),
            Some(Naming::MoreGeneral)
        );
        assert!(lex.cover("jet cup", "green cup").is_none(), "no slang synsets");
        assert!(lex.cover("yellow bowl", "red bowl").is_none(), "colours stay apart");
        // Basic colours borrow nothing from the hues between them ("blue green", "orange red",
        // "yellow green"); other modifiers still do.
        assert!(lex.cover("blue hat", "green hat").is_none());
        assert!(lex.cover("orange sofa", "red sofa").is_none());
        assert!(lex.cover("yellow cup", "green cup").is_none());
        assert!(lex.cover("olive hat", "green hat").is_some());
    }
}
