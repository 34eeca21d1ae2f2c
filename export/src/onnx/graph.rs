//! The estimator's evaluation-mode network as ONNX nodes, op for op the same computation as
//! [`crate::Network::forward_step`] (docs/onnx-contract.md lists the inputs and outputs).

use candle_core::{DType, Tensor};
use tract_onnx::pb::GraphProto;

use super::builder::{Dim, Elem, GraphBuilder, f32_tensor, float, int, ints, string, tensor};
use crate::error::Result;
use crate::estimator::{Network, HEAD_EPS};
use crate::nn::attention::Attention;
use crate::nn::encoding::frequencies;
use crate::nn::gine::Gine;
use crate::nn::gps::GpsLayer;
use crate::nn::heads::Head;
use crate::nn::{FeatureNorm, GraphNorm, LEAKY_SLOPE, LN_EPS, Linear};

/// Names of the graph inputs, in order.
pub const INPUTS: [&str; 7] = [
    "node_xy",
    "node_feat",
    "ref_emb",
    "pred_emb",
    "state_in",
    "edge_index",
    "edge_pred",
];
/// Names of the graph outputs, in order.
pub const OUTPUTS: [&str; 6] = [
    "log_w",
    "mu_d",
    "sigma_d",
    "direction",
    "kappa",
    "state_out",
];

fn values(t: &Tensor) -> Result<Vec<f32>> {
    Ok(t.to_dtype(DType::F32)?.flatten_all()?.to_vec1::<f32>()?)
}

