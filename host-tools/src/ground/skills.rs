//! Skill matching, the paper's post-process: the parsed action is mapped to the most similar
//! skill of a configurable skill set, by text-encoder similarity between the action and each
//! skill's phrases (its name and the verbs that ask for it).
//!
//! A skill set is JSON (`lingo ground --skills FILE`, docs/guides/ground.md):
//! `{"skills": [{"name": "push", "phrases": ["push", "slide"], "self_motion": false}, ...]}`.
//! Skills with `self_motion` move the robot itself; they are the candidates when the parse's
//! source is "robot" ("move to the front of the table"), and the others are the candidates
//! otherwise, so that "move the bowl ..." and "move to ..." reach different skills.

use serde::{Deserialize, Serialize};

use crate::encoders::{TextEncoder, cosine};
use crate::parse::Parse;

/// One skill of the robot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Skill {
    /// The name reported ("pick-and-place").
    pub name: String,
    /// Words and phrases that ask for the skill; the name is always one of them too.
    pub phrases: Vec<String>,
    /// Whether the skill moves the robot itself rather than an object.
    #[serde(default)]
    pub self_motion: bool,
}

/// A skill set as the file holds it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SkillSet {
    /// The skills, in file order (the first wins a tie).
    pub skills: Vec<Skill>,
}

/// The skill an action was mapped to.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SkillMatch {
    /// The skill's name.
    pub name: String,
    /// The skill phrase most similar to the action.
    pub phrase: String,
    /// Cosine similarity between the action and that phrase.
    pub similarity: f32,
}

fn skill(name: &str, phrases: &[&str], self_motion: bool) -> Skill {
    Skill {
        name: name.to_string(),
        phrases: phrases.iter().map(|p| p.to_string()).collect(),
        self_motion,
    }
}

impl Default for SkillSet {
    /// The default set: pick-and-place, push, pack, stack, and navigate (self-motion).
    fn default() -> Self {
        SkillSet {
            skills: vec![
                skill(
                    "pick-and-place",
                    &[
                        "pick and place",
                        "put",
                        "place",
                        "set",
                        "lay",
                        "drop",
                        "move",
                        "bring",
                        "carry",
                        "transfer",
                        "relocate",
                        "position",
                        "get",
                        "leave",
                        "stick",
                    ],
                    false,
                ),
                skill("push", &["push", "slide", "shift", "nudge", "shove"], false),
                skill("pack", &["pack", "insert", "store", "fit"], false),
                skill("stack", &["stack", "pile", "heap"], false),
                skill(
                    "navigate",
                    &["go", "move", "drive", "navigate", "head", "come", "walk"],
                    true,
                ),
            ],
        }
    }
}

impl SkillSet {
    /// Parses and checks a skill-set file's text.
    pub fn parse(text: &str) -> anyhow::Result<Self> {
        let set: SkillSet = serde_json::from_str(text).map_err(|e| {
            anyhow::anyhow!("invalid skill set at line {}, column {}: {e}", e.line(), e.column())
        })?;
        set.validate()?;
        Ok(set)
    }

