//! The LINGO-Space estimator network (REFERENCE.md 2) in candle: one call of
//! [`Network::forward_step`] maps a scene graph, one (reference, predicate) pair and the
//! previous state to one polar component per node and the next state.

use candle_core::{DType, Device, Tensor};

use crate::config::EstimatorConfig;
use crate::error::{Error, InputError, Result};
use crate::nn::encoding::positional_encoding;
use crate::nn::gine::GraphEdges;
use crate::nn::gps::GpsLayer;
use crate::nn::heads::Heads;
use crate::nn::{DropoutRng, FeatureNorm, Linear, softplus};
use crate::params::ParamStore;
use crate::rng::{Draws, SplitMix64};

/// The scene-graph edge predicates in id order (REFERENCE.md 7): id 0 = "in", id 1 = "near".
pub const DEFAULT_PREDICATES: [&str; 2] = ["in", "near"];

/// Added to var_d before the square root, and to softplus before the reciprocal of the kappa
/// head (REFERENCE.md 2).
pub const HEAD_EPS: f64 = 1e-9;

/// The edge predicates and their text embeddings, [P, d_in] row-major. The table is baked
/// into the ONNX file, so edges cross the contract as predicate ids only.
#[derive(Clone, Debug, PartialEq)]
pub struct EdgeTable {
    names: Vec<String>,
    embeddings: Vec<f32>,
    d_in: usize,
}

impl EdgeTable {
    /// A table from predicate names and their embeddings (one row of `d_in` values per name).
    pub fn new(names: Vec<String>, embeddings: Vec<f32>, d_in: usize) -> Result<Self> {
        if names.is_empty() || embeddings.len() != names.len() * d_in {
            return Err(InputError::Shape {
                input: "edge-predicate table",
                expected: vec![names.len().max(1), d_in],
                got: vec![names.len(), embeddings.len() / d_in.max(1)],
            }
            .into());
        }
        Ok(EdgeTable {
            names,
            embeddings,
            d_in,
        })
    }

    /// A stand-in for an encoder's embeddings: one seeded random unit vector per name. Used by
    /// `lingo-export init` until a model is trained with a real text encoder.
    pub fn placeholder(names: &[&str], d_in: usize, seed: u64) -> Self {
        let mut rng = SplitMix64::new(seed);
        let mut embeddings = Vec::with_capacity(names.len() * d_in);
        for _ in names {
            let row: Vec<f64> = (0..d_in).map(|_| rng.normal()).collect();
            let norm = row.iter().map(|x| x * x).sum::<f64>().sqrt().max(1e-12);
            embeddings.extend(row.iter().map(|x| (x / norm) as f32));
        }
        EdgeTable {
            names: names.iter().map(|s| s.to_string()).collect(),
            embeddings,
            d_in,
        }
    }

    /// Predicate names; a predicate's id is its position.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The embeddings, [P, d_in] row-major.
    pub fn embeddings(&self) -> &[f32] {
        &self.embeddings
    }

    /// Number of predicates P.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// Always false: a table has at least one predicate.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// Embedding size d_in.
    pub fn dim(&self) -> usize {
        self.d_in
    }
}

/// A directed scene-graph edge: node `src` sends a message to node `dst` (for the triplet
/// (u, predicate, v), src = u and dst = v).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GraphEdge {
    /// Source node index.
    pub src: usize,
    /// Destination node index.
    pub dst: usize,
    /// Predicate id (row of the edge table).
    pub predicate: usize,
}

/// The inputs of one relation step, as plain data.
#[derive(Clone, Debug, PartialEq)]
pub struct StepInputs {
    /// Node centres in the model frame, [N].
    pub node_xy: Vec<[f32; 2]>,
    /// Node visual features, [N, d_in] row-major.
    pub node_feat: Vec<f32>,
    /// Reference-phrase embedding, [d_in].
    pub ref_emb: Vec<f32>,
    /// Predicate embedding, [d_in].
    pub pred_emb: Vec<f32>,
    /// Scene-graph edges.
    pub edges: Vec<GraphEdge>,
}

/// The network's outputs for one step; every per-node tensor has N rows.
#[derive(Clone, Debug)]
pub struct StepTensors {
    /// log-softmax over nodes of the weight head, [N].
    pub log_w: Tensor,
    /// softplus of the distance head (model units), [N].
    pub mu_d: Tensor,
    /// softplus of the variance head (model units squared), [N].
    pub var_d: Tensor,
    /// sqrt(var_d + 1e-9), [N].
    pub sigma_d: Tensor,
    /// The raw direction head (x, y), proportional to (cos mu_phi, sin mu_phi), [N, 2].
    pub direction: Tensor,
    /// softplus of the concentration head, [N].
    pub inv_kappa: Tensor,
    /// 1 / (inv_kappa + 1e-9), [N].
    pub kappa: Tensor,
    /// Max over nodes of the last GPS layer's features, the next step's state, [D_H'].
    pub state: Tensor,
}