/// Emits the network into a graph.
pub(crate) fn build(est: &Network) -> Result<GraphProto> {
    let c = est.config();
    let (d_in, d) = (c.d_in, c.d_state());
    let mut b = GraphBuilder::default();
    let (n, e) = (Dim::Sym("N"), Dim::Sym("E"));
    let xy = b.input(INPUTS[0], Elem::F32, &[n, Dim::Fixed(2)]);
    let feat = b.input(INPUTS[1], Elem::F32, &[n, Dim::Fixed(d_in)]);
    let ref_emb = b.input(INPUTS[2], Elem::F32, &[Dim::Fixed(d_in)]);
    let pred_emb = b.input(INPUTS[3], Elem::F32, &[Dim::Fixed(d_in)]);
    let state_in = b.input(INPUTS[4], Elem::F32, &[Dim::Fixed(d)]);
    let edge_index = b.input(INPUTS[5], Elem::I64, &[Dim::Fixed(2), e]);
    let edge_pred = b.input(INPUTS[6], Elem::I64, &[e]);
    b.output(OUTPUTS[0], Elem::F32, &[n]);
    b.output(OUTPUTS[1], Elem::F32, &[n]);
    b.output(OUTPUTS[2], Elem::F32, &[n]);
    b.output(OUTPUTS[3], Elem::F32, &[n, Dim::Fixed(2)]);
    b.output(OUTPUTS[4], Elem::F32, &[n]);
    b.output(OUTPUTS[5], Elem::F32, &[Dim::Fixed(d)]);

    // Positional encoding: [xy, sin(f xy), cos(f xy)] with the frequencies tiled per axis.
    let reps = b.i64s("pe.repeats", &[2], &[1, c.k as i64]);
    let tiled = b.op("Tile", &[&xy, &reps], vec![], None);
    let freq = b.f32s("pe.freq", &[2 * c.k], &frequencies(c.k));
    let angles = b.op("Mul", &[&tiled, &freq], vec![], None);
    let sin = b.op("Sin", &[&angles], vec![], None);
    let cos = b.op("Cos", &[&angles], vec![], None);
    let pe = b.op("Concat", &[&xy, &sin, &cos], vec![int("axis", 1)], None);

    // Projections; the per-step vectors become [1, D_H] rows broadcast to [N, D_H].
    let viz = feature_norm(&mut b, &feat, &est.viz_norm)?;
    let viz = linear(&mut b, &viz, &est.viz_proj, None)?;
    let row_in = b.i64s("shape.row_in", &[2], &[1, d_in as i64]);
    let row_state = b.i64s("shape.row_state", &[2], &[1, d as i64]);
    let r = b.op("Reshape", &[&ref_emb, &row_in], vec![], None);
    let r = feature_norm(&mut b, &r, &est.ref_norm)?;
    let r = linear(&mut b, &r, &est.ref_proj, None)?;
    let p = b.op("Reshape", &[&pred_emb, &row_in], vec![], None);
    let p = feature_norm(&mut b, &p, &est.pred_norm)?;
    let p = linear(&mut b, &p, &est.pred_proj, None)?;
    let s = b.op("Reshape", &[&state_in, &row_state], vec![], None);
    let s = linear(&mut b, &s, &est.state_proj, None)?;
    let shape = b.op("Shape", &[&xy], vec![], None);
    let first = b.i64s("idx.first", &[1], &[0]);
    let count = b.op("Gather", &[&shape, &first], vec![int("axis", 0)], None);
    let one = b.i64s("shape.one", &[1], &[1]);
    let n_by_1 = b.op("Concat", &[&count, &one], vec![int("axis", 0)], None);
    let r = b.op("Expand", &[&r, &n_by_1], vec![], None);
    let p = b.op("Expand", &[&p, &n_by_1], vec![], None);
    let s = b.op("Expand", &[&s, &n_by_1], vec![], None);
    let mut h = b.op(
        "Concat",
        &[&pe, &viz, &r, &p, &s],
        vec![int("axis", 1)],
        None,
    );

    // Edges: source and destination rows of edge_index, and the baked predicate embeddings.
    let zero_i = b.i64s("idx.zero", &[], &[0]);
    let one_i = b.i64s("idx.one", &[], &[1]);
    let src = b.op(
        "Gather",
        &[&edge_index, &zero_i],
        vec![int("axis", 0)],
        None,
    );
    let dst = b.op("Gather", &[&edge_index, &one_i], vec![int("axis", 0)], None);
    let axis1 = b.i64s("axes.one", &[1], &[1]);
    let dst = b.op("Unsqueeze", &[&dst, &axis1], vec![], None);
    let table = b.f32s(
        "edge_predicate_table",
        &[est.table().len(), d_in],
        est.table().embeddings(),
    );
    let edge_feat = b.op("Gather", &[&table, &edge_pred], vec![int("axis", 0)], None);
    let edges = Edges {
        src,
        dst,
        feat: edge_feat,
    };

    for layer in &est.layers {
        h = gps(&mut b, &h, &edges, layer, d)?;
    }

    let heads = &est.heads;
    let flat_shape = b.i64s("shape.flat", &[1], &[-1]);
    let w = head(&mut b, &h, &heads.weight, None)?;
    let w = b.op("Reshape", &[&w, &flat_shape], vec![], None);
    b.op("LogSoftmax", &[&w], vec![int("axis", 0)], Some(OUTPUTS[0]));
    let mu = head(&mut b, &h, &heads.mu_d, None)?;
    let mu = b.op("Reshape", &[&mu, &flat_shape], vec![], None);
    softplus(&mut b, &mu, Some(OUTPUTS[1]));
    let var = head(&mut b, &h, &heads.var_d, None)?;
    let var = b.op("Reshape", &[&var, &flat_shape], vec![], None);
    let var = softplus(&mut b, &var, None);
    let eps = b.scalar("head.eps", HEAD_EPS as f32);
    let var = b.op("Add", &[&var, &eps], vec![], None);
    b.op("Sqrt", &[&var], vec![], Some(OUTPUTS[2]));
    head(&mut b, &h, &heads.direction, Some(OUTPUTS[3]))?;
    let ik = head(&mut b, &h, &heads.inv_kappa, None)?;
    let ik = b.op("Reshape", &[&ik, &flat_shape], vec![], None);
    let ik = softplus(&mut b, &ik, None);
    let ik = b.op("Add", &[&ik, &eps], vec![], None);
    b.op("Reciprocal", &[&ik], vec![], Some(OUTPUTS[4]));
    b.op(
        "ReduceMax",
        &[&h],
        vec![ints("axes", &[0]), int("keepdims", 0)],
        Some(OUTPUTS[5]),
    );

    Ok(b.finish("lingo_estimator"))
}

