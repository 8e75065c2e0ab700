//! A seeded parameter store for [`VarBuilder`]: candle's CPU random generator cannot be seeded, so
//! fresh parameters are drawn here with ChaCha8 from one seed, in construction order. Same seed,
//! same construction order, same parameters.

use candle_core::{DType, Device, Result, Shape, Tensor, Var};
use candle_nn::{Init, VarBuilder, VarMap};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::{Arc, Mutex};

/// Trainable parameters held in a [`VarMap`] (for optimisers and safetensors), created on first
/// request with a seeded generator.
#[derive(Clone)]
pub struct ParamStore {
    vars: VarMap,
    rng: Arc<Mutex<ChaCha8Rng>>,
}

impl ParamStore {
    /// An empty store whose fresh parameters are drawn from `seed`.
    pub fn new(seed: u64) -> Self {
        Self {
            vars: VarMap::new(),
            rng: Arc::new(Mutex::new(ChaCha8Rng::seed_from_u64(seed))),
        }
    }

    /// The variables (for an optimiser, `save`, `load`).
    pub fn var_map(&self) -> &VarMap {
        &self.vars
    }

    /// A [`VarBuilder`] that creates its parameters in this store.
    pub fn var_builder(&self, dtype: DType, device: &Device) -> VarBuilder<'static> {
        VarBuilder::from_backend(Box::new(self.clone()), dtype, device.clone())
    }

    fn draw(&self, shape: &Shape, init: Init, dtype: DType, dev: &Device) -> Result<Tensor> {
        let n = shape.elem_count();
        let mut rng = self.rng.lock().map_err(|_| {
            candle_core::Error::Msg("ParamStore: the generator lock is poisoned".into())
        })?;
        let values: Vec<f64> = match init {
            Init::Const(c) => vec![c; n],
            Init::Uniform { lo, up } => (0..n).map(|_| rng.random_range(lo..=up)).collect(),
            Init::Randn { mean, stdev } => (0..n)
                .map(|_| {
                    mean + stdev
                        * rand_distr::Distribution::<f64>::sample(
                            &rand_distr::StandardNormal,
                            &mut *rng,
                        )
                })
                .collect(),
            Init::Kaiming {
                dist,
                fan,
                non_linearity,
            } => {
                let std = non_linearity.gain() / (fan.for_shape(shape) as f64).sqrt();
                match dist {
                    candle_nn::init::NormalOrUniform::Uniform => {
                        let b = 3f64.sqrt() * std;
                        (0..n).map(|_| rng.random_range(-b..=b)).collect()
                    }
                    candle_nn::init::NormalOrUniform::Normal => (0..n)
                        .map(|_| {
                            std * rand_distr::Distribution::<f64>::sample(
                                &rand_distr::StandardNormal,
                                &mut *rng,
                            )
                        })
                        .collect(),
                }
            }
        };
        Tensor::from_vec(values, shape, dev)?.to_dtype(dtype)
    }
}

impl candle_nn::var_builder::SimpleBackend for ParamStore {
    fn get(&self, s: Shape, name: &str, h: Init, dtype: DType, dev: &Device) -> Result<Tensor> {
        let mut data = self.vars.data().lock().map_err(|_| {
            candle_core::Error::Msg("ParamStore: the variable lock is poisoned".into())
        })?;
        if let Some(var) = data.get(name) {
            if var.shape() != &s {
                candle_core::bail!(
                    "ParamStore: {name} has shape {:?}, requested {s:?}",
                    var.shape()
                );
            }
            return var.as_tensor().to_dtype(dtype);
        }
        let var = Var::from_tensor(&self.draw(&s, h, dtype, dev)?)?;
        let t = var.as_tensor().clone();
        data.insert(name.to_string(), var);
        Ok(t)
    }

    fn get_unchecked(&self, name: &str, dtype: DType, _dev: &Device) -> Result<Tensor> {
        let data = self.vars.data().lock().map_err(|_| {
            candle_core::Error::Msg("ParamStore: the variable lock is poisoned".into())
        })?;
        match data.get(name) {
            Some(v) => v.as_tensor().to_dtype(dtype),
            None => candle_core::bail!("ParamStore: no parameter named {name}"),
        }
    }

    fn contains_tensor(&self, name: &str) -> bool {
        self.vars
            .data()
            .lock()
            .map(|d| d.contains_key(name))
            .unwrap_or(false)
    }
}
