//! The lexicon's builder: which words can name which, read from WordNet 3.0 (issue 13 item 2)
//! and the XKCD colour survey's names, as `lingo encoders lexicon` writes models/lexicon.tsv.
//! Label matching by cosine alone cannot tell "scarlet crate" for "red box" from "blue box"
//! for "red box" (the shared noun dominates both phrase vectors); the lexicon says outright
//! that scarlet is a kind of red and a crate a kind of box, and that blue is neither.
//!
//! The file's format, its reader and the matching that uses it at serve time are
//! lingo-encoders' (`lingo_encoders::lexicon`); this module only makes the entries, which
//! [`Lexicon::format`](lingo_encoders::Lexicon::format) writes. The build is deterministic, so
//! `scripts/check-words.sh` rebuilds the committed file in CI and compares the bytes.
//!
//! # What it holds
//! For every word (or compound of up to
//! [`MAX_KEY_WORDS`](lingo_encoders::MAX_KEY_WORDS) words) of the retrofit's domain
//! ([`crate::retrofit::domain`]: colours, shapes, solids, containers, tableware, furniture,
//! coverings, devices, toys, and the colour adjectives), the words it can name: the words of its
//! own synsets at depth 0 and the words of their hypernyms up to [`MAX_DEPTH`] steps up, each at
//! the least depth it is reached, the hypernyms kept inside the domain (so nothing reaches
//! "artifact" or "visual property"). Adjective satellites name their own synset's words only:
//! the similar-to link goes to a head such as "chromatic", which would make every colour name
//! every other. Six more rules, each measured (models/static-encoder.md):
//! - **Compound heads.** A noun compound is a kind of its last word, so every word of its
//!   synset names that word one step up: "cube" names "hexahedron" through {cube, regular
//!   hexahedron}.
//! - **Colour modifiers.** A two-part colour compound whose second part is a colour noun
//!   ("cobalt blue", "olive green", "coal-black", "sky-blue") lends its first word the colours
//!   the compound names, at least one step down: "cobalt" names "blue", "coal" names "black".
//!   A basic colour term ([`BASIC_COLOURS`]) borrows nothing: "blue green" is a hue between two
//!   of them, not a green that is blue.
//! - **Colour names** (`colour_names.rs`). The XKCD colour survey's two-word names
//!   (models/xkcd-colour-names.txt, CC0) do the same, above all for words WordNet gives no
//!   colour: a first word that names a physical thing and starts names of one basic colour
//!   only names it one step up ("sunflower yellow": "sunflower" names "yellow"; "mustard"
//!   starts yellow, brown and green names and names none; "clear blue" lends "clear", a
//!   describing word, nothing; "water" of "water bottle", a word that says what an object
//!   holds, nothing either).
//! - **Artifacts outside the domain.** An artifact synset outside the domain that holds a
//!   domain word adds its words as that word's synonyms at depth 0 ("hoop" for the shape
//!   "ring", through {hoop, ring}). Other synsets are left out: they bring slang and people
//!   ({jet, green} as a drug, {jade, nag}). Such a synset's compounds name their heads, as
//!   above ("cellphone" names "phone" through {cellphone, mobile phone}), and the words of its
//!   direct hyponyms name its words one step up ("dice" names "cube" through {die, dice}
//!   below {cube, square block}); neither for a word of the domain, whose own sense wins
//!   ("bowl" of {bowling ball, bowl} names no ball).
//! - **Colour adjectives.** The satellites of "chromatic" and "achromatic" ("aureate / gilded
//!   / gilt / gold / golden", "lavender / lilac", "snow-white / snowy"), which the domain
//!   leaves out (their heads are values of "hue", not of a colour noun): their words name each
//!   other, and what a colour noun among them names through WordNet's own links ("golden"
//!   names "yellow" through the colour "gold", "lilac" "purple" through "lavender"); a
//!   hyphenated word ending in a colour makes the synset's words, and its own first part when
//!   that is no colour word, name that colour one step up ("snow-white": "snowy" and "snow"
//!   name "white").
//! - **Definitions** (read last, in `definitions.rs`). An adjective derivationally related to a
//!   shape or solid of the domain names it one step up, for every word of its synset
//!   ("cuboid" names "cube"); a physical thing whose gloss's head phrase holds such an
//!   adjective, an "X-shaped" of such a shape ("donut": "a small ring-shaped friedcake"), or
//!   exactly one colour word names that shape or colour two steps up ("column",
//!   "a vertical cylindrical structure", names "cylinder"; "lime", "the green acidic fruit",
//!   names "green"), except that a colour word keeps its own colours.
//! - **Detector classes** (read last, in `detectors.rs`). The class names that COCO, LVIS,
//!   Objects365 and Open Images detectors print (models/detector-classes.tsv) are synonyms of
//!   the everyday names their datasets give them and of their WordNet synset's words
//!   ("frying_pan": "frypan", "skillet"; "hair drier": "hair dryer", "blow dryer",
//!   "hairdryer"), for keys no earlier rule made.

