//! A strict reader of the WordNet 3.0 database files (Princeton's `data.*` and `index.*`
//! format, as Debian's `wordnet-base` installs them under /usr/share/wordnet): the noun and
//! adjective synsets, their words and the pointers between them. `lingo encoders retrofit` and
//! `lingo encoders lexicon` read it; nothing at run time does.
//!
//! A data line is `offset lex_filenum ss_type w_cnt (word lex_id)* p_cnt (symbol offset pos
//! source/target)* | gloss`; an index line is `lemma pos synset_cnt p_cnt symbol* sense_cnt
//! tagsense_cnt offset*`, offsets in sense order (wndb(5WN)). Lines starting with two spaces
//! are the licence. Any other malformed line is an error naming the file and line.

use std::collections::HashMap;
use std::fmt;
use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

/// The parts of speech read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Pos {
    /// `n`.
    Noun,
    /// `a` (heads) and `s` (satellites).
    Adjective,
}

impl Pos {
    fn letter(self) -> &'static str {
        match self {
            Self::Noun => "n",
            Self::Adjective => "a",
        }
    }

    fn file(self) -> &'static str {
        match self {
            Self::Noun => "noun",
            Self::Adjective => "adj",
        }
    }
}

/// The pointer kinds the retrofit uses; the others are skipped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pointer {
    /// `@` and `@i`: the target is a hypernym (or the class of an instance).
    Hypernym,
    /// `~` and `~i`: the target is a hyponym (or an instance).
    Hyponym,
    /// `&`: adjective similar to (satellite to head and back).
    Similar,
    /// `!`: antonym.
    Antonym,
    /// `=`: the noun an adjective is a value of ("chromatic" of "color") and back.
    Attribute,
    /// `+`: derivationally related forms ("cylindrical" and "cylinder"). WordNet links the
    /// words; this reader keeps the link between their synsets.
    Derivation,
}

/// One synset.
#[derive(Debug, Clone)]
pub struct Synset {
    /// Its part of speech.
    pub pos: Pos,
    /// For an adjective: whether it is a satellite (`s`).
    pub satellite: bool,
    /// Its words: lower case, `_` as a space, adjective markers such as `(p)` removed.
    pub words: Vec<String>,
    /// Its pointers to noun and adjective synsets (indices into [`WordNet::synsets`]).
    pub pointers: Vec<(Pointer, usize)>,
    /// Its lexicographer file number (wninput(5WN): 6 `noun.artifact`, 13 `noun.food`, ...).
    pub lex_file: u8,
    /// Its gloss: the definition and any examples, as in the file.
    pub gloss: String,
}

/// The noun and adjective synsets of a WordNet database.
#[derive(Debug, Clone)]
pub struct WordNet {
    /// Every synset read.
    pub synsets: Vec<Synset>,
    /// (part of speech, lemma) -> synsets in sense order.
    senses: HashMap<(Pos, String), Vec<usize>>,
    /// sha256 over data.noun, data.adj, index.noun and index.adj, in that order.
    source_sha256: [u8; 32],
}

/// The files read, in the order their bytes are hashed.
const FILES: [&str; 4] = ["data.noun", "data.adj", "index.noun", "index.adj"];

/// Why a WordNet database could not be read.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum WordNetError {
    /// One of the four files could not be read.
    Read {
        /// The file.
        path: PathBuf,
        /// The operating system's message.
        message: String,
    },
    /// A line of a file is malformed.
    Line {
        /// The file's name (`data.noun`, ...).
        file: &'static str,
        /// The 1-based line number.
        line: usize,
        /// What is wrong with it.
        what: &'static str,
    },
    /// A pointer names a synset that is not in the data files.
    Dangling {
        /// The target's part of speech letter (`n` or `a`).
        pos: &'static str,
        /// The target's offset.
        offset: u32,
    },
}

impl fmt::Display for WordNetError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Read { path, message } => write!(
                f,
                "cannot read {} ({message}); install Debian's wordnet-base or pass --wordnet DIR",
                path.display()
            ),
            Self::Line { file, line, what } => write!(f, "WordNet {file} line {line}: {what}"),
            Self::Dangling { pos, offset } => write!(
                f,
                "WordNet: a pointer names {pos} synset {offset:08}, which is not in the data"
            ),
        }
    }
}

impl std::error::Error for WordNetError {}

