//! Forward + backward medians of the sub-layers of one GATr self-attention block over
//! `[1 object, 512 tokens, 16 mv + 32 scalar channels]`, inputs tracked as in a middle layer
//! (`cargo bench -p gatr --bench layers`): where the block's time goes.

use candle_core::{DType, Device, Result, Tensor, Var};
use gatr::{EquiLayerNorm, GatrBlock, GatrConfig, GeoMlp, ParamStore, SelfAttention};
use std::time::Instant;

#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

const C: usize = 16;
const S: usize = 32;
const N: usize = 512;

/// Median milliseconds of `f` over `iters` runs after two warm-ups.
fn median_ms(iters: usize, f: &mut dyn FnMut() -> Result<()>) -> Result<f64> {
    f()?;
    f()?;
    let mut t = Vec::with_capacity(iters);
    for _ in 0..iters {
        let s = Instant::now();
        f()?;
        t.push(s.elapsed().as_secs_f64() * 1e3);
    }
    t.sort_by(|a, b| a.total_cmp(b));
    Ok(t[iters / 2])
}

fn loss(mv: &Tensor, s: &Tensor) -> Result<Tensor> {
    mv.sqr()?.sum_all()? + s.sqr()?.sum_all()?
}

fn main() -> Result<()> {
    let candle_threads = gatr::threads::single_candle_pool();
    let dev = Device::Cpu;
    let cfg = GatrConfig::new(C, S, 8);
    let store = ParamStore::new(0);
    let vb = store.var_builder(DType::F32, &dev);
    let mv = Var::randn(0f32, 1.0, (1, N, C, 16), &dev)?;
    let s = Var::randn(0f32, 1.0, (1, N, S), &dev)?;
    let reference = gatr::reference::data_reference(mv.as_tensor())?;
    let block = GatrBlock::new(vb.pp("block"), cfg)?;
    let attention = SelfAttention::new(vb.pp("attention"), cfg)?;
    let mlp = GeoMlp::new(vb.pp("mlp"), cfg)?;
    let norm = EquiLayerNorm::default();
    let iters = 15;
    let rows: Vec<(&str, f64)> = vec![
        (
            "EquiLayerNorm",
            median_ms(iters, &mut || {
                let (a, b) = norm.forward(&mv, Some(&s))?;
                let b = b.ok_or_else(|| candle_core::Error::Msg("no scalars".into()))?;
                loss(&a, &b)?.backward().map(|_| ())
            })?,
        ),
        (
            "SelfAttention",
            median_ms(iters, &mut || {
                let (a, b) = attention.forward(&mv, &s)?;
                loss(&a, &b)?.backward().map(|_| ())
            })?,
        ),
        (
            "GeoMlp",
            median_ms(iters, &mut || {
                let (a, b) = mlp.forward(&mv, &s, &reference)?;
                loss(&a, &b)?.backward().map(|_| ())
            })?,
        ),
        (
            "GatrBlock",
            median_ms(iters, &mut || {
                let (a, b) = block.forward(&mv, &s, &reference)?;
                loss(&a, &b)?.backward().map(|_| ())
            })?,
        ),
    ];
    println!(
        "fwd+bwd, f32, [1 x {N} tokens, {C} mv + {S} s], {} rayon threads, CANDLE_NUM_THREADS={candle_threads}, median of {iters}",
        rayon::current_num_threads()
    );
    for (name, ms) in rows {
        println!("{name:<16} {ms:>9.2} ms");
    }
    Ok(())
}