use std::collections::{BTreeMap, HashSet};

use lingo_encoders::lexicon::{Entry, MAX_DEPTH, well_formed};

use crate::retrofit::{Domain, domain};
use crate::wordnet::{Pointer, SenseError, WordNet};

mod colour_names;
mod definitions;
pub mod detectors;

/// The basic colour terms of English (Berlin and Kay, *Basic Color Terms*, 1969), with the
/// spelling "grey". None is a kind of another, so none borrows a colour from a compound it
/// starts: "blue green" (WordNet's {bluish green, blue-green, cyan, teal}) is a hue between two
/// basic colours, and makes "blue" name no green, while "olive green" still makes "olive" a
/// green.
pub const BASIC_COLOURS: [&str; 12] = [
    "black", "white", "red", "green", "yellow", "blue", "brown", "purple", "pink", "orange",
    "gray", "grey",
];

/// What words name, as built: per word, each name at its least depth.
type Names<'w> = BTreeMap<&'w str, BTreeMap<&'w str, u8>>;

/// Builds the lexicon's entries from `wn` for the domain below `roots` (see the module
/// documentation), keys ascending; deterministic.
pub fn build(wn: &WordNet, roots: &[String]) -> Result<Vec<Entry>, SenseError> {
    let d = domain(wn, roots)?;
    // The detectors' classes, before the names that borrow their keys.
    let detector_groups = detectors::groups(wn);
    let mut names = hypernym_names(wn, &d);
    let mut colour_word = HashSet::new();
    for s in wn.below(wn.sense("color.n.01")?) {
        colour_word.extend(wn.synsets[s].words.iter().map(String::as_str));
    }
    // What the domain's words name through WordNet's own links, before the rules below
    // infer more: the colour adjectives borrow from these only.
    let linked = names.clone();
    // Compound heads: a noun compound is a kind of its last word ("regular hexahedron" is a
    // hexahedron), so every word of its synset names that word one step up ("cube" names
    // "hexahedron" through {cube, regular hexahedron}).
    for &s in &d.synsets {
        let synset = &wn.synsets[s];
        if synset.pos != crate::wordnet::Pos::Noun {
            continue;
        }
        compound_heads(&synset.words, |_| false, &mut names);
    }
    colour_modifiers(&colour_word, &mut names);
    let artifact: HashSet<usize> = wn.below(wn.sense("artifact.n.01")?).into_iter().collect();
    artifact_names(wn, &d, &artifact, &mut names);
    // The XKCD colour survey's two-word names lend their first words colours as the colour
    // modifiers do ("sunflower yellow": "sunflower" names "yellow"), after the artifacts, so
    // that such a word brings no artifact synset of its own ("hospital" of "hospital green").
    colour_names::lend(wn, |s| d.in_domain[s] && artifact.contains(&s), &mut names)?;
    // Last, after the colour modifiers (which would read "golden-brown" as "golden" naming
    // brown) and the artifacts (whose words are those of the domain before this rule).
    colour_adjectives(wn, &colour_word, &linked, &mut names)?;
    // Then the definitions: shape adjectives and what glosses say of things.
    definitions::described(wn, roots, &colour_word, &mut names)?;
    // Last, the detectors' class names, which only new keys take and which inherit what the
    // known keys of their group name.
    detectors::name_classes(&detector_groups, &mut names);
    Ok(names
        .into_iter()
        .filter(|(_, list)| !list.is_empty())
        .map(|(key, list)| {
            let mut list: Vec<(String, u8)> =
                list.into_iter().map(|(n, d)| (n.to_string(), d)).collect();
            list.sort_by(|a, b| (a.1, &a.0).cmp(&(b.1, &b.0)));
            (key.to_string(), list)
        })
        .collect())
}

