//! The label vocabulary the encoder reports are measured on: the benchmark tasks' colours,
//! shapes and CLIPort google object names, and the synonyms the composite task swaps in at test
//! time (REFERENCE.md section 9; the synonym lists are those of the LINGO-Space composite task
//! generator).
//!
//! The benchmark suite keeps its own copy for generating tasks; these lists are what the
//! encoder's quality figures are measured on, so they are kept here and pinned by a test.

/// Colours of the training split.
pub const SEEN_COLORS: [&str; 7] = ["blue", "red", "green", "yellow", "brown", "gray", "cyan"];

/// Colours only the unseen-colour test splits add.
pub const UNSEEN_ONLY_COLORS: [&str; 4] = ["orange", "purple", "pink", "white"];

/// The four primitive shapes.
pub const SHAPES: [&str; 4] = ["ring", "cube", "cylinder", "bowl"];

/// The CLIPort google-object names (packing-seen/unseen-google).
pub const GOOGLE_OBJECTS: [&str; 56] = [
    "alarm clock",
    "android toy",
    "ball puzzle",
    "black and blue sneakers",
    "black boot with leopard print",
    "black fedora",
    "black razer mouse",
    "black sandal",
    "black shoe with green stripes",
    "black shoe with orange stripes",
    "brown fedora",
    "bull figure",
    "butterfinger chocolate",
    "c clamp",
    "can opener",
    "crayon box",
    "dinosaur figure",
    "dog statue",
    "frypan",
    "green and white striped towel",
    "grey soccer shoe with cleats",
    "hammer",
    "hard drive",
    "honey dipper",
    "light brown boot with golden laces",
    "lion figure",
    "magnifying glass",
    "mario figure",
    "nintendo 3ds",
    "nintendo cartridge",
    "office depot box",
    "orca plush toy",
    "pepsi gold caffeine free box",
    "pepsi max box",
    "pepsi next box",
    "pepsi wild cherry box",
    "porcelain cup",
    "porcelain salad plate",
    "porcelain spoon",
    "purple tape",
    "red and white flashlight",
    "red and white striped towel",
    "red cup",
    "rhino figure",
    "rocket racoon figure",
    "scissors",
    "screwdriver",
    "silver tape",
    "spatula with purple head",
    "spiderman figure",
    "tablet",
    "toy school bus",
    "toy train",
    "unicorn toy",
    "white razer mouse",
    "yoshi figure",
];

/// The composite task's test-time synonyms (spelling as in the task generator, "coopery"
/// included).
pub const SYNONYMS: [(&str, &[&str]); 11] = [
    ("red", &["scarlet", "vermilion", "ruby"]),
    ("blue", &["azure", "cobalt", "sapphire"]),
    ("green", &["greenish", "viridescent"]),
    ("yellow", &["lemon", "amber", "golden"]),
    ("brown", &["hazel", "auburn", "coopery"]),
    ("gray", &["grey", "silvery", "pearly"]),
    ("pink", &["rosy", "pale red", "salmon"]),
    ("white", &["colourless", "unpigmented", "undyed"]),
    ("ring", &["band", "loop", "hoop"]),
    ("cube", &["hexahedron", "cuboid", "block"]),
    ("bowl", &["container", "vessel", "receptacle"]),
];

/// Every colour of any split, seen first.
pub fn all_colors() -> impl Iterator<Item = &'static str> {
    SEEN_COLORS.into_iter().chain(UNSEEN_ONLY_COLORS)
}

/// The synonyms of `word` (empty when it has none).
pub fn synonyms(word: &str) -> &'static [&'static str] {
    SYNONYMS
        .iter()
        .find(|(w, _)| *w == word)
        .map_or(&[], |(_, s)| s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_match_the_reference() {
        assert_eq!(all_colors().count(), 11);
        assert_eq!(synonyms("red"), ["scarlet", "vermilion", "ruby"]);
        assert_eq!(synonyms("cube"), ["hexahedron", "cuboid", "block"]);
        assert_eq!(synonyms("bowl"), ["container", "vessel", "receptacle"]);
        assert!(synonyms("cylinder").is_empty());
        let mut names = GOOGLE_OBJECTS.to_vec();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), GOOGLE_OBJECTS.len());
        // Every word with synonyms is a colour or a shape of the tasks.
        for (word, _) in SYNONYMS {
            assert!(
                all_colors().any(|c| c == word) || SHAPES.contains(&word),
                "{word}"
            );
        }
    }
}
