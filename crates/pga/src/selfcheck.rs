//! A self-check of the algebra on the running machine: identities and equivariance under random
//! Pin(3,0,1) elements, and the SIMD kernel the CPU dispatches to against the scalar products.
//! `gagrasp selftest` prints it; a user runs it to trust a build on new hardware.

use crate::embed;
use crate::kernel::{bilinear_batch, Product};
use crate::multivector::Multivector;
use crate::versor::Versor;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// One checked property: the worst relative error over all trials, against its tolerance.
#[derive(Clone, Debug, PartialEq)]
pub struct Check {
    /// What was checked.
    pub name: &'static str,
    /// Largest relative error seen.
    pub max_error: f64,
    /// The tolerance it must stay under.
    pub tolerance: f64,
}

impl Check {
    /// Whether the property held.
    pub fn passed(&self) -> bool {
        self.max_error <= self.tolerance
    }
}

fn rel(a: &Multivector<f64>, b: &Multivector<f64>) -> f64 {
    (*a - *b).max_abs() / 1f64.max(a.max_abs()).max(b.max_abs())
}

fn random_mv(rng: &mut ChaCha8Rng) -> Multivector<f64> {
    Multivector(core::array::from_fn(|_| rng.random_range(-1.0..1.0)))
}

/// Runs every check with `trials` random draws from `seed`.
pub fn run(seed: u64, trials: usize) -> Vec<Check> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut worst = [0.0f64; 7];
    for _ in 0..trials {
        let (a, b, c) = (
            random_mv(&mut rng),
            random_mv(&mut rng),
            random_mv(&mut rng),
        );
        let u = Versor::random_pin(&mut rng);
        let (ua, ub, uc) = (u.apply(&a), u.apply(&b), u.apply(&c));
        worst[0] = worst[0].max(rel(&((a * b) * c), &(a * (b * c))));
        worst[1] = worst[1].max(rel(&u.apply(&(a * b)), &(ua * ub)));
        worst[2] = worst[2].max(rel(&u.apply(&a.outer(&b)), &ua.outer(&ub)));
        worst[3] = worst[3].max(rel(&u.apply(&a.join(&b, &c)), &ua.join(&ub, &uc)));
        worst[4] = worst[4].max((ua.inner(&ub) - a.inner(&b)).abs() / a.inner(&b).abs().max(1.0));
        let p: [f64; 3] = core::array::from_fn(|_| rng.random_range(-1.0..1.0));
        let q = embed::extract_quaternion(Versor::<f64>::random_rotation(&mut rng).multivector());
        let t: [f64; 3] = core::array::from_fn(|_| rng.random_range(-1.0..1.0));
        let r = embed::quaternion_to_matrix(q);
        let moved = Versor::rigid(q, t)
            .map(|m| m.apply_point(p))
            .unwrap_or([f64::NAN; 3]);
        let err = (0..3)
            .map(|i| (moved[i] - (r[i][0] * p[0] + r[i][1] * p[1] + r[i][2] * p[2] + t[i])).abs())
            .fold(0.0, f64::max);
        worst[5] = worst[5].max(err);
    }
    worst[6] = kernel_error(&mut rng, trials.max(17));
    let names = [
        "geometric product is associative",
        "geometric product is Pin-equivariant",
        "outer product is Pin-equivariant",
        "join (data reference) is Pin-equivariant",
        "inner product is Pin-invariant",
        "motor on embedded point = R p + t",
        "SIMD f32 kernel = scalar products",
    ];
    let tolerances = [1e-12, 1e-9, 1e-9, 1e-9, 1e-9, 1e-12, 1e-5];
    names
        .iter()
        .zip(worst)
        .zip(tolerances)
        .map(|((name, max_error), tolerance)| Check {
            name,
            max_error,
            tolerance,
        })
        .collect()
}

/// Worst relative error of the dispatched `f32` kernels against the `f64` scalar products.
fn kernel_error(rng: &mut ChaCha8Rng, n: usize) -> f64 {
    let x: Vec<Multivector<f64>> = (0..n).map(|_| random_mv(rng)).collect();
    let y: Vec<Multivector<f64>> = (0..n).map(|_| random_mv(rng)).collect();
    let flat = |v: &[Multivector<f64>]| {
        v.iter()
            .flat_map(|m| m.0.map(|c| c as f32))
            .collect::<Vec<f32>>()
    };
    let (xf, yf) = (flat(&x), flat(&y));
    let mut worst = 0.0f64;
    for product in [Product::Geometric, Product::Outer, Product::JoinKernel] {
        let mut out = vec![0.0f32; n * 16];
        if bilinear_batch(product, &xf, &yf, &mut out).is_err() {
            return f64::INFINITY;
        }
        for (b, (a, c)) in x.iter().zip(&y).enumerate() {
            let want = match product {
                Product::Geometric => a.geometric_product(c),
                Product::Outer => a.outer(c),
                Product::JoinKernel => a.join_kernel(c),
            };
            let got = Multivector(core::array::from_fn(|i| f64::from(out[b * 16 + i])));
            worst = worst.max(rel(&got, &want));
        }
    }
    worst
}