/// Why a sense name ([`WordNet::sense`]) names no synset; every message starts with the name.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum SenseError {
    /// Not of the form `lemma.pos.NN`.
    NotASenseName(String),
    /// A part of speech other than `n`, `a` or `s`.
    PartOfSpeech(String),
    /// The sense number is not a number.
    BadNumber(String),
    /// WordNet has no such lemma.
    NoLemma {
        /// The sense name.
        name: String,
        /// The part of speech's file name (`noun`, `adj`).
        pos: &'static str,
        /// The lemma.
        word: String,
    },
    /// The lemma has fewer senses than the number asks for.
    NoSuchSense {
        /// The sense name.
        name: String,
        /// The lemma.
        word: String,
        /// How many senses it has.
        senses: usize,
        /// The part of speech's file name (`noun`, `adj`).
        pos: &'static str,
    },
}

impl fmt::Display for SenseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotASenseName(name) => write!(f, "`{name}` is not a sense name like color.n.01"),
            Self::PartOfSpeech(name) => {
                write!(f, "`{name}`: only nouns (n) and adjectives (a) are read")
            }
            Self::BadNumber(name) => write!(f, "`{name}`: bad sense number"),
            Self::NoLemma { name, pos, word } => {
                write!(f, "`{name}`: WordNet has no {pos} `{word}`")
            }
            Self::NoSuchSense { name, word, senses, pos } => {
                write!(f, "`{name}`: `{word}` has {senses} {pos} senses")
            }
        }
    }
}

impl std::error::Error for SenseError {}

fn bad(file: &'static str, line: usize, what: &'static str) -> WordNetError {
    WordNetError::Line { file, line, what }
}

/// A lemma as this reader keeps it.
fn lemma(raw: &str) -> String {
    let raw = match raw.find('(') {
        Some(i) if raw.ends_with(')') => &raw[..i],
        _ => raw,
    };
    raw.replace('_', " ").to_lowercase()
}

/// A pointer as a data file writes it: the relation, and the target's part of speech and
/// offset.
type RawPointer = (Pointer, Pos, u32);

/// One synset line of a data file (`file`, line `n`, of part of speech `pos`): its offset, the
/// synset without its pointers, and the pointers this crate reads, unresolved.
fn data_line(
    pos: Pos,
    line: &str,
    file: &'static str,
    n: usize,
) -> Result<(u32, Synset, Vec<RawPointer>), WordNetError> {
    let (head, gloss) = line.split_once(" | ").unwrap_or((line, ""));
    let f: Vec<&str> = head.split_ascii_whitespace().collect();
    let field = |k: usize| f.get(k).copied().ok_or_else(|| bad(file, n, "too few fields"));
    let offset: u32 = field(0)?.parse().map_err(|_| bad(file, n, "bad synset offset"))?;
    let lex_file: u8 =
        field(1)?.parse().map_err(|_| bad(file, n, "bad lexicographer file number"))?;
    let ss_type = field(2)?;
    let satellite = match (pos, ss_type) {
        (Pos::Noun, "n") | (Pos::Adjective, "a") => false,
        (Pos::Adjective, "s") => true,
        _ => return Err(bad(file, n, "unexpected synset type")),
    };
    let w_cnt = usize::from_str_radix(field(3)?, 16).map_err(|_| bad(file, n, "bad word count"))?;
    let mut k = 4;
    let mut words = Vec::with_capacity(w_cnt);
    for _ in 0..w_cnt {
        words.push(lemma(field(k)?));
        k += 2;
    }
    let p_cnt: usize = field(k)?.parse().map_err(|_| bad(file, n, "bad pointer count"))?;
    k += 1;
    let mut pointers = Vec::new();
    for _ in 0..p_cnt {
        let (symbol, target, tpos) = (field(k)?, field(k + 1)?, field(k + 2)?);
        field(k + 3)?;
        k += 4;
        let relation = match symbol {
            "@" | "@i" => Pointer::Hypernym,
            "~" | "~i" => Pointer::Hyponym,
            "&" => Pointer::Similar,
            "!" => Pointer::Antonym,
            "=" => Pointer::Attribute,
            "+" => Pointer::Derivation,
            _ => continue,
        };
        let tpos = match tpos {
            "n" => Pos::Noun,
            "a" | "s" => Pos::Adjective,
            _ => continue,
        };
        let target: u32 = target.parse().map_err(|_| bad(file, n, "bad pointer offset"))?;
        pointers.push((relation, tpos, target));
    }
    let synset = Synset {
        pos,
        satellite,
        words,
        pointers: Vec::new(),
        lex_file,
        gloss: gloss.trim_end().to_string(),
    };
    Ok((offset, synset, pointers))
}

