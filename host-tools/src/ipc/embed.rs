//! What the IPC clients put into messages: a scene file as scene-graph objects with features
//! (the file's `feature`, or the encoder's text embedding of the label), and a parsed
//! instruction as embedded relations. Plain data, so the tests can build the same inputs for
//! the in-process comparison.

use anyhow::{Context, bail, ensure};
use lingo_core::Predicate;
use lingo_runtime::ipc::{FillError, GroundRequest, MAX_FEATURE_DIM, SceneGraph};
use lingo_runtime::pipeline::{ParseInputs, StatedDistance};

use crate::encoders::TextEncoder;
use crate::parse::Parse;
use crate::scene_file::SceneFile;

/// The encoder the clients use unless told otherwise: the default model's, `static-v2` (the
/// static table and its WordNet word table, both compiled into `lingo`).
pub const DEFAULT_ENCODER: &str = "static-v2-d192-c202dbf9";

/// One object as the scene graph carries it.
#[derive(Clone, Debug, PartialEq)]
pub struct EmbeddedObject {
    /// The object's id.
    pub id: u32,
    /// Footprint centre, metres.
    pub center: [f32; 2],
    /// Footprint size, metres.
    pub size: [f32; 2],
    /// Its label (sent with the feature; in text mode, alone).
    pub label: String,
    /// The visual feature, the encoder's dimension (`None` in text mode when the file has none).
    pub feature: Option<Vec<f32>>,
    /// The detector's confidence, 0 to 1, when the file gives one (`OBJECT_SCORE`).
    pub score: Option<f32>,
}

/// A scene file with every object's feature resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct EmbeddedScene {
    /// Workspace corners (min, max), metres.
    pub workspace: ([f32; 2], [f32; 2]),
    /// The objects, in file order.
    pub objects: Vec<EmbeddedObject>,
    /// The encoder id the features belong to.
    pub encoder_id: String,
    /// The feature dimension.
    pub dim: usize,
}

/// A scene file in text mode: every object with its label, and the file's `feature` only where
/// it has one (then `encoder` names the encoder it belongs to); the daemon embeds the rest.
pub fn text_scene(
    file: &SceneFile,
    encoder: Option<&dyn TextEncoder>,
) -> anyhow::Result<EmbeddedScene> {
    let mut scene = match encoder {
        Some(e) if file.objects.iter().any(|o| o.feature.is_some()) => embed_scene(file, e)?,
        _ => {
            ensure!(
                file.objects.iter().all(|o| o.feature.is_none()),
                "the scene file has features: name their encoder with --encoder"
            );
            EmbeddedScene {
                workspace: (file.workspace.min, file.workspace.max),
                objects: Vec::new(),
                encoder_id: String::new(),
                dim: 0,
            }
        }
    };
    scene.objects = file
        .objects
        .iter()
        .map(|o| EmbeddedObject {
            id: o.id,
            center: o.center,
            size: o.size,
            label: o.label.clone(),
            feature: o.feature.clone(),
            score: o.score,
        })
        .collect();
    Ok(scene)
}

/// Resolves each object's feature: the file's `feature` when present (it must have the
/// encoder's dimension), otherwise the encoder's embedding of the label (an oracle detector).
pub fn embed_scene(file: &SceneFile, encoder: &dyn TextEncoder) -> anyhow::Result<EmbeddedScene> {
    let dim = encoder.dim();
    ensure!(
        dim <= MAX_FEATURE_DIM,
        "the encoder's dimension {dim} is over the message capacity {MAX_FEATURE_DIM}"
    );
    let mut objects = Vec::with_capacity(file.objects.len());
    for o in &file.objects {
        let feature = match &o.feature {
            Some(f) => {
                if f.len() != dim {
                    bail!(
                        "object {}: its feature has {} values but the encoder {} has dimension {dim}",
                        o.id,
                        f.len(),
                        encoder.id()
                    );
                }
                f.clone()
            }
            // The label as the pipeline's rule 1 embeds it (normalised: case, underscores,
            // CamelCase, plurals), so an embedded scene grounds as the same scene in text.
            None => encoder
                .encode(&lingo_runtime::pipeline::normalise_label(&o.label))
                .with_context(|| format!("object {}: encoding its label", o.id))?,
        };
        objects.push(EmbeddedObject {
            id: o.id,
            center: o.center,
            size: o.size,
            label: o.label.clone(),
            feature: Some(feature),
            score: o.score,
        });
    }
    Ok(EmbeddedScene {
        workspace: (file.workspace.min, file.workspace.max),
        objects,
        encoder_id: encoder.id().to_string(),
        dim,
    })
}