/// What each well-formed word of the domain names through WordNet's links: the words of its
/// synset's hypernyms inside the domain, up to [`MAX_DEPTH`] steps up, each at its least depth
/// (every word has an entry, empty where it names nothing).
fn hypernym_names<'w>(wn: &'w WordNet, d: &Domain) -> Names<'w> {
    let mut names = Names::new();
    for &s in &d.synsets {
        // The synset and its hypernyms inside the domain, each at its least depth.
        let mut reach = vec![(s, 0u8)];
        let mut seen = HashSet::from([s]);
        let mut frontier = vec![s];
        for depth in 1..=MAX_DEPTH {
            let mut next = Vec::new();
            for &x in &frontier {
                for &(r, t) in &wn.synsets[x].pointers {
                    if r == Pointer::Hypernym && d.in_domain[t] && seen.insert(t) {
                        next.push(t);
                        reach.push((t, depth));
                    }
                }
            }
            frontier = next;
        }
        for w in wn.synsets[s].words.iter().filter(|w| well_formed(w)) {
            names.entry(w.as_str()).or_default();
            for &(t, depth) in &reach {
                for n in wn.synsets[t].words.iter().filter(|n| well_formed(n) && *n != w) {
                    offer(&mut names, w, n, depth);
                }
            }
        }
    }
    names
}

/// Colour modifiers: a two-part colour compound ("cobalt blue", "coal-black") whose head is a
/// colour noun lends its first word the names of that head ("cobalt" names "blue"), at least
/// one step down (the modifier is a kind of the colour, not the colour itself).
fn colour_modifiers<'w>(colour_word: &HashSet<&'w str>, names: &mut Names<'w>) {
    let mut lent: Vec<(&str, &str, u8)> = Vec::new();
    for (&key, list) in names.iter() {
        let parts: Vec<&str> = key.split([' ', '-']).collect();
        if let [w, x] = parts[..]
            && colour_word.contains(x)
            && well_formed(w)
            && w != x
            && !BASIC_COLOURS.contains(&w)
            && let Some(&d) = list.get(x)
        {
            for (&n, &dn) in list.iter().filter(|(n, _)| colour_word.contains(*n) && **n != w) {
                lent.push((w, n, dn.max(d).max(1)));
            }
        }
    }
    for (w, n, d) in lent {
        offer(names, w, n, d);
    }
}

/// Artifacts outside the domain that hold a domain word: their words are synonyms of it
/// ({hoop, ring}). Other synsets are left out: they bring slang and people ({jet, green} as a
/// drug, {jade, nag}).
fn artifact_names<'w>(
    wn: &'w WordNet,
    d: &Domain,
    artifact: &HashSet<usize>,
    names: &mut Names<'w>,
) {
    let domain_words: HashSet<&str> = names.keys().copied().collect();
    for (s, synset) in wn.synsets.iter().enumerate() {
        if d.in_domain[s]
            || !artifact.contains(&s)
            || !synset.words.iter().any(|w| domain_words.contains(w.as_str()))
        {
            continue;
        }
        for w in synset.words.iter().filter(|w| well_formed(w)) {
            let entry = names.entry(w.as_str()).or_default();
            for n in synset.words.iter().filter(|n| well_formed(n) && *n != w) {
                entry.insert(n.as_str(), 0);
            }
        }
        // Their compound heads, as for the domain's nouns ({cellphone, mobile phone} makes
        // "cellphone" name "phone"), but not for the domain's words, whose own sense wins
        // ("bowl" of {bowling ball, bowl} names no ball).
        compound_heads(&synset.words, |w| domain_words.contains(w), names);
        // Their direct hyponyms are kinds of them ({die, dice} below {cube, square block}),
        // except a hyponym holding a domain word: that is another sense of the word.
        for &(r, t) in &synset.pointers {
            let kind = &wn.synsets[t].words;
            if r != Pointer::Hyponym || kind.iter().any(|w| domain_words.contains(w.as_str())) {
                continue;
            }
            for w in kind.iter().filter(|w| well_formed(w)) {
                for n in synset.words.iter().filter(|n| well_formed(n) && *n != w) {
                    offer(names, w, n, 1);
                }
            }
        }
    }
}