/// One line of an index file (`file`, line `n`, of part of speech `pos`): the lemma and its
/// synsets, in sense order, as indices through `by_offset`.
fn index_line(
    pos: Pos,
    line: &str,
    file: &'static str,
    n: usize,
    by_offset: &HashMap<(Pos, u32), usize>,
) -> Result<(String, Vec<usize>), WordNetError> {
    let f: Vec<&str> = line.split_ascii_whitespace().collect();
    let field = |k: usize| f.get(k).copied().ok_or_else(|| bad(file, n, "too few fields"));
    let synset_cnt: usize = field(2)?.parse().map_err(|_| bad(file, n, "bad synset count"))?;
    let p_cnt: usize = field(3)?.parse().map_err(|_| bad(file, n, "bad pointer count"))?;
    let first = 4 + p_cnt + 2;
    let mut list = Vec::with_capacity(synset_cnt);
    for k in first..first + synset_cnt {
        let offset: u32 = field(k)?.parse().map_err(|_| bad(file, n, "bad synset offset"))?;
        let s = by_offset
            .get(&(pos, offset))
            .ok_or_else(|| bad(file, n, "names a synset not in the data"))?;
        list.push(*s);
    }
    Ok((lemma(field(0)?), list))
}

impl WordNet {
    /// Reads the database in `dir` (e.g. /usr/share/wordnet).
    pub fn load(dir: &Path) -> Result<Self, WordNetError> {
        let mut texts = Vec::new();
        let mut hasher = Sha256::new();
        for name in FILES {
            let path = dir.join(name);
            let bytes = std::fs::read(&path)
                .map_err(|e| WordNetError::Read { path: path.clone(), message: e.to_string() })?;
            hasher.update(&bytes);
            // The 3.0 files are ASCII apart from a few Latin-1 glosses, read here byte for char.
            texts.push(bytes.iter().map(|&b| b as char).collect::<String>());
        }
        let mut wn = Self::parse(&texts[0], &texts[1], &texts[2], &texts[3])?;
        wn.source_sha256 = hasher.finalize().into();
        Ok(wn)
    }

    /// Parses the four files' texts.
    pub fn parse(
        data_noun: &str,
        data_adj: &str,
        index_noun: &str,
        index_adj: &str,
    ) -> Result<Self, WordNetError> {
        // Pass 1: synsets and their raw pointers; pass 2: resolve the pointers.
        let mut synsets = Vec::new();
        let mut by_offset: HashMap<(Pos, u32), usize> = HashMap::new();
        let mut raw_pointers: Vec<Vec<RawPointer>> = Vec::new();
        for (pos, text, file) in
            [(Pos::Noun, data_noun, FILES[0]), (Pos::Adjective, data_adj, FILES[1])]
        {
            for (i, line) in text.lines().enumerate() {
                if line.starts_with("  ") || line.is_empty() {
                    continue;
                }
                let (offset, synset, pointers) = data_line(pos, line, file, i + 1)?;
                by_offset.insert((pos, offset), synsets.len());
                synsets.push(synset);
                raw_pointers.push(pointers);
            }
        }
        for (s, raw) in synsets.iter_mut().zip(raw_pointers) {
            for (relation, pos, offset) in raw {
                let target = by_offset
                    .get(&(pos, offset))
                    .ok_or(WordNetError::Dangling { pos: pos.letter(), offset })?;
                s.pointers.push((relation, *target));
            }
        }
        let mut senses = HashMap::new();
        for (pos, text, file) in
            [(Pos::Noun, index_noun, FILES[2]), (Pos::Adjective, index_adj, FILES[3])]
        {
            for (i, line) in text.lines().enumerate() {
                if line.starts_with("  ") || line.is_empty() {
                    continue;
                }
                let (word, list) = index_line(pos, line, file, i + 1, &by_offset)?;
                senses.insert((pos, word), list);
            }
        }
        Ok(Self { synsets, senses, source_sha256: [0; 32] })
    }

    /// The synset named like NLTK's `lemma.pos.NN` ("color.n.01": the first noun sense of
    /// "color").
    pub fn sense(&self, name: &str) -> Result<usize, SenseError> {
        let parts: Vec<&str> = name.rsplitn(3, '.').collect();
        let [number, pos, word] = parts[..] else {
            return Err(SenseError::NotASenseName(name.to_owned()));
        };
        let pos = match pos {
            "n" => Pos::Noun,
            "a" | "s" => Pos::Adjective,
            _ => return Err(SenseError::PartOfSpeech(name.to_owned())),
        };
        let number: usize = number.parse().map_err(|_| SenseError::BadNumber(name.to_owned()))?;
        let list = self.senses.get(&(pos, lemma(word))).ok_or_else(|| SenseError::NoLemma {
            name: name.to_owned(),
            pos: pos.file(),
            word: word.to_owned(),
        })?;
        number.checked_sub(1).and_then(|k| list.get(k)).copied().ok_or_else(|| {
            SenseError::NoSuchSense {
                name: name.to_owned(),
                word: word.to_owned(),
                senses: list.len(),
                pos: pos.file(),
            }
        })
    }

