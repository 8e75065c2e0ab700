//! The sampler is SE(3)-equivariant end to end (issue 8): sampling for a moved object, with the
//! initial noise and every step's noise moved alike (the translation and the two rotation
//! columns of each normalised grasp rotate, the joints stay), gives the moved grasps, to relative
//! error <= 1e-3 in f32, for the ancestral sampler and DDIM, with and without (clipped)
//! guidance by an equivariant loss. The grasps do change under the motion, so the check is not
//! vacuous.

mod common;

use candle_core::{DType, Device};
use common::{cloud, hand, move_grasp, normaliser, rel_err, rng};
use gatr::ParamStore;
use hand::GraspSet;
use model::{
    seeded_noise, GraspDenoiser, Guidance, ModelConfig, ModelError, Sampler, SamplerOptions,
    SamplingMethod,
};
use pga::Versor;

/// `L(g) = |t - p|^2 - a . w + |q - q0|^2` for a point `p` and a direction `w` fixed to the
/// object: invariant when `p`, `w` and the grasp move together, so its gradient is equivariant.
struct Anchor {
    p: [f64; 3],
    w: [f64; 3],
}

impl Guidance for Anchor {
    fn dof(&self) -> usize {
        24
    }

    fn grad(&self, grasps: &GraspSet) -> Result<GraspSet, ModelError> {
        let mut out = GraspSet::new(grasps.dof());
        for g in grasps {
            let mut d = vec![0.0; g.len()];
            for a in 0..3 {
                d[a] = 2.0 * (g[a] - self.p[a]);
                d[3 + a] = -self.w[a];
            }
            for (o, &q) in d[9..].iter_mut().zip(&g[9..]) {
                *o = 2.0 * (q - 0.1);
            }
            out.push(&d)?;
        }
        Ok(out)
    }
}

/// `noise` with each grasp's three normalised vectors rotated by `u`.
fn moved_noise(u: Versor<f64>, seed: u64) -> impl FnMut(usize) -> Vec<f32> {
    let mut draw = seeded_noise(seed);
    move |len| {
        let mut z = draw(len);
        for g in z.chunks_exact_mut(33) {
            for v in g[..9].chunks_exact_mut(3) {
                let r = u.apply_direction([v[0] as f64, v[1] as f64, v[2] as f64]);
                for (o, x) in v.iter_mut().zip(r) {
                    *o = x as f32;
                }
            }
        }
        z
    }
}

/// An untrained tiny denoiser (weights seeded by `seed`).
fn tiny_model(keypoints: bool, seed: u64, norm: &model::GraspNormaliser) -> GraspDenoiser {
    let mut cfg = ModelConfig::tiny(64);
    cfg.keypoints = keypoints;
    let store = ParamStore::new(seed);
    GraspDenoiser::new(
        store.var_builder(DType::F32, &Device::Cpu),
        &cfg,
        norm,
        Some(hand()),
    )
    .unwrap()
}