/// The estimator: projections, GPS layers and heads, with their parameters.
#[derive(Debug)]
pub struct Network {
    pub(crate) config: EstimatorConfig,
    pub(crate) table: EdgeTable,
    pub(crate) params: ParamStore,
    pub(crate) viz_norm: FeatureNorm,
    pub(crate) viz_proj: Linear,
    pub(crate) ref_norm: FeatureNorm,
    pub(crate) ref_proj: Linear,
    pub(crate) pred_norm: FeatureNorm,
    pub(crate) pred_proj: Linear,
    pub(crate) state_proj: Linear,
    pub(crate) layers: Vec<GpsLayer>,
    pub(crate) heads: Heads,
}

impl Network {
    /// Builds the network, taking (or creating) every parameter from `params`.
    pub fn new(config: EstimatorConfig, table: EdgeTable, mut params: ParamStore) -> Result<Self> {
        config.validate()?;
        if table.dim() != config.d_in {
            return Err(InputError::Shape {
                input: "edge-predicate table",
                expected: vec![table.len(), config.d_in],
                got: vec![table.len(), table.dim()],
            }
            .into());
        }
        let (d_in, d_h, d) = (config.d_in, config.d_h, config.d_state());
        let ps = &mut params;
        let viz_norm = FeatureNorm::new(ps, "input.viz_norm", d_in)?;
        let viz_proj = Linear::new(ps, "input.viz_proj", d_in, d_h, false)?;
        let ref_norm = FeatureNorm::new(ps, "input.ref_norm", d_in)?;
        let ref_proj = Linear::new(ps, "input.ref_proj", d_in, d_h, false)?;
        let pred_norm = FeatureNorm::new(ps, "input.pred_norm", d_in)?;
        let pred_proj = Linear::new(ps, "input.pred_proj", d_in, d_h, false)?;
        let state_proj = Linear::new(ps, "input.state_proj", d, d_h, false)?;
        let layers = (0..config.layers)
            .map(|l| {
                GpsLayer::new(
                    ps,
                    &format!("gps.{l}"),
                    d,
                    d_in,
                    config.heads,
                    config.dropout,
                    config.attn_dropout,
                )
            })
            .collect::<Result<Vec<_>>>()?;
        let heads = Heads::new(ps, "heads", d)?;
        params.check_all_used()?;
        Ok(Network {
            config,
            table,
            params,
            viz_norm,
            viz_proj,
            ref_norm,
            ref_proj,
            pred_norm,
            pred_proj,
            state_proj,
            layers,
            heads,
        })
    }

    /// A network with seeded PyTorch-style initial weights, in f32.
    pub fn seeded(config: EstimatorConfig, table: EdgeTable, seed: u64) -> Result<Self> {
        Self::new(config, table, ParamStore::seeded(seed, DType::F32))
    }

    /// The sizes.
    pub fn config(&self) -> &EstimatorConfig {
        &self.config
    }

    /// The edge-predicate table.
    pub fn table(&self) -> &EdgeTable {
        &self.table
    }

    /// The parameters (for the optimiser, saving and the ONNX writer).
    pub fn params(&self) -> &ParamStore {
        &self.params
    }

    /// The state before the first step: zeros of size D_H'.
    pub fn zero_state(&self) -> Result<Tensor> {
        Ok(Tensor::zeros(
            self.config.d_state(),
            self.params.dtype(),
            &Device::Cpu,
        )?)
    }

    fn check(&self, x: &StepInputs, state: &Tensor) -> Result<()> {
        let (n, d_in) = (x.node_xy.len(), self.config.d_in);
        let shape = |input, expected: Vec<usize>, got: Vec<usize>| -> Result<()> {
            if expected == got {
                Ok(())
            } else {
                Err(Error::Input(InputError::Shape {
                    input,
                    expected,
                    got,
                }))
            }
        };
        if n == 0 {
            return Err(InputError::NoNodes.into());
        }
        shape("node_feat", vec![n * d_in], vec![x.node_feat.len()])?;
        shape("ref_emb", vec![d_in], vec![x.ref_emb.len()])?;
        shape("pred_emb", vec![d_in], vec![x.pred_emb.len()])?;
        shape("state", vec![self.config.d_state()], state.dims().to_vec())?;
        for (i, e) in x.edges.iter().enumerate() {
            for node in [e.src, e.dst] {
                if node >= n {
                    return Err(InputError::EdgeNode {
                        edge: i,
                        node: node as i64,
                    }
                    .into());
                }
            }
            if e.predicate >= self.table.len() {
                return Err(InputError::EdgePredicate {
                    edge: i,
                    id: e.predicate as i64,
                }
                .into());
            }
        }
        Ok(())
    }

