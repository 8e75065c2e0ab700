//! The acceptance on several engines: the configuration names them (and a Rapier-only one keeps
//! the fingerprint it always had), a list the build cannot run is refused before any work, and a
//! grasp is accepted only when every engine accepts it, each engine after the first judging only
//! what the engines before it accepted.

use geom::shared_data_dir;
use sim::Engine;
use synth::pipeline::load_synth_hand;
use synth::{JobConfig, ObjectTask, Optimizer, SynthError, SynthJob};

fn config() -> JobConfig {
    let mut config = JobConfig::new(3, Optimizer::parse("anneal", 400).unwrap());
    config.chunk_size = 4;
    config.sdf_resolution = 24;
    config.max_attempts_per_grasp = 12;
    config
}

#[test]
fn rapier_alone_stays_out_of_the_configuration_and_its_fingerprint() {
    let rapier = config();
    assert_eq!(rapier.acceptance.engines, vec![Engine::Rapier]);
    let json = serde_json::to_string(&rapier).unwrap();
    assert!(!json.contains("engines"), "{json}");
    let back: JobConfig = serde_json::from_str(&json).unwrap();
    assert_eq!(back, rapier);

    let mut both = config();
    both.acceptance.engines = vec![Engine::Rapier, Engine::Mujoco];
    let json = serde_json::to_string(&both).unwrap();
    assert!(json.contains(r#""engines":["rapier","mujoco"]"#), "{json}");
    assert_ne!(both.fingerprint(), rapier.fingerprint());
    assert_eq!(serde_json::from_str::<JobConfig>(&json).unwrap(), both);
}

#[test]
fn an_empty_repeated_or_missing_engine_is_refused_before_any_work() {
    let root = std::env::temp_dir().join(format!("synth_engines_refused_{}", std::process::id()));
    let hand = load_synth_hand(None).unwrap();
    let mut lists = vec![
        (vec![], "at least one engine"),
        (vec![Engine::Rapier, Engine::Rapier], "rapier named twice"),
    ];
    if !Engine::Mujoco.is_available() {
        lists.push((vec![Engine::Rapier, Engine::Mujoco], "not in this build"));
    }
    for (engines, expected) in lists {
        let mut c = config();
        c.acceptance.engines = engines.clone();
        let err = match SynthJob::new(c, hand.clone(), &root.join("out"), &root.join("cache")) {
            Ok(_) => panic!("{engines:?} accepted"),
            Err(e) => e,
        };
        assert!(matches!(
            err,
            SynthError::InvalidArgument(_) | SynthError::Sim(_)
        ));
        assert!(err.to_string().contains(expected), "{engines:?}: {err}");
        assert!(!root.join("out").exists(), "{engines:?} wrote output");
    }
}

#[test]
fn a_grasp_is_accepted_only_when_every_engine_accepts_it() {
    if !Engine::Mujoco.is_available() {
        println!("skipped: this build has no MuJoCo (feature `mujoco`)");
        return;
    }
    let Some(data) = shared_data_dir() else {
        println!("skipped: no shared data");
        return;
    };
    let root = std::env::temp_dir().join(format!("synth_engines_{}", std::process::id()));
    let mut c = config();
    c.acceptance.engines = vec![Engine::Rapier, Engine::Mujoco];
    let job = SynthJob::new(
        c,
        load_synth_hand(None).unwrap(),
        &root,
        &root.join("cache"),
    )
    .unwrap();
    let task = ObjectTask {
        name: "contactdb+apple".into(),
        split: "train".into(),
        mesh: data.join("multidex/objects/contactdb/apple/apple.stl"),
        target: 1,
    };
    let progress = job.run_object(&task, true, |_| {}).unwrap();
    let mut judged_twice = 0;
    let fingerprint = job.object_fingerprint(&task).unwrap();
    for chunk in 0..progress.chunks {
        let record = job
            .read_chunk(&task.name, chunk, &fingerprint)
            .unwrap()
            .unwrap();
        for a in &record.attempts {
            let rapier = a.strict.as_ref().is_some_and(|s| s.success && s.clean)
                && a.isaac.as_ref().is_some_and(|s| s.success)
                && a.margin.as_ref().is_some_and(|m| m.held);
            assert!(a.other_engines.len() <= 1, "attempt {}", a.attempt);
            assert_eq!(
                a.other_engines.len(),
                rapier as usize,
                "attempt {}",
                a.attempt
            );
            let mujoco = a.other_engines.first().is_some_and(|j| {
                assert_eq!(j.engine, Engine::Mujoco);
                j.judgement.accepted()
            });
            assert_eq!(a.accepted, rapier && mujoco, "attempt {}", a.attempt);
            judged_twice += rapier as usize;
        }
    }
    println!(
        "{} attempts, {judged_twice} judged on MuJoCo, {} accepted",
        progress.attempts, progress.accepted
    );
    assert!(judged_twice > 0, "no attempt reached MuJoCo");
    std::fs::remove_dir_all(&root).ok();
}
