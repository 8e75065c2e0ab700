//! Coarse-grained parallelism over units the networks treat independently.
//!
//! At this project's sizes (64 grasps of one object, a few hundred tokens) a single tensor op is
//! too small for its own threads to pay, so one network call ran as fast on one core as on two.
//! Independent units run side by side instead: chunks of grasps at sampling
//! ([`predict_in_chunks`]) and the objects of a training batch, each with its own graph and
//! backward pass ([`sum_gradients`]). Both combine their parts in a fixed order, so results do
//! not depend on the thread count.

use candle_core::backprop::GradStore;
use candle_core::{DType, Tensor, Var};
use rayon::prelude::*;

/// Grasps per network call in [`predict_in_chunks`].
///
/// At sampling sizes (64 grasps, a few hundred tokens) each tensor op is too small for its own
/// threads to pay: one call of the shipped model took ~135 ms on one thread and on two. Chunks of
/// 16 grasps run side by side on rayon's workers keep both cores busy instead (100 ancestral
/// steps for 64 grasps: 14.1 s -> 7.4 s on 2 cores). The chunk is fixed, not derived from the
/// thread count, so the result does not depend on it.
pub const INFERENCE_CHUNK: usize = 16;

/// The rows `predict(x, t)` of an epsilon network that treats each grasp on its own (its tokens
/// see only each other and the object), computed over chunks of [`INFERENCE_CHUNK`] grasps on
/// rayon's workers and concatenated in order. `x` holds `t.len()` rows of equal length; inputs
/// that do not split so go to `predict` whole, for it to report.
pub fn predict_in_chunks<E: Send>(
    x: &[f32],
    t: &[usize],
    predict: impl Fn(&[f32], &[usize]) -> Result<Vec<f32>, E> + Sync,
) -> Result<Vec<f32>, E> {
    if t.len() <= INFERENCE_CHUNK || !x.len().is_multiple_of(t.len()) {
        return predict(x, t);
    }
    let d = x.len() / t.len();
    let rows = x
        .par_chunks(INFERENCE_CHUNK * d)
        .zip(t.par_chunks(INFERENCE_CHUNK))
        .map(|(x, t)| predict(x, t))
        .collect::<Result<Vec<_>, E>>()?;
    Ok(rows.concat())
}

/// The value and the parameter gradients of `L = sum_i loss(parts[i])`, with each part's extra
/// output `A` (in part order).
///
/// Each part's loss is built and back-propagated on its own (on rayon's workers), its gradients
/// with respect to `params` kept and the rest of its graph dropped; then the gradients are summed
/// in part order, `((g_0 + g_1) + g_2) + ...`, and so is the value (in f64). The parts must share
/// nothing but the parameters (in training: one object each, its encoder pass included).
pub fn sum_gradients<T, A, E>(
    parts: &[T],
    params: &[(String, Var)],
    loss: impl Fn(&T) -> Result<(Tensor, A), E> + Sync,
) -> Result<(f64, GradStore, Vec<A>), E>
where
    T: Sync,
    A: Send,
    E: From<candle_core::Error> + Send,
{
    let per_part = parts
        .par_iter()
        .map(|part| {
            let (l, extra) = loss(part)?;
            let value = l.to_dtype(DType::F64)?.to_scalar::<f64>()?;
            let grads = l.backward()?;
            let kept: Vec<Option<Tensor>> = params
                .iter()
                .map(|(_, p)| grads.get(p.as_tensor()).cloned())
                .collect();
            Ok((value, kept, extra))
        })
        .collect::<Result<Vec<_>, E>>()?;
    let mut total = 0.0;
    let mut extras = Vec::with_capacity(per_part.len());
    let mut sums: Vec<Option<Tensor>> = vec![None; params.len()];
    for (value, kept, extra) in per_part {
        total += value;
        extras.push(extra);
        for (sum, g) in sums.iter_mut().zip(kept) {
            *sum = match (sum.take(), g) {
                (Some(a), Some(g)) => Some((a + g)?),
                (a, g) => a.or(g),
            };
        }
    }
    let mut store = GradStore::default();
    for ((_, p), g) in params.iter().zip(sums) {
        if let Some(g) = g {
            store.insert(p.as_tensor(), g);
        }
    }
    Ok((total, store, extras))
}
