//! The diffusion baselines are sampled by GAGrasp's loop (`model::sample_grasps`): the GAGrasp
//! generator gives `model::Sampler`'s samples bit for bit, and guidance moves the
//! SceneDiffuser-like model's samples down the loss.

mod common;

use baselines::{
    GagraspGenerator, GraspGenerator, IterativeGenerator, SceneDiffuserConfig, SceneDiffuserLike,
};
use hand::GraspSet;
use model::{Guidance, ModelConfig, ModelError, Sampler, SamplerOptions};

/// `L(g) = |t - target|^2`: gradient `2 (t - target)` on the translation only.
struct Pull {
    target: [f64; 3],
}

impl Guidance for Pull {
    fn dof(&self) -> usize {
        24
    }

    fn grad(&self, grasps: &GraspSet) -> Result<GraspSet, ModelError> {
        let mut out = GraspSet::new(grasps.dof());
        for g in grasps {
            let mut d = vec![0.0; g.len()];
            for a in 0..3 {
                d[a] = 2.0 * (g[a] - self.target[a]);
            }
            out.push(&d)?;
        }
        Ok(out)
    }
}

#[test]
fn gagrasp_generator_samples_what_model_sampler_samples() {
    let data = common::dataset(3, 1, 4, 128);
    let norm = &data.normaliser;
    let ga = GagraspGenerator::untrained("ga", &ModelConfig::tiny(128), norm, None, 2).unwrap();
    let cloud = common::cloud(&mut common::rng(1), 128, [0.05, 0.0, 0.0]);
    let pull = Pull {
        target: [0.1, 0.2, -0.1],
    };
    let sampler = Sampler::new(ga.model(), norm).unwrap();
    let mut opts = SamplerOptions::ancestral(5, 9);
    opts.batch = 3;
    for (lambda, last, clip) in [(0.0, None, None), (1e-3, Some(40), Some(0.05))] {
        opts.guidance = lambda;
        opts.guidance_last = last;
        opts.guidance_clip = clip;
        let g = (lambda > 0.0).then_some(&pull as &dyn Guidance);
        assert_eq!(
            ga.sample_guided(&cloud, &opts, g).unwrap(),
            sampler.sample(&cloud, &opts, g).unwrap(),
            "lambda {lambda}"
        );
    }
    // guidance without a term, and a bad batch, are refused
    opts.guidance = 1.0;
    assert!(ga.sample_guided(&cloud, &opts, None).is_err());
    opts.guidance = 0.0;
    opts.batch = 0;
    assert!(ga.sample_guided(&cloud, &opts, None).is_err());
}

#[test]
fn guidance_pulls_scene_diffuser_samples_towards_lower_loss() {
    // a fixed normaliser: one fitted to four grasps has an arbitrary scale, and a step of lambda
    // in x moves the translation by lambda s^2 dL/dt
    let m = SceneDiffuserLike::new(
        "sd",
        &SceneDiffuserConfig::tiny(256),
        &common::normaliser(0.1),
        5,
    )
    .unwrap();
    let cloud = common::cloud(&mut common::rng(2), 256, [0.0; 3]);
    let pull = Pull {
        target: [0.3, -0.3, 0.3],
    };
    let dist = |gs: &GraspSet| -> f64 {
        gs.iter()
            .map(|g| {
                (0..3)
                    .map(|a| (g[a] - pull.target[a]).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .sum::<f64>()
            / gs.len() as f64
    };
    let gen = m.iterative().unwrap();
    let mut opts = SamplerOptions::ancestral(8, 3);
    let free = gen.sample_guided(&cloud, &opts, None).unwrap();
    assert_eq!(free, m.sample(&cloud, 8, 3).unwrap());
    opts.guidance = 2.0;
    let guided = gen.sample_guided(&cloud, &opts, Some(&pull)).unwrap();
    assert!(
        dist(&guided) < 0.5 * dist(&free),
        "guided {} vs free {}",
        dist(&guided),
        dist(&free)
    );
}