    /// Reads a skill-set file; errors name the file.
    pub fn read(path: &std::path::Path) -> anyhow::Result<Self> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        SkillSet::parse(&text).map_err(|e| anyhow::anyhow!("{}: {e:#}", path.display()))
    }

    /// At least one skill; names non-empty and unique; no empty phrase.
    pub fn validate(&self) -> anyhow::Result<()> {
        anyhow::ensure!(!self.skills.is_empty(), "the skill set has no skills");
        for (i, s) in self.skills.iter().enumerate() {
            anyhow::ensure!(!s.name.trim().is_empty(), "skill {} has an empty name", i + 1);
            anyhow::ensure!(
                !self.skills[..i].iter().any(|o| o.name == s.name),
                "skill {:?} appears twice",
                s.name
            );
            anyhow::ensure!(
                s.phrases.iter().all(|p| !p.trim().is_empty()),
                "skill {:?} has an empty phrase",
                s.name
            );
        }
        Ok(())
    }

    /// The skill most similar to the parse's action among the candidates its source allows
    /// (self-motion skills for "robot", the others otherwise; all skills when that kind is
    /// missing from the set).
    pub fn best(&self, encoder: &dyn TextEncoder, parse: &Parse) -> anyhow::Result<SkillMatch> {
        let robot = parse.source == crate::parse::ROBOT_SOURCE;
        let of_kind: Vec<&Skill> = self.skills.iter().filter(|s| s.self_motion == robot).collect();
        let candidates: Vec<&Skill> =
            if of_kind.is_empty() { self.skills.iter().collect() } else { of_kind };
        let action = encoder.encode(&parse.action)?;
        let mut best: Option<SkillMatch> = None;
        for s in candidates {
            let phrases = std::iter::once(s.name.replace('-', " "))
                .chain(s.phrases.iter().cloned())
                .collect::<Vec<_>>();
            let texts: Vec<&str> = phrases.iter().map(String::as_str).collect();
            for (phrase, v) in phrases.iter().zip(encoder.encode_batch(&texts)?) {
                let sim = cosine(&action, &v);
                if best.as_ref().is_none_or(|b| sim > b.similarity) {
                    best = Some(SkillMatch {
                        name: s.name.clone(),
                        phrase: phrase.clone(),
                        similarity: sim,
                    });
                }
            }
        }
        // `validate` guarantees a skill, and every skill has its name as a phrase.
        best.ok_or_else(|| anyhow::anyhow!("the skill set has no skills"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::encoders::StaticEncoder;
    use crate::parse::RulesParser;

    fn best(instruction: &str) -> SkillMatch {
        let enc = StaticEncoder::embedded().unwrap();
        let p = RulesParser.parse(instruction).unwrap();
        SkillSet::default().best(&enc, &p).unwrap()
    }

    #[test]
    fn default_set_maps_the_usual_verbs() {
        assert_eq!(best("put the cube left of the ring").name, "pick-and-place");
        assert_eq!(best("move the cube left of the ring").name, "pick-and-place");
        assert_eq!(best("slide the cube left of the ring").name, "push");
        assert_eq!(best("pack the cube in the box").name, "pack");
        assert_eq!(best("stack the cube on the box").name, "stack");
        let m = best("move to the front of the table");
        assert_eq!((m.name.as_str(), m.phrase.as_str()), ("navigate", "move"));
        assert!((m.similarity - 1.0).abs() < 1e-5);
    }

    #[test]
    fn a_verb_outside_the_phrases_goes_to_the_most_similar_skill() {
        // "insert" is a pack phrase; "position" a pick-and-place one; neither is exact for
        // a custom set that only knows the names.
        let enc = StaticEncoder::embedded().unwrap();
        let set = SkillSet::parse(
            r#"{"skills": [{"name": "push", "phrases": []}, {"name": "pack", "phrases": []}]}"#,
        )
        .unwrap();
        let p = RulesParser.parse("pack the cube in the box").unwrap();
        assert_eq!(set.best(&enc, &p).unwrap().name, "pack");
        // No self-motion skill in the set: the robot's parse still gets a skill.
        let p = RulesParser.parse("go to the left of the box").unwrap();
        assert!(set.best(&enc, &p).is_ok());
    }

    #[test]
    fn bad_skill_files_are_rejected() {
        for text in [
            r#"{"skills": []}"#,
            r#"{"skills": [{"name": "", "phrases": ["x"]}]}"#,
            r#"{"skills": [{"name": "a", "phrases": []}, {"name": "a", "phrases": []}]}"#,
            r#"{"skills": [{"name": "a", "phrases": [" "]}]}"#,
            r#"{"skills": [{"name": "a", "phrases": [], "speed": 2}]}"#,
            r#"{"skills": [{"name": "a"}]}"#,
            "[",
        ] {
            assert!(SkillSet::parse(text).is_err(), "{text}");
        }
        let e = SkillSet::parse("{\n \"skills\": [}").unwrap_err().to_string();
        assert!(e.starts_with("invalid skill set at line 2, column"), "{e}");
        let d = SkillSet::default();
        d.validate().unwrap();
        let text = serde_json::to_string(&d).unwrap();
        assert_eq!(SkillSet::parse(&text).unwrap(), d);
    }
}