impl EmbeddedScene {
    /// Writes the scene into a zeroed scene graph.
    pub fn fill(
        &self,
        sequence: u64,
        timestamp_ns: u64,
        s: &mut SceneGraph,
    ) -> Result<(), FillError> {
        s.begin(sequence, timestamp_ns, self.workspace, &self.encoder_id, self.dim)?;
        for (i, o) in self.objects.iter().enumerate() {
            s.push_labelled(o.id, o.center, o.size, &o.label, o.feature.as_deref())?;
            if let Some(score) = o.score {
                s.set_score(i, score)?;
            }
        }
        Ok(())
    }
}

/// One relation with both phrases embedded.
#[derive(Clone, Debug, PartialEq)]
pub struct EmbeddedRelation {
    /// The reference phrase.
    pub reference: String,
    /// The predicate.
    pub predicate: Predicate,
    /// The reference phrase's embedding.
    pub ref_emb: Vec<f32>,
    /// The predicate phrase's embedding.
    pub pred_emb: Vec<f32>,
    /// A distance the instruction states (carried in the relation's flag bits).
    pub distance: Option<StatedDistance>,
}

/// Embeds every (reference, predicate) pair of a parse, each phrase as it is. In embedded mode
/// the daemon takes these vectors as given: the pipeline's canonical references (rule 3,
/// docs/guides/runtime.md) are the client's to apply, with [`embed_relations_in`].
pub fn embed_relations(
    parse: &Parse,
    encoder: &dyn TextEncoder,
) -> anyhow::Result<Vec<EmbeddedRelation>> {
    embed_with(parse, encoder, |phrase| phrase)
}

/// [`embed_relations`] for a client that knows the scene: each reference is embedded as the
/// pipeline would embed it in text mode (`lingo_runtime::pipeline::canonical` against the
/// scene's labels, the moved object `moved` left out when the scene has another object), so
/// the daemon's goal equals `lingo ground`'s.
pub fn embed_relations_in(
    parse: &Parse,
    encoder: &dyn TextEncoder,
    scene: &SceneFile,
    moved: Option<u32>,
) -> anyhow::Result<Vec<EmbeddedRelation>> {
    let labels: Vec<Option<&str>> = scene.objects.iter().map(|o| Some(o.label.as_str())).collect();
    let exclude = moved
        .and_then(|id| scene.objects.iter().position(|o| o.id == id))
        .filter(|_| labels.len() > 1);
    embed_with(parse, encoder, |phrase| {
        lingo_runtime::pipeline::canonical(&labels, phrase, exclude).unwrap_or(phrase)
    })
}

fn embed_with<'p>(
    parse: &'p Parse,
    encoder: &dyn TextEncoder,
    text: impl Fn(&'p str) -> &'p str,
) -> anyhow::Result<Vec<EmbeddedRelation>> {
    carried(parse)?;
    parse
        .relation_inputs()
        .iter()
        .map(|r| {
            let t = text(r.reference);
            Ok(EmbeddedRelation {
                reference: r.reference.to_string(),
                predicate: r.predicate,
                ref_emb: encoder.encode(t).with_context(|| format!("encoding `{t}`"))?,
                pred_emb: encoder.encode(r.network_predicate().phrase())?,
                distance: r.distance,
            })
        })
        .collect()
}

/// Refuses a parse the request layout cannot carry: a pick among same-named objects ("the
/// leftmost cup") has no field there, and dropping it would ground on the wrong object.
pub fn carried(parse: &Parse) -> anyhow::Result<()> {
    let picked = parse.source_pick.is_some() || parse.target.iter().any(|r| r.pick.is_some());
    if picked {
        bail!(
            "the instruction picks one of several same-named objects (\"the leftmost ...\", \
             \"the ... nearest ...\"), which a request cannot carry; ground it with `lingo \
             ground`, or name the object by id (--source-id)"
        );
    }
    Ok(())
}

/// Sets the stated distance of each relation that has one.
fn fill_distances(
    distances: impl Iterator<Item = Option<StatedDistance>>,
    r: &mut GroundRequest,
) -> Result<(), FillError> {
    for (k, d) in distances.enumerate() {
        if let Some(d) = d {
            r.set_distance(k, d.metres, d.ring)?;
        }
    }
    Ok(())
}

