//! Lengths in instructions: a number and a unit, read off the tokens ("10 cm", "0.1 m", "10cm",
//! "ten centimetres", "half a metre", "one and a half feet", "two inches", "1 ft", "50 mm",
//! "1/2 m", "a metre"). Only a number followed by a unit is a length; a number alone is not
//! (docs/guides/parsing.md, "Distances").

/// One unit's names (as tokens, lower-cased) and its size in metres.
const UNITS: [(&[&str], f64); 6] = [
    (&["mm", "millimetre", "millimetres", "millimeter", "millimeters"], 0.001),
    (&["cm", "cms", "centimetre", "centimetres", "centimeter", "centimeters"], 0.01),
    (&["m", "metre", "metres", "meter", "meters"], 1.0),
    (&["km", "kilometre", "kilometres", "kilometer", "kilometers"], 1000.0),
    (&["in", "inch", "inches"], 0.0254),
    (&["ft", "foot", "feet"], 0.3048),
];

/// Number words from zero to nineteen.
const SMALL: [&str; 20] = [
    "zero",
    "one",
    "two",
    "three",
    "four",
    "five",
    "six",
    "seven",
    "eight",
    "nine",
    "ten",
    "eleven",
    "twelve",
    "thirteen",
    "fourteen",
    "fifteen",
    "sixteen",
    "seventeen",
    "eighteen",
    "nineteen",
];

/// The tens from twenty to ninety.
const TENS: [&str; 8] =
    ["twenty", "thirty", "forty", "fifty", "sixty", "seventy", "eighty", "ninety"];

/// Fraction words and their value ("half a metre", "a quarter of a metre").
const FRACTIONS: [(&str, f64); 5] = [
    ("half", 0.5),
    ("quarter", 0.25),
    ("quarters", 0.25),
    ("third", 1.0 / 3.0),
    ("thirds", 1.0 / 3.0),
];

/// A length read at a token: its size in metres (negative for "-5 cm", so that the caller can
/// refuse it with a clear message), its text, and how many tokens it took.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Length {
    /// Metres.
    pub(crate) metres: f64,
    /// The tokens read, joined by spaces ("10 cm", "half a metre").
    pub(crate) text: String,
    /// Tokens read.
    pub(crate) len: usize,
}

/// The unit named by `token` (with a trailing period dropped: "in.", "ft."), in metres.
pub(crate) fn unit(token: &str) -> Option<f64> {
    let t = token.strip_suffix('.').unwrap_or(token);
    UNITS.iter().find(|(names, _)| names.contains(&t)).map(|(_, m)| *m)
}

/// A number written in digits: "10", "0.1", ".5", "-5", "1/2", "1,5" is not one (a comma is a
/// separator).
fn digits(token: &str) -> Option<f64> {
    if let Some((a, b)) = token.split_once('/') {
        let (a, b) = (digits(a)?, digits(b)?);
        return (b != 0.0).then(|| a / b);
    }
    let body = token.strip_prefix('-').unwrap_or(token);
    let ok = !body.is_empty()
        && body.chars().all(|c| c.is_ascii_digit() || c == '.')
        && body.chars().filter(|&c| c == '.').count() <= 1
        && body.chars().any(|c| c.is_ascii_digit());
    ok.then(|| token.parse::<f64>().ok()).flatten()
}

/// A number in words at `i`: "ten", "twenty five", "twenty-five", "a hundred", "one hundred and
/// twenty", "one and a half", "half", "a half", "three quarters"; its value and tokens read.
fn words(t: &[String], i: usize) -> Option<(f64, usize)> {
    let at = |k: usize| t.get(k).map(String::as_str);
    let mut k = i;
    let mut value: f64;
    // A fraction alone: "half (a)", "a half", "a quarter (of a)", "three quarters".
    if at(k) == Some("a") && at(k + 1).and_then(fraction).is_some() {
        return Some((fraction(at(k + 1)?)?, 2));
    }
    if let Some(f) = at(k).and_then(fraction) {
        return Some((f, 1));
    }
    if at(k) == Some("a") && at(k + 1) == Some("hundred") {
        value = 100.0;
        k += 2;
    } else {
        value = whole(at(k)?)?;
        k += 1;
        if let Some(v) = at(k).and_then(whole).filter(|v| *v < 10.0 && value >= 20.0) {
            // "twenty five".
            value += v;
            k += 1;
        }
        if at(k) == Some("hundred") {
            value *= 100.0;
            k += 1;
            if at(k) == Some("and")
                && let Some(v) = at(k + 1).and_then(whole)
            {
                value += v;
                k += 2;
            }
        }
    }
    // "one and a half", "two and a quarter"; "three quarters" (a count of fractions).
    if at(k) == Some("and")
        && at(k + 1) == Some("a")
        && let Some(f) = at(k + 2).and_then(fraction)
    {
        value += f;
        k += 3;
    } else if let Some(f) = at(k).and_then(fraction).filter(|_| value < 10.0) {
        value *= f;
        k += 1;
    }
    Some((value, k - i))
}

