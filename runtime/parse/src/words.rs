//! Word-level helpers both parsers share: the tokeniser and the comparisons of phrases up to
//! articles and plural endings (the rules parser's self-reference check, the LLM reply's
//! check that every phrase occurs in the instruction).

use super::lexicon::ARTICLES;

/// Lower-cases, makes commas and semicolons tokens of their own, drops other punctuation
/// except hyphens and apostrophes inside words (typographic apostrophes become `'`), a decimal
/// point ("0.5", ".5": a period before a digit) and the slash of a fraction ("1/2"), and
/// splits on whitespace.
pub fn tokenize(text: &str) -> Vec<String> {
    let mut spaced = String::with_capacity(text.len() + 8);
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            ',' | ';' => spaced.push_str(" , "),
            '.' if chars.peek().is_some_and(char::is_ascii_digit) => spaced.push('.'),
            '.' | '!' | '?' | '"' | ':' | '(' | ')' => spaced.push(' '),
            '\u{2019}' | '\u{2018}' => spaced.push('\''),
            _ => spaced.extend(c.to_lowercase()),
        }
    }
    spaced.split_whitespace().map(str::to_string).collect()
}

/// Lower-cased words of a phrase, without commas and without leading articles.
pub fn words(text: &str) -> Vec<String> {
    let mut w: Vec<String> = tokenize(text).into_iter().filter(|t| t != ",").collect();
    let skip = w.iter().take_while(|t| ARTICLES.contains(&t.as_str())).count();
    w.drain(..skip);
    w
}

/// Whether two words are the same up to a plural ending (-s, -es).
pub fn same_word(a: &str, b: &str) -> bool {
    let plural =
        |x: &str, y: &str| x.strip_suffix("es") == Some(y) || x.strip_suffix('s') == Some(y);
    a == b || plural(a, b) || plural(b, a)
}

/// Whether two phrases are the same words (plural endings aside).
pub fn same_phrase(a: &[String], b: &[String]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| same_word(x, y))
}

/// Whether `phrase` occurs in `instruction` as consecutive words (plural endings aside).
pub fn occurs_in(phrase: &[String], instruction: &[String]) -> bool {
    !phrase.is_empty()
        && instruction
            .windows(phrase.len())
            .any(|w| w.iter().zip(phrase).all(|(a, b)| same_word(a, b)))
}