/// Writes an embedded instruction into a zeroed request.
pub fn fill_request(
    relations: &[EmbeddedRelation],
    encoder: &dyn TextEncoder,
    sequence: u64,
    top_k: u32,
    r: &mut GroundRequest,
) -> Result<(), FillError> {
    r.begin(sequence, encoder.id(), encoder.dim())?;
    r.top_k = top_k;
    for rel in relations {
        r.push_relation(&rel.reference, rel.predicate, &rel.ref_emb, &rel.pred_emb)?;
    }
    fill_distances(relations.iter().map(|rel| rel.distance), r)
}

/// Writes a parse into a zeroed request in text mode: the daemon embeds the phrases. "between
/// A and B" is two relations (code 12, A's and B's), a stated distance rides in the flag bits;
/// a parse with picks is refused first ([`carried`]).
pub fn fill_text_request(
    parse: &Parse,
    sequence: u64,
    top_k: u32,
    r: &mut GroundRequest,
) -> Result<(), FillError> {
    r.begin(sequence, "", 0)?;
    r.top_k = top_k;
    let relations = parse.relation_inputs();
    for rel in &relations {
        r.push_text_relation(rel.reference, rel.predicate)?;
    }
    fill_distances(relations.iter().map(|rel| rel.distance), r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::encoders::HashEncoder;
    use crate::parse::RulesParser;
    use lingo_runtime::ipc::Zeroed;

    #[test]
    fn labels_are_embedded_and_file_features_kept() {
        let enc = HashEncoder::new(8).unwrap();
        let file = SceneFile::parse(
            r#"{"objects": [
                {"id": 3, "label": "green ring", "center": [0.4, 0.3], "size": [0.04, 0.04]},
                {"id": 7, "label": "gray cube", "center": [0.6, 0.1], "size": [0.04, 0.04],
                 "feature": [1, 0, 0, 0, 0, 0, 0, 0]}
            ]}"#,
        )
        .unwrap();
        let s = embed_scene(&file, &enc).unwrap();
        assert_eq!(s.objects[0].feature, Some(enc.encode("green ring").unwrap()));
        assert_eq!(s.objects[1].feature, Some(vec![1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
        assert_eq!(s.objects[1].label, "gray cube");
        let mut g = SceneGraph::boxed_zeroed();
        s.fill(9, 5, &mut g).unwrap();
        assert_eq!((g.sequence, g.object_count, g.feature_dim), (9, 2, 8));
        assert_eq!(g.objects()[1].id, 7);
        assert_eq!(g.encoder_id.as_str(), Some(enc.id()));
        lingo_runtime::ipc::check_scene(&g, None).unwrap();
    }

    #[test]
    fn a_feature_of_the_wrong_width_is_an_error() {
        let enc = HashEncoder::new(8).unwrap();
        let file = SceneFile::parse(
            r#"{"objects": [{"id": 1, "label": "cube", "center": [0.4, 0.3], "size": [0.04, 0.04], "feature": [1, 2]}]}"#,
        )
        .unwrap();
        assert!(embed_scene(&file, &enc).unwrap_err().to_string().contains("dimension 8"));
    }

    #[test]
    fn relations_embed_the_reference_and_the_predicate_phrase() {
        let enc = HashEncoder::new(8).unwrap();
        let p = RulesParser.parse("put the red cube above and left of the green ring").unwrap();
        let rels = embed_relations(&p, &enc).unwrap();
        assert!(!rels.is_empty());
        for r in &rels {
            assert_eq!(r.pred_emb, enc.encode(r.predicate.phrase()).unwrap());
            assert_eq!(r.ref_emb, enc.encode(&r.reference).unwrap());
        }
        let mut q = GroundRequest::boxed_zeroed();
        fill_request(&rels, &enc, 4, 3, &mut q).unwrap();
        assert_eq!(q.relations().len(), rels.len());
        assert_eq!(q.relations()[0].predicate, rels[0].predicate.code());
        lingo_runtime::ipc::check_request(&q, None).unwrap();
        let mut t = GroundRequest::boxed_zeroed();
        fill_text_request(&p, 5, 3, &mut t).unwrap();
        assert_eq!(t.relations()[0].reference.as_str(), Some(rels[0].reference.as_str()));
        assert!(!t.has_embeddings());
        lingo_runtime::ipc::check_request(&t, None).unwrap();
    }
}
