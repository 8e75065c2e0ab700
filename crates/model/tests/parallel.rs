//! Coarse-grained parallelism (`model::parallel`) changes nothing but the speed:
//! - `GraspDenoiser::predict_noise_parallel` (chunks of `INFERENCE_CHUNK` grasps on rayon's
//!   workers) returns the rows of one whole-batch `predict_noise` call, with the same bits on one
//!   thread as on three;
//! - `sum_gradients` (one graph and backward pass per part) gives the value and gradient of the
//!   summed loss built as one graph;
//! - training updates (the batch's objects side by side) are the same bits on one thread as on
//!   three.

mod common;

use candle_core::{DType, Device, Tensor, Var};
use common::{cloud, grasp, hand, normaliser, rng, tiny_raw};
use gatr::ParamStore;
use model::normalise::centroid;
use model::{
    sum_gradients, GraspDataset, GraspDenoiser, ModelConfig, TrainConfig, Trainer, INFERENCE_CHUNK,
};

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
}

#[test]
fn chunked_prediction_matches_the_whole_batch_on_any_thread_count() {
    let mut cfg = ModelConfig::tiny(64);
    cfg.keypoints = true;
    cfg.surface = true;
    let store = ParamStore::new(11);
    let norm = normaliser(0.3);
    let model = GraspDenoiser::new(
        store.var_builder(DType::F32, &Device::Cpu),
        &cfg,
        &norm,
        Some(hand()),
    )
    .unwrap();
    let mut r = rng(3);
    let centre = [0.1, 0.2, -0.1];
    let cl = cloud(&mut r, 64, centre);
    let c = centroid(&cl);
    let pts: Vec<[f32; 3]> = cl.iter().map(|&p| norm.normalise_point(p, c)).collect();
    let tokens = model.encode(&pts).unwrap();
    // two full chunks and a partial one
    let b = 2 * INFERENCE_CHUNK + 5;
    let x: Vec<f32> = (0..b)
        .flat_map(|_| norm.normalise(&grasp(&mut r, centre), c).unwrap())
        .collect();
    let t: Vec<usize> = (0..b).map(|i| (i * 37) % 100).collect();

    let whole = model
        .predict_noise(&tokens, &x, &t)
        .unwrap()
        .flatten_all()
        .unwrap()
        .to_vec1::<f32>()
        .unwrap();
    let on = |threads: usize| {
        pool(threads).install(|| model.predict_noise_parallel(&tokens, &x, &t).unwrap())
    };
    let one = on(1);
    assert_eq!(one.len(), whole.len());
    let worst = one
        .iter()
        .zip(&whole)
        .map(|(a, w)| (a - w).abs() / w.abs().max(1.0))
        .fold(0f32, f32::max);
    assert!(
        worst <= 1e-6,
        "chunked rows differ from the whole batch by {worst}"
    );
    assert_eq!(one, on(3), "the result depends on the thread count");
    // a batch whose length does not split into rows reaches the network's own check
    assert!(model.predict_noise_parallel(&tokens, &x[1..], &t).is_err());
}

/// `L_i = v_0 * sum((w * a_i)^2) + v_1 * a_i[0]`, without the `v_1` term for part 1 (so a
/// parameter may be missing from a part's graph).
fn part_loss(w: &Var, v: &Var, (i, a): &(usize, [f64; 3])) -> model::Result<Tensor> {
    let a = Tensor::new(a, &Device::Cpu)?;
    let v0 = v.as_tensor().narrow(0, 0, 1)?.squeeze(0)?;
    let mut l = w.as_tensor().mul(&a)?.sqr()?.sum_all()?.mul(&v0)?;
    if *i != 1 {
        let v1 = v.as_tensor().narrow(0, 1, 1)?.squeeze(0)?;
        l = (l + v1.mul(&a.narrow(0, 0, 1)?.squeeze(0)?)?)?;
    }
    Ok(l)
}

#[test]
fn summed_part_gradients_equal_the_gradient_of_the_summed_loss() {
    let w = Var::from_vec(vec![0.5f64, -1.5, 2.0], 3, &Device::Cpu).unwrap();
    let v = Var::from_vec(vec![0.25f64, 3.0], 2, &Device::Cpu).unwrap();
    let params = vec![("w".to_string(), w.clone()), ("v".to_string(), v.clone())];
    let parts: Vec<(usize, [f64; 3])> = [[1.0, 2.0, -1.0], [0.3, -0.7, 4.0], [-2.0, 0.1, 0.5]]
        .into_iter()
        .enumerate()
        .collect();
    let (value, grads, extras) = pool(3)
        .install(|| {
            sum_gradients(&parts, &params, |p| {
                Ok::<_, model::ModelError>((part_loss(&w, &v, p)?, p.0))
            })
        })
        .unwrap();
    assert_eq!(extras, [0, 1, 2], "extras out of part order");

    let mut whole = part_loss(&w, &v, &parts[0]).unwrap();
    for p in &parts[1..] {
        whole = (whole + part_loss(&w, &v, p).unwrap()).unwrap();
    }
    let expected = whole.backward().unwrap();
    let total = whole.to_scalar::<f64>().unwrap();
    assert!(
        (value - total).abs() <= 1e-12 * total.abs(),
        "{value} vs {total}"
    );
    for (name, p) in &params {
        let a = grads.get(p.as_tensor()).unwrap().to_vec1::<f64>().unwrap();
        let b = expected
            .get(p.as_tensor())
            .unwrap()
            .to_vec1::<f64>()
            .unwrap();
        for (x, y) in a.iter().zip(&b) {
            assert!(
                (x - y).abs() <= 1e-12 * y.abs().max(1.0),
                "{name}: {a:?} vs {b:?}"
            );
        }
    }
}

#[test]
fn training_updates_do_not_depend_on_the_thread_count() {
    let cfg = ModelConfig::tiny(64);
    let raw = tiny_raw(1, 3, 5, 64);
    let norm = GraspDataset::fit_normaliser(&raw, hand().limits()).unwrap();
    let data = GraspDataset::new(&raw, norm).unwrap();
    let mut tc = TrainConfig::new(4, 3);
    tc.objects_per_batch = 3;
    tc.grasps_per_object = 4;
    let run = |threads: usize| {
        pool(threads).install(|| {
            let mut t = Trainer::new(&cfg, tc.clone(), data.clone(), hand()).unwrap();
            (0..3)
                .map(|_| {
                    let r = t.train_step().unwrap();
                    (r.loss, r.grad_norm)
                })
                .collect::<Vec<_>>()
        })
    };
    let one = run(1);
    assert!(
        one.iter().all(|(l, g)| l.is_finite() && *g > 0.0),
        "{one:?}"
    );
    assert_eq!(one, run(3));
}