/// Records that `word` names `name` at `depth`, unless it does at a lesser depth already.
fn offer<'w>(
    names: &mut BTreeMap<&'w str, BTreeMap<&'w str, u8>>,
    word: &'w str,
    name: &'w str,
    depth: u8,
) {
    least(names.entry(word).or_default(), name, depth);
}

/// Keeps the least depth of `name` in `list`.
fn least<'w>(list: &mut BTreeMap<&'w str, u8>, name: &'w str, depth: u8) {
    let e = list.entry(name).or_insert(depth);
    *e = (*e).min(depth);
}

/// The compound-head rule for one synset's `words`: every word names the last word of each
/// compound among them one step up, except the words `skip` keeps out.
fn compound_heads<'w>(
    words: &'w [String],
    skip: impl Fn(&str) -> bool,
    names: &mut BTreeMap<&'w str, BTreeMap<&'w str, u8>>,
) {
    for head in
        words.iter().filter_map(|w| w.rsplit_once(' ').map(|(_, h)| h)).filter(|h| well_formed(h))
    {
        for w in words.iter().filter(|w| well_formed(w) && w.as_str() != head && !skip(w)) {
            offer(names, w, head, 1);
        }
    }
}

/// The colour adjectives: the satellites of "chromatic" and "achromatic" ("aureate / gilded /
/// gilt / gold / golden", "lavender / lilac / lilac-colored", "snow-white / snowy"). The
/// domain leaves them out: their heads are values of "hue", not of a colour noun. Their words
/// name each other (depth 0), and each colour noun of the synset lends them what WordNet's own
/// links make it name (not what the compound-head and modifier rules infer): "gold",
/// the colour, makes "golden" name "yellow", and "lavender" makes "lilac" name "purple". A
/// hyphenated word ending in a colour noun is a kind of that colour, one step up: "snow-white"
/// makes "snowy" name "white", and its first part, when no colour word itself, too ("snow").
fn colour_adjectives<'w>(
    wn: &'w WordNet,
    colour_word: &HashSet<&'w str>,
    linked: &BTreeMap<&'w str, BTreeMap<&'w str, u8>>,
    names: &mut BTreeMap<&'w str, BTreeMap<&'w str, u8>>,
) -> Result<(), SenseError> {
    let mut adjective_words: HashSet<&str> = HashSet::new();
    let mut modifiers: Vec<(&str, &str)> = Vec::new();
    for head in ["chromatic.a.03", "achromatic.a.01"] {
        for &(r, s) in &wn.synsets[wn.sense(head)?].pointers {
            let synset = &wn.synsets[s];
            if r != Pointer::Similar || !synset.satellite {
                continue;
            }
            let words: Vec<&str> =
                synset.words.iter().map(String::as_str).filter(|w| well_formed(w)).collect();
            adjective_words.extend(words.iter().copied());
            // What the synset's colour nouns name, each at its least depth.
            let mut reach: BTreeMap<&str, u8> = BTreeMap::new();
            let mut reached = |n: &'w str, d: u8| {
                if d <= MAX_DEPTH && colour_word.contains(n) {
                    least(&mut reach, n, d);
                }
            };
            for &w in &words {
                if colour_word.contains(w) {
                    for (&n, &d) in linked.get(w).into_iter().flatten() {
                        reached(n, d);
                    }
                }
                if let Some((x, tail)) = w.rsplit_once('-')
                    && colour_word.contains(tail)
                {
                    reached(tail, 1);
                    for (&n, &d) in linked.get(tail).into_iter().flatten() {
                        reached(n, d + 1);
                    }
                    if well_formed(x) && !colour_word.contains(x) {
                        modifiers.push((x, tail));
                    }
                }
            }
            for &w in &words {
                for &n in words.iter().filter(|&&n| n != w) {
                    offer(names, w, n, 0);
                }
                for (&n, &d) in reach.iter().filter(|(n, _)| **n != w) {
                    offer(names, w, n, d);
                }
            }
        }
    }
    // The first part of "snow-white" is a kind of white, unless it is a colour word itself
    // ("rust" of "rust-red" has its own synset, {rust, rusty, rust-brown}).
    for (x, tail) in modifiers.into_iter().filter(|(x, _)| !adjective_words.contains(x)) {
        offer(names, x, tail, 1);
        for (&n, &d) in linked.get(tail).into_iter().flatten() {
            if d < MAX_DEPTH && colour_word.contains(n) {
                offer(names, x, n, d + 1);
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use lingo_encoders::Lexicon;
    use lingo_encoders::lexicon::Naming;

    #[test]
    fn colour_adjectives_and_artifact_kinds_and_heads_cover_the_issue_examples() {
        let lex = Lexicon::embedded();
        // Issue 13's examples: "golden block" for "yellow cube", "violet tin" for "purple can".
        assert!(lex.cover("golden block", "yellow cube").is_some());
        assert!(lex.cover("violet tin", "purple can").is_some());
        // "violet" is a synonym of the adjective "purple", only a kind of blue through the
        // compound {violet, reddish blue}: purple is the cheaper cover.
        let purple = lex.cover("violet cube", "purple cube").unwrap().cost;
        assert!(purple < lex.cover("violet cube", "blue cube").map_or(u32::MAX, |c| c.cost));
        assert!(lex.cover("lilac bowl", "purple bowl").is_some(), "through the colour lavender");
        assert!(
            lex.cover("snowy cup", "white cup").is_some()
                && lex.cover("snow cup", "white cup").is_some()
        );
        assert!(lex.cover("rust ring", "brown ring").is_some(), "{{rust, rusty, rust-brown}}");
        assert!(lex.cover("dice", "cube").is_some(), "{{die, dice}} below {{cube, square block}}");
        assert!(lex.cover("red cellphone", "red phone").is_some(), "{{cellphone, mobile phone}}");
        // The guards: another sense of a domain word, and inferred names not borrowed.
        assert!(lex.cover("bowl", "ball").is_none() && lex.cover("ball", "bowl").is_none());
        assert!(lex.cover("blue hat", "purple hat").is_none());
        assert!(
            lex.cover("golden cup", "brown cup").is_none(),
            "golden-brown lends golden nothing"
        );
    }

    #[test]
    fn definitions_name_shapes_and_colours_and_colour_words_keep_their_own() {
        let lex = Lexicon::embedded();
        // Shape adjectives through derivation, for every word of the synset.
        assert_eq!(lex.names("cuboid", "cube"), Some(1), "{{cubical, cuboid, ...}} and cube");
        assert_eq!(lex.names("cylindrical", "cylinder"), Some(1));
        // Described things, two steps up.
        assert_eq!(lex.names("column", "cylinder"), Some(2), "a vertical cylindrical structure");
        assert_eq!(lex.names("lime", "green"), Some(2), "the green acidic fruit");
        assert!(
            lex.cover("lime ring", "green ring").is_some()
                && lex.cover("green column", "green cylinder").is_some()
        );
        // Colour words keep their own colours: no yellow from "round yellow to orange fruit".
        // Nor, as a basic colour term, from the hue "orange yellow".
        assert_eq!(lex.names("orange", "yellow"), None);
        assert_eq!(lex.names("olive", "yellow"), None);
        assert_eq!(lex.names("donut", "ring"), Some(2), "a small ring-shaped friedcake");
        // A compound key is also read as its words: {black box} is a flight recorder, and
        // "black crate" is still a kind of black box.
        assert_eq!(lex.units("black box"), ["black box"]);
        let c = lex.cover("black crate", "black box").unwrap();
        assert_eq!((c.links.len(), c.links[1].relation), (2, Naming::KindOf));
        assert_eq!(lex.cover("black box", "black box").unwrap().cost, 0);
        // WordNet's own, cheaper links still win: silver is gray before it is any white.
        let gray = lex.cover("silver cube", "gray cube").unwrap().cost;
        assert!(gray < lex.cover("silver cube", "white cube").map_or(u32::MAX, |c| c.cost));
    }
}