/// The edge values shared by every GINE layer.
struct Edges {
    src: String,
    dst: String,
    feat: String,
}

/// Gemm with the [out, in] weight (transB = 1) and the bias, if any.
fn linear(b: &mut GraphBuilder, x: &str, lin: &Linear, out: Option<&str>) -> Result<String> {
    let dims = lin.weight.dims().to_vec();
    let w = b.f32s("weight", &dims, &values(&lin.weight)?);
    let mut inputs = vec![x.to_string(), w];
    if let Some(bias) = &lin.bias {
        inputs.push(b.f32s("bias", &[dims[0]], &values(bias)?));
    }
    let refs: Vec<&str> = inputs.iter().map(String::as_str).collect();
    Ok(b.op("Gemm", &refs, vec![int("transB", 1)], out))
}

fn leaky(b: &mut GraphBuilder, x: &str) -> String {
    b.op(
        "LeakyRelu",
        &[x],
        vec![float("alpha", LEAKY_SLOPE as f32)],
        None,
    )
}

/// softplus as `relu(x) + log(u) - ((u - 1) - t) / u`, t = exp(-|x|), u = 1 + t: the formula
/// of [`crate::nn::softplus`], because ONNX's Softplus (in tract: log(exp(x) + 1)) loses the
/// tails.
fn softplus(b: &mut GraphBuilder, x: &str, out: Option<&str>) -> String {
    let one = b.scalar("softplus.one", 1.0);
    let a = b.op("Abs", &[x], vec![], None);
    let a = b.op("Neg", &[&a], vec![], None);
    let t = b.op("Exp", &[&a], vec![], None);
    let u = b.op("Add", &[&t, &one], vec![], None);
    let um1 = b.op("Sub", &[&u, &one], vec![], None);
    let err = b.op("Sub", &[&um1, &t], vec![], None);
    let corr = b.op("Div", &[&err, &u], vec![], None);
    let lg = b.op("Log", &[&u], vec![], None);
    let l1p = b.op("Sub", &[&lg, &corr], vec![], None);
    let relu = b.op("Relu", &[x], vec![], None);
    b.op("Add", &[&relu, &l1p], vec![], out)
}

fn feature_norm(b: &mut GraphBuilder, x: &str, n: &FeatureNorm) -> Result<String> {
    let d = n.weight.dims()[0];
    let w = b.f32s("ln.weight", &[d], &values(&n.weight)?);
    let bias = b.f32s("ln.bias", &[d], &values(&n.bias)?);
    Ok(b.op(
        "LayerNormalization",
        &[x, &w, &bias],
        vec![int("axis", -1), float("epsilon", LN_EPS as f32)],
        None,
    ))
}

/// One mean and one variance over the whole [N, d] tensor, then the per-channel affine.
fn graph_norm(b: &mut GraphBuilder, x: &str, n: &GraphNorm) -> Result<String> {
    let d = n.weight.dims()[0];
    let all = || vec![ints("axes", &[0, 1]), int("keepdims", 1)];
    let mean = b.op("ReduceMean", &[x], all(), None);
    let xc = b.op("Sub", &[x, &mean], vec![], None);
    let sq = b.op("Mul", &[&xc, &xc], vec![], None);
    let var = b.op("ReduceMean", &[&sq], all(), None);
    let eps = b.scalar("gn.eps", LN_EPS as f32);
    let var = b.op("Add", &[&var, &eps], vec![], None);
    let sd = b.op("Sqrt", &[&var], vec![], None);
    let y = b.op("Div", &[&xc, &sd], vec![], None);
    let w = b.f32s("gn.weight", &[d], &values(&n.weight)?);
    let bias = b.f32s("gn.bias", &[d], &values(&n.bias)?);
    let y = b.op("Mul", &[&y, &w], vec![], None);
    Ok(b.op("Add", &[&y, &bias], vec![], None))
}