/// A whole number word: "seven", "twenty", "twenty-five".
fn whole(w: &str) -> Option<f64> {
    if let Some(n) = SMALL.iter().position(|s| *s == w) {
        return Some(n as f64);
    }
    if let Some(n) = TENS.iter().position(|s| *s == w) {
        return Some(20.0 + 10.0 * n as f64);
    }
    let (tens, one) = w.split_once('-')?;
    let t = TENS.iter().position(|s| *s == tens)?;
    let o = SMALL.iter().position(|s| *s == one).filter(|&o| (1..10).contains(&o))?;
    Some(20.0 + 10.0 * t as f64 + o as f64)
}

fn fraction(w: &str) -> Option<f64> {
    FRACTIONS.iter().find(|(n, _)| *n == w).map(|(_, v)| *v)
}

/// Whether `token` is a number in digits or words (a length without its unit is one).
pub(crate) fn is_number(token: &str) -> bool {
    digits(token).is_some() || whole(token).is_some() || glued(token).is_some()
}

/// "10cm", "2.5in", "-5mm": a number glued to its unit; (number, unit metres).
fn glued(token: &str) -> Option<(f64, f64)> {
    let split = token.find(|c: char| c.is_ascii_alphabetic())?;
    let (n, u) = token.split_at(split);
    Some((digits(n)?, unit(u)?))
}

/// The length starting at token `i`, if a number (digits or words, or "a"/"an" for one) is
/// followed by a unit there. "of a" may stand between a fraction and the unit ("a quarter of a
/// metre"), and "a"/"an" between "half" and it ("half a metre").
pub(crate) fn length_at(t: &[String], i: usize) -> Option<Length> {
    let at = |k: usize| t.get(k).map(String::as_str);
    let text = |len: usize| t[i..i + len].join(" ");
    if let Some((n, u)) = at(i).and_then(glued) {
        return Some(Length { metres: n * u, text: text(1), len: 1 });
    }
    let (value, mut k) = match at(i).and_then(digits) {
        Some(v) => (v, i + 1),
        None => match words(t, i) {
            Some((v, n)) => (v, i + n),
            // "a metre", "an inch".
            None if matches!(at(i), Some("a" | "an")) => (1.0, i + 1),
            None => return None,
        },
    };
    // "half a metre", "a quarter of a metre", "three quarters of an inch".
    if at(k) == Some("of") && matches!(at(k + 1), Some("a" | "an")) {
        k += 2;
    } else if matches!(at(k), Some("a" | "an")) && at(k - 1).and_then(fraction).is_some() {
        k += 1;
    }
    let u = unit(at(k)?)?;
    Some(Length { metres: value * u, text: text(k + 1 - i), len: k + 1 - i })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn len(s: &str) -> Option<(f64, usize)> {
        let t: Vec<String> = s.split_whitespace().map(str::to_string).collect();
        length_at(&t, 0).map(|l| (l.metres, l.len))
    }

    fn close(a: Option<(f64, usize)>, metres: f64, tokens: usize) -> bool {
        a.is_some_and(|(m, n)| (m - metres).abs() < 1e-9 && n == tokens)
    }

    #[test]
    fn digits_words_fractions_and_units() {
        assert!(close(len("10 cm"), 0.1, 2));
        assert!(close(len("0.1 m"), 0.1, 2));
        assert!(close(len(".5 m"), 0.5, 2));
        assert!(close(len("10cm"), 0.1, 1));
        assert!(close(len("2.5in"), 0.0635, 1));
        assert!(close(len("ten centimetres"), 0.1, 2));
        assert!(close(len("twenty five millimeters"), 0.025, 3));
        assert!(close(len("twenty-five mm"), 0.025, 2));
        assert!(close(len("half a metre"), 0.5, 3));
        assert!(close(len("a half metre"), 0.5, 3));
        assert!(close(len("a quarter of a metre"), 0.25, 5));
        assert!(close(len("three quarters of an inch"), 0.75 * 0.0254, 5));
        assert!(close(len("one and a half feet"), 1.5 * 0.3048, 5));
        assert!(close(len("two inches"), 0.0508, 2));
        assert!(close(len("1 ft"), 0.3048, 2));
        assert!(close(len("1 ft."), 0.3048, 2));
        assert!(close(len("50 mm"), 0.05, 2));
        assert!(close(len("1/2 m"), 0.5, 2));
        assert!(close(len("a metre"), 1.0, 2));
        assert!(close(len("a hundred mm"), 0.1, 3));
        assert!(close(len("one hundred and twenty mm"), 0.12, 5));
        assert!(close(len("10 km"), 10_000.0, 2));
        assert!(close(len("-5 cm"), -0.05, 2));
    }

    #[test]
    fn a_number_without_a_unit_is_no_length() {
        for s in ["10", "ten", "10 red cubes", "a cube", "half", "the 10 cm", "1/0 m", "1.2.3 m"] {
            assert_eq!(len(s), None, "{s}");
        }
        assert!(is_number("10") && is_number("ten") && is_number("10cm") && is_number("-5"));
        assert!(!is_number("cube") && !is_number("a"));
    }
}
