//! An attempt of a job with kept grasps starts from one of them: the record names its parent, the
//! same attempt computed again is the same record, and a neighbour's root stays near its parent's.

use geom::shared_data_dir;
use synth::accept::finalize_grasp;
use synth::job::{attempt_rng, AttemptRecord};
use synth::pipeline::load_synth_hand;
use synth::{Initializer, JobConfig, NeighbourSearch, ObjectTask, Optimizer, Parents, SynthJob};

fn comparable(mut r: AttemptRecord) -> String {
    r.attempt = 0;
    serde_json::to_string(&r).unwrap()
}

#[test]
fn attempts_from_a_kept_grasp_name_it_reproduce_and_stay_near_it() {
    let Some(data) = shared_data_dir() else {
        println!("skipped: no shared data");
        return;
    };
    let hand = load_synth_hand(None).unwrap();
    let mut config = JobConfig::new(2, Optimizer::parse("anneal", 200).unwrap());
    config.sdf_resolution = 24;
    config.neighbours = Some(NeighbourSearch {
        share: 1.0,
        steps: 100,
        ..NeighbourSearch::default()
    });
    let task = ObjectTask {
        name: "contactdb+cube_small".into(),
        split: "train".into(),
        mesh: data.join("multidex/objects/contactdb/cube_small/cube_small.stl"),
        target: 1,
    };
    let root = std::env::temp_dir().join(format!("synth_neighbours_{}", std::process::id()));
    let job = SynthJob::new(config, hand, &root, &root.join("cache")).unwrap();
    let object = job.prepare(&task).unwrap();

    let fresh = job.run_attempt(&object, &task.name, 0, 0, &Parents::default());
    assert_eq!(fresh.parent, None);

    let energy = job.energy(&object);
    let init = Initializer::new(&job.hand, &object.vertices, job.config.init).unwrap();
    let mut rng = attempt_rng(0, &task.name, 0, 0);
    let optimised = job.config.optimizer.run(&energy, &init, &mut rng).unwrap();
    let parent = finalize_grasp(&job.hand.model, &optimised.grasp);

    let kept = Parents::new(vec![&parent[..]], &[None]).unwrap();
    let child = job.run_attempt(&object, &task.name, 1, 0, &kept);
    assert_eq!(child.parent, Some(0));
    let again = job.run_attempt(&object, &task.name, 1, 0, &kept);
    assert_eq!(comparable(child), comparable(again));

    let search = job.config.neighbours.unwrap();
    let centre = object.model.frame().centre_of_mass();
    for a in 0..4 {
        let mut rng = attempt_rng(1, &task.name, 1, a);
        let n = search
            .neighbour(&energy, &job.config.init, &parent, centre, &mut rng)
            .unwrap();
        let d = (0..3)
            .map(|k| (n.grasp[k] - parent[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(
            d < 0.15,
            "neighbour {a}: the root moved {d} m from its parent's"
        );
        assert!(n.terms.total.is_finite());
    }
    std::fs::remove_dir_all(&root).ok();
}