#[test]
fn sampling_is_se3_equivariant_end_to_end() {
    let norm = normaliser(0.1);
    let model = tiny_model(true, 11, &norm);
    let sampler = Sampler::new(&model, &norm).unwrap();
    let mut r = rng(3);
    let centre = [0.2, -0.1, 0.05];
    let cl = cloud(&mut r, 64, centre);
    let anchor = Anchor {
        p: [centre[0] + 0.03, centre[1], centre[2] - 0.02],
        w: [0.0, 0.6, 0.8],
    };
    let methods = [
        SamplingMethod::Ancestral,
        SamplingMethod::Ddim {
            steps: 10,
            eta: 0.5,
        },
    ];
    for method in methods {
        for guided in [false, true] {
            let opts = SamplerOptions {
                // lambda = 1: the rotation and joint parts of every guided step hit the clip
                guidance: if guided { 1.0 } else { 0.0 },
                guidance_last: Some(30),
                guidance_clip: Some(0.05),
                batch: 3,
                method,
                ..SamplerOptions::ancestral(4, 0)
            };
            let base = sampler
                .sample(&cl, &opts, guided.then_some(&anchor as &dyn Guidance))
                .unwrap();
            let flat_base: Vec<f64> = base.iter().flatten().copied().collect();
            for trial in 0..2 {
                let u = Versor::random_motion(&mut r);
                let moved_cloud: Vec<[f64; 3]> = cl.iter().map(|&p| u.apply_point(p)).collect();
                let moved_anchor = Anchor {
                    p: u.apply_point(anchor.p),
                    w: u.apply_direction(anchor.w),
                };
                let mut noise = moved_noise(u, opts.seed);
                let moved = sampler
                    .sample_with_noise(
                        &moved_cloud,
                        &opts,
                        guided.then_some(&moved_anchor as &dyn Guidance),
                        &mut noise,
                    )
                    .unwrap();
                let got: Vec<f64> = moved.iter().flatten().copied().collect();
                let want: Vec<f64> = base.iter().flat_map(|g| move_grasp(&u, g)).collect();
                let err = rel_err(&got, &want);
                let change = rel_err(&got, &flat_base);
                eprintln!("{method:?} guided {guided} trial {trial}: error {err:.2e}, change {change:.2e}");
                assert!(err <= 1e-3, "{method:?} guided {guided}: error {err}");
                assert!(change > 1e-2, "{method:?}: grasps barely moved ({change})");
            }
        }
    }
}

#[test]
fn guidance_changes_the_samples_and_a_short_noise_source_is_refused() {
    let norm = normaliser(0.1);
    let model = tiny_model(false, 2, &norm);
    let sampler = Sampler::new(&model, &norm).unwrap();
    let cl = cloud(&mut rng(5), 64, [0.0; 3]);
    let anchor = Anchor {
        p: [0.05, 0.0, 0.0],
        w: [1.0, 0.0, 0.0],
    };
    let mut opts = SamplerOptions::ancestral(2, 1);
    opts.method = SamplingMethod::Ddim { steps: 5, eta: 0.0 };
    let free = sampler.sample(&cl, &opts, None).unwrap();
    opts.guidance = 1e-2;
    let guided = sampler.sample(&cl, &opts, Some(&anchor)).unwrap();
    assert_ne!(free, guided);
    let mut short = |len: usize| vec![0f32; len - 1];
    let err = sampler
        .sample_with_noise(&cl, &opts, Some(&anchor), &mut short)
        .unwrap_err()
        .to_string();
    assert!(err.contains("sampler noise"), "{err}");
}

/// Records what a sampler reports.
#[derive(Default)]
struct Recorder(std::sync::Mutex<Vec<String>>);

impl model::progress::SampleProgress for Recorder {
    fn start(&self, total: usize) {
        self.0.lock().unwrap().push(format!("start {total}"));
    }
    fn sampled(&self, done: usize) {
        self.0.lock().unwrap().push(format!("{done}"));
    }
    fn finish(&self) {
        self.0.lock().unwrap().push("finish".into());
    }
}

#[test]
fn sampling_reports_each_batch_and_draws_the_same_grasps() {
    let norm = normaliser(0.1);
    let model = tiny_model(false, 3, &norm);
    let sampler = Sampler::new(&model, &norm).unwrap();
    let cl = cloud(&mut rng(6), 64, [0.0; 3]);
    let mut opts = SamplerOptions::ancestral(7, 2);
    opts.method = SamplingMethod::Ddim { steps: 3, eta: 1.0 };
    opts.batch = 3;
    let recorder = Recorder::default();
    let observed = sampler
        .sample_observed(&cl, &opts, None, &recorder)
        .unwrap();
    assert_eq!(
        *recorder.0.lock().unwrap(),
        ["start 7", "3", "6", "7", "finish"]
    );
    assert_eq!(observed.len(), 7);
    assert_eq!(observed, sampler.sample(&cl, &opts, None).unwrap());
}