/// GINE: messages ReLU(x_src + W_e e + b_e) summed into their destinations with ScatterND
/// (reduction "add", honoured by tract from 0.23), then the node MLP.
fn gine(b: &mut GraphBuilder, x: &str, edges: &Edges, g: &Gine) -> Result<String> {
    let xs = b.op("Gather", &[x, &edges.src], vec![int("axis", 0)], None);
    let el = linear(b, &edges.feat, &g.edge, None)?;
    let m = b.op("Add", &[&xs, &el], vec![], None);
    let m = b.op("Relu", &[&m], vec![], None);
    let shape = b.op("Shape", &[x], vec![], None);
    let zeros = b.op(
        "ConstantOfShape",
        &[&shape],
        vec![tensor("value", f32_tensor("zero", &[1], &[0.0]))],
        None,
    );
    let agg = b.op(
        "ScatterND",
        &[&zeros, &edges.dst, &m],
        vec![string("reduction", "add")],
        None,
    );
    let h = b.op("Add", &[x, &agg], vec![], None);
    let h = linear(b, &h, &g.mlp1, None)?;
    let h = leaky(b, &h);
    linear(b, &h, &g.mlp2, None)
}

fn attention(b: &mut GraphBuilder, x: &str, a: &Attention, d: usize) -> Result<String> {
    let heads = a.heads as i64;
    let dh = (d / a.heads) as i64;
    let split = b.i64s("shape.heads", &[3], &[-1, heads, dh]);
    let merge = b.i64s("shape.merge", &[2], &[-1, d as i64]);
    let q = linear(b, x, &a.q, None)?;
    let k = linear(b, x, &a.k, None)?;
    let v = linear(b, x, &a.v, None)?;
    let q = b.op("Reshape", &[&q, &split], vec![], None);
    let q = b.op("Transpose", &[&q], vec![ints("perm", &[1, 0, 2])], None);
    let k = b.op("Reshape", &[&k, &split], vec![], None);
    let k = b.op("Transpose", &[&k], vec![ints("perm", &[1, 2, 0])], None);
    let v = b.op("Reshape", &[&v, &split], vec![], None);
    let v = b.op("Transpose", &[&v], vec![ints("perm", &[1, 0, 2])], None);
    let scores = b.op("MatMul", &[&q, &k], vec![], None);
    let scale = b.scalar("attn.scale", a.scale(d) as f32);
    let scores = b.op("Mul", &[&scores, &scale], vec![], None);
    let weights = b.op("Softmax", &[&scores], vec![int("axis", -1)], None);
    let o = b.op("MatMul", &[&weights, &v], vec![], None);
    let o = b.op("Transpose", &[&o], vec![ints("perm", &[1, 0, 2])], None);
    let o = b.op("Reshape", &[&o, &merge], vec![], None);
    linear(b, &o, &a.out, None)
}

fn gps(b: &mut GraphBuilder, x: &str, edges: &Edges, l: &GpsLayer, d: usize) -> Result<String> {
    let local = gine(b, x, edges, &l.gine)?;
    let local = b.op("Add", &[&local, x], vec![], None);
    let local = graph_norm(b, &local, &l.norm_local)?;
    let global = attention(b, x, &l.attn, d)?;
    let global = b.op("Add", &[&global, x], vec![], None);
    let global = graph_norm(b, &global, &l.norm_attn)?;
    let h = b.op("Add", &[&local, &global], vec![], None);
    let ff = linear(b, &h, &l.ff1, None)?;
    let ff = leaky(b, &ff);
    let ff = linear(b, &ff, &l.ff2, None)?;
    let h = b.op("Add", &[&h, &ff], vec![], None);
    graph_norm(b, &h, &l.norm_out)
}

fn head(b: &mut GraphBuilder, x: &str, h: &Head, out: Option<&str>) -> Result<String> {
    let y = linear(b, x, &h.l1, None)?;
    let y = leaky(b, &y);
    linear(b, &y, &h.l2, out)
}