    /// The noun synsets of `word` (a lemma, spaces between its words), in sense order; empty
    /// when WordNet has no such noun.
    pub fn noun_senses(&self, word: &str) -> &[usize] {
        self.senses.get(&(Pos::Noun, lemma(word))).map(Vec::as_slice).unwrap_or(&[])
    }

    /// `root` and every synset below it along hyponym pointers.
    pub fn below(&self, root: usize) -> Vec<usize> {
        let mut seen = vec![false; self.synsets.len()];
        let mut stack = vec![root];
        let mut out = Vec::new();
        while let Some(s) = stack.pop() {
            if std::mem::replace(&mut seen[s], true) {
                continue;
            }
            out.push(s);
            stack.extend(
                self.synsets[s].pointers.iter().filter(|p| p.0 == Pointer::Hyponym).map(|p| p.1),
            );
        }
        out.sort_unstable();
        out
    }

    /// sha256 of the files read (zero when parsed from texts).
    pub fn source_sha256(&self) -> [u8; 32] {
        self.source_sha256
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NOUN: &str = "  1 This software and database is being provided\n\
        00000001 03 n 01 colour 0 001 ~ 00000002 n 0000 | a visual attribute\n\
        00000002 07 n 02 red 0 redness 0 002 @ 00000001 n 0000 + 00000003 a 0101 | red colour\n";
    const ADJ: &str = "00000003 00 s 02 red 0 cherry(a) 0 001 = 00000002 n 0000 | coloured red\n";
    const INDEX_NOUN: &str = "colour n 1 1 ~ 1 0 00000001  \nred n 1 1 @ 1 0 00000002  \n";
    const INDEX_ADJ: &str = "red a 1 0 1 0 00000003  \n";

    #[test]
    fn synsets_words_pointers_and_senses() {
        let wn = WordNet::parse(NOUN, ADJ, INDEX_NOUN, INDEX_ADJ).unwrap();
        assert_eq!(wn.synsets.len(), 3);
        let colour = wn.sense("colour.n.01").unwrap();
        let red = wn.sense("red.n.01").unwrap();
        assert_eq!(wn.synsets[red].words, ["red", "redness"]);
        let adj = wn.sense("red.a.01").unwrap();
        assert_eq!(
            wn.synsets[red].pointers,
            [(Pointer::Hypernym, colour), (Pointer::Derivation, adj)]
        );
        assert_eq!((wn.synsets[red].lex_file, wn.synsets[red].gloss.as_str()), (7, "red colour"));
        assert_eq!(wn.below(colour), [colour, red]);
        assert!(wn.synsets[adj].satellite);
        assert_eq!(wn.synsets[adj].words, ["red", "cherry"]);
        assert_eq!(
            wn.sense("red.n.02").unwrap_err().to_string(),
            "`red.n.02`: `red` has 1 noun senses"
        );
        assert_eq!(
            wn.sense("blue.n.01").unwrap_err().to_string(),
            "`blue.n.01`: WordNet has no noun `blue`"
        );
        assert_eq!(wn.sense("red"), Err(SenseError::NotASenseName("red".into())));
        assert_eq!(wn.sense("red.v.01"), Err(SenseError::PartOfSpeech("red.v.01".into())));
    }

    #[test]
    fn a_missing_folder_says_what_to_install() {
        let e = WordNet::load(Path::new("/nonexistent/wordnet")).unwrap_err();
        assert!(matches!(e, WordNetError::Read { .. }), "{e}");
        assert!(e.to_string().contains("install Debian's wordnet-base"), "{e}");
    }

    #[test]
    fn malformed_lines_name_the_file_and_line() {
        let e =
            WordNet::parse("00000001 03 n 0g x 0 000 | g\n", ADJ, "", "").unwrap_err().to_string();
        assert!(e.contains("data.noun line 1"), "{e}");
        let dangling = "00000001 03 n 01 colour 0 001 ~ 00000009 n 0000 | x\n";
        let e = WordNet::parse(dangling, "", "", "").unwrap_err();
        assert_eq!(e, WordNetError::Dangling { pos: "n", offset: 9 });
        assert!(e.to_string().contains("00000009"), "{e}");
        let e =
            WordNet::parse(NOUN, ADJ, "colour n 1 0 1 0 00000009\n", "").unwrap_err().to_string();
        assert!(e.contains("index.noun line 1"), "{e}");
    }
}