    /// One relation step. `state` is the previous step's [`StepTensors::state`] (or
    /// [`Network::zero_state`]); a training loop detaches it between steps. `train` supplies
    /// dropout masks; `None` is evaluation mode, the network the ONNX file holds.
    pub fn forward_step(
        &self,
        x: &StepInputs,
        state: &Tensor,
        train: Option<&DropoutRng>,
    ) -> Result<StepTensors> {
        self.check(x, state)?;
        let (dev, dt) = (&Device::Cpu, self.params.dtype());
        let (n, d_in, d_h) = (x.node_xy.len(), self.config.d_in, self.config.d_h);
        let f = |v: &[f32], shape: &[usize]| -> Result<Tensor> {
            Ok(Tensor::from_slice(v, shape, dev)?.to_dtype(dt)?)
        };

        let xy: Vec<f32> = x.node_xy.iter().flatten().copied().collect();
        let pe = positional_encoding(&f(&xy, &[n, 2])?, self.config.k)?;
        let viz = self
            .viz_proj
            .forward(&self.viz_norm.forward(&f(&x.node_feat, &[n, d_in])?)?)?;
        let broadcast =
            |t: Tensor| -> Result<Tensor> { Ok(t.broadcast_as((n, d_h))?.contiguous()?) };
        let r = broadcast(
            self.ref_proj
                .forward(&self.ref_norm.forward(&f(&x.ref_emb, &[1, d_in])?)?)?,
        )?;
        let p = broadcast(
            self.pred_proj
                .forward(&self.pred_norm.forward(&f(&x.pred_emb, &[1, d_in])?)?)?,
        )?;
        let s = broadcast(
            self.state_proj
                .forward(&state.to_dtype(dt)?.unsqueeze(0)?)?,
        )?;
        let mut h = Tensor::cat(&[pe, viz, r, p, s], 1)?;

        let edges = self.edges(&x.edges)?;
        for layer in &self.layers {
            h = layer.forward(&h, &edges, train)?;
        }

        let flat = |t: Tensor| -> Result<Tensor> { Ok(t.flatten_all()?) };
        let log_w = candle_nn::ops::log_softmax(&flat(self.heads.weight.forward(&h)?)?, 0)?;
        let mu_d = softplus(&flat(self.heads.mu_d.forward(&h)?)?)?;
        let var_d = softplus(&flat(self.heads.var_d.forward(&h)?)?)?;
        let sigma_d = (&var_d + HEAD_EPS)?.sqrt()?;
        let direction = self.heads.direction.forward(&h)?;
        let inv_kappa = softplus(&flat(self.heads.inv_kappa.forward(&h)?)?)?;
        let kappa = (&inv_kappa + HEAD_EPS)?.recip()?;
        let state = h.max(0)?;
        Ok(StepTensors {
            log_w,
            mu_d,
            var_d,
            sigma_d,
            direction,
            inv_kappa,
            kappa,
            state,
        })
    }

    /// The edge list as index tensors plus the gathered predicate embeddings.
    fn edges(&self, edges: &[GraphEdge]) -> Result<GraphEdges> {
        let dev = &Device::Cpu;
        let src: Vec<u32> = edges.iter().map(|e| e.src as u32).collect();
        let dst: Vec<u32> = edges.iter().map(|e| e.dst as u32).collect();
        let pred: Vec<u32> = edges.iter().map(|e| e.predicate as u32).collect();
        let table = Tensor::from_slice(
            self.table.embeddings(),
            (self.table.len(), self.config.d_in),
            dev,
        )?
        .to_dtype(self.params.dtype())?;
        let features = table.index_select(&Tensor::from_vec(pred, edges.len(), dev)?, 0)?;
        Ok(GraphEdges {
            src: Tensor::from_vec(src, edges.len(), dev)?,
            dst: Tensor::from_vec(dst, edges.len(), dev)?,
            features,
            count: edges.len(),
        })
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::gradcheck::{assert_gradients, project};

    /// A random scene of `n` nodes with `e` random edges (self-loops and duplicate
    /// destinations allowed), in the model frame.
    pub(crate) fn scene(
        rng: &mut SplitMix64,
        d_in: usize,
        n: usize,
        e: usize,
        predicates: usize,
    ) -> StepInputs {
        let mut vec = |len: usize| -> Vec<f32> { (0..len).map(|_| rng.normal() as f32).collect() };
        let node_feat = vec(n * d_in);
        let ref_emb = vec(d_in);
        let pred_emb = vec(d_in);
        let node_xy = (0..n)
            .map(|_| [rng.uniform_f64(-1.0, 1.0) as f32, rng.uniform_f64(-0.5, 0.5) as f32])
            .collect();
        let edges = (0..e)
            .map(|_| GraphEdge {
                src: rng.below(n),
                dst: rng.below(n),
                predicate: rng.below(predicates),
            })
            .collect();
        StepInputs {
            node_xy,
            node_feat,
            ref_emb,
            pred_emb,
            edges,
        }
    }

    pub(crate) fn small(dtype: DType, seed: u64) -> Result<Network> {
        let mut config = EstimatorConfig::new(6, 4);
        config.k = 2;
        let table = EdgeTable::placeholder(&DEFAULT_PREDICATES, 6, 1);
        let ps = ParamStore::seeded(seed, dtype);
        let est = Network::new(config, table, ps)?;
        est.params.perturb(seed + 1, 0.05)?;
        Ok(est)
    }

    #[test]
    fn output_shapes_and_ranges() -> Result<()> {
        let est = small(DType::F32, 1)?;
        let mut rng = SplitMix64::new(2);
        for (n, e) in [(1, 0), (5, 0), (5, 9)] {
            let x = scene(&mut rng, 6, n, e, 2);
            let out = est.forward_step(&x, &est.zero_state()?, None)?;
            assert_eq!(out.log_w.dims(), &[n]);
            assert_eq!(out.direction.dims(), &[n, 2]);
            assert_eq!(out.state.dims(), &[est.config.d_state()]);
            let w: f32 = out.log_w.exp()?.sum_all()?.to_scalar()?;
            assert!((w - 1.0).abs() < 1e-5);
            assert!(out.sigma_d.min(0)?.to_scalar::<f32>()? > 0.0);
            assert!(out.kappa.min(0)?.to_scalar::<f32>()? > 0.0);
        }
        Ok(())
    }

    #[test]
    fn bad_inputs_are_typed_errors() -> Result<()> {
        let est = small(DType::F32, 1)?;
        let mut rng = SplitMix64::new(3);
        let good = scene(&mut rng, 6, 3, 2, 2);
        let s = est.zero_state()?;
        let mut x = good.clone();
        x.node_xy.clear();
        x.node_feat.clear();
        assert!(matches!(
            est.forward_step(&x, &s, None),
            Err(Error::Input(InputError::NoNodes))
        ));
        let mut x = good.clone();
        x.ref_emb.pop();
        assert!(matches!(
            est.forward_step(&x, &s, None),
            Err(Error::Input(InputError::Shape {
                input: "ref_emb",
                ..
            }))
        ));
        let mut x = good.clone();
        x.edges.push(GraphEdge {
            src: 0,
            dst: 3,
            predicate: 0,
        });
        assert!(matches!(
            est.forward_step(&x, &s, None),
            Err(Error::Input(InputError::EdgeNode { edge: 2, node: 3 }))
        ));
        let mut x = good.clone();
        x.edges.push(GraphEdge {
            src: 0,
            dst: 1,
            predicate: 2,
        });
        assert!(matches!(
            est.forward_step(&x, &s, None),
            Err(Error::Input(InputError::EdgePredicate { edge: 2, id: 2 }))
        ));
        let short = Tensor::zeros(3, DType::F32, &Device::Cpu)?;
        assert!(matches!(
            est.forward_step(&good, &short, None),
            Err(Error::Input(InputError::Shape { input: "state", .. }))
        ));
        Ok(())
    }

    #[test]
    fn every_output_has_correct_gradients_through_the_whole_network() -> Result<()> {
        let est = small(DType::F64, 4)?;
        let mut rng = SplitMix64::new(5);
        let x = scene(&mut rng, 6, 4, 6, 2);
        // A non-zero previous state, so that the state projection receives a gradient.
        let state = est
            .forward_step(&x, &est.zero_state()?, None)?
            .state
            .detach();
        let f = || {
            let o = est.forward_step(&x, &state, None)?;
            let parts = [
                project(&o.log_w, 1)?,
                project(&o.mu_d, 2)?,
                project(&o.sigma_d, 3)?,
                project(&o.direction, 4)?,
                project(&o.kappa, 5)?,
                project(&o.state, 6)?,
            ];
            let mut total = parts[0].clone();
            for p in &parts[1..] {
                total = total.add(p)?;
            }
            Ok(total)
        };
        assert_gradients(est.params.named(), &f, 1e-4)
    }
}
