//! A resumable synthesis job. Each object's attempts are grouped in chunks of `chunk_size`; attempt
//! `a` of chunk `c` of object `o` draws from its own generator seeded by `(seed, o, c, a)` and, with
//! the neighbourhood search ([`crate::neighbours`]), may start from a grasp the object kept in the
//! chunks before `c`, so a chunk's content depends only on the seed, the object and the chunks
//! before it: not on the thread count, on the order objects run in, or on interruptions.
//! A finished chunk is written atomically to `OUT/chunks/<object>/chunk_<c>.json`; a restarted job
//! reads the chunks present and computes only the missing ones, so nothing is lost or duplicated.
//! An object is done when its accepted, de-duplicated grasps reach the target (or the attempt budget
//! is spent); which chunks that takes is itself deterministic.

use std::path::{Path, PathBuf};
use std::time::Instant;

use geom::vec3::Vec3;
use geom::{load_mesh, SdfCache, SdfOptions};
use hand::GraspSet;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sim::{DecompositionCache, ObjectModel};

use crate::accept::{
    dedup, finalize_grasp, near_duplicate, Acceptance, AcceptanceConfig, DedupThresholds,
    EngineJudgement, SimVerdict,
};
use crate::energy::{EnergyTerms, EnergyWeights, GraspEnergy};
use crate::error::{Result, SynthError};
use crate::field::{
    surface_samples, TrilinearField, DEFAULT_OBJECT_POINTS, DEFAULT_SDF_PADDING,
    DEFAULT_SDF_RESOLUTION,
};
use crate::init::{InitConfig, Initializer};
use crate::margin::MarginRecord;
use crate::neighbours::{NeighbourSearch, Parents};
use crate::object_points::ObjectPoints;
use crate::optim::Optimizer;
use crate::synth_hand::SynthHand;

/// Format version of chunk files and manifests.
pub const FORMAT_VERSION: u32 = 4;

/// Everything that determines a job's grasps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JobConfig {
    pub seed: u64,
    pub optimizer: Optimizer,
    pub init: InitConfig,
    pub weights: EnergyWeights,
    pub acceptance: AcceptanceConfig,
    pub dedup: DedupThresholds,
    /// Attempts per chunk file.
    pub chunk_size: usize,
    /// Object surface points for the energy's hand-primitive penetration term.
    pub object_points: usize,
    /// SDF cells along the object's longest side, and margin (m).
    pub sdf_resolution: usize,
    pub sdf_padding: f64,
    /// An object stops after `max_attempts_per_grasp × target` attempts even if short of its target.
    pub max_attempts_per_grasp: usize,
    /// An object whose share of accepted attempts is below `give_up_yield` after `give_up_attempts`
    /// stops there and is listed as not holdable by this hand.
    pub give_up_attempts: usize,
    pub give_up_yield: f64,
    /// The energy of heavy objects; `None` gives every object the same energy. Resolved per
    /// object ([`JobConfig::for_mass`]) before anything is fingerprinted, so an object below the
    /// mass keeps the chunks of a run made without it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heavy: Option<HeavyObjects>,
    /// Attempts that start from a grasp the object already kept ([`crate::neighbours`]); `None`:
    /// every attempt starts from the initial distribution.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub neighbours: Option<NeighbourSearch>,
}

/// Heavy objects are synthesised with the wrap term ([`crate::energy`]): at `strict`'s density
/// the fingers' saturated drives answer their weight only when the hand closes round them (the
/// synthesis README, "Why the heavy objects fail").
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HeavyObjects {
    /// Objects of this mass (kg, at `strict`'s density) and more are heavy.
    pub from_mass_kg: f64,
    /// The weight of `E_wrap` for them.
    pub wrap: f64,
}

impl Default for HeavyObjects {
    fn default() -> Self {
        HeavyObjects {
            from_mass_kg: 0.8,
            wrap: 10.0,
        }
    }
}

impl JobConfig {
    /// Defaults with `seed` and `optimizer`.
    pub fn new(seed: u64, optimizer: Optimizer) -> Self {
        JobConfig {
            seed,
            optimizer,
            init: InitConfig::default(),
            weights: EnergyWeights::default(),
            acceptance: AcceptanceConfig::default(),
            dedup: DedupThresholds::default(),
            chunk_size: 8,
            object_points: DEFAULT_OBJECT_POINTS,
            sdf_resolution: DEFAULT_SDF_RESOLUTION,
            sdf_padding: DEFAULT_SDF_PADDING,
            max_attempts_per_grasp: 40,
            give_up_attempts: 4000,
            give_up_yield: 0.02,
            heavy: Some(HeavyObjects::default()),
            neighbours: Some(NeighbourSearch::default()),
        }
    }

    /// The configuration an object of `mass_kg` is synthesised with: `heavy` resolved into the
    /// energy weights and removed. This is what its chunks are fingerprinted with.
    pub fn for_mass(&self, mass_kg: f64) -> JobConfig {
        let mut config = self.clone();
        if let Some(heavy) = config.heavy.take() {
            if mass_kg >= heavy.from_mass_kg {
                config.weights.wrap = heavy.wrap;
            }
        }
        config
    }

    /// A stable fingerprint of the configuration (FNV-1a of its JSON), stored in every chunk.
    pub fn fingerprint(&self) -> String {
        let text = serde_json::to_string(self).unwrap_or_default();
        format!("{:016x}", fnv1a(text.as_bytes()))
    }
}

/// A mesh's mass at `strict`'s density (kg; 0 for a mesh that bounds no volume).
fn strict_mass(mesh: &geom::Mesh) -> f64 {
    geom::MassProperties::of(mesh).map_or(0.0, |m| {
        m.volume * sim::Protocol::Strict.params(0).object_density
    })
}

/// FNV-1a, 64 bit.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf29ce484222325u64, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x100000001b3)
    })
}

fn splitmix(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9e3779b97f4a7c15);
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d049bb133111eb);
    x ^ (x >> 31)
}

/// The generator of one attempt.
pub fn attempt_rng(seed: u64, object: &str, chunk: usize, attempt: usize) -> ChaCha8Rng {
    let s = splitmix(
        splitmix(splitmix(seed ^ fnv1a(object.as_bytes())) ^ chunk as u64) ^ attempt as u64,
    );
    ChaCha8Rng::seed_from_u64(s)
}

/// An object to synthesise for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectTask {
    /// `dataset+name`.
    pub name: String,
    /// `train` or `test`.
    pub split: String,
    pub mesh: PathBuf,
    /// Accepted unique grasps wanted.
    pub target: usize,
}

/// One optimisation attempt and its verdicts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AttemptRecord {
    pub attempt: usize,
    /// The kept grasp (its position among the object's kept grasps) this attempt started from;
    /// `None`: from the initial distribution.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parent: Option<usize>,
    pub energy: EnergyTerms,
    pub prefilter: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub isaac: Option<SimVerdict>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub strict: Option<SimVerdict>,
    /// The perturbed `strict` runs, for attempts that pass `strict` clean.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub margin: Option<MarginRecord>,
    /// The same tests on each further engine of the acceptance, for attempts every engine before
    /// accepted (the fields above are the first engine's).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub other_engines: Vec<EngineJudgement>,
    /// Passed every test on every engine ([`crate::accept::Verdicts::accepted`]).
    pub accepted: bool,
    /// The stored grasp, for attempts that pass `strict`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grasp: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// A chunk file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChunkRecord {
    pub version: u32,
    pub object: String,
    pub chunk: usize,
    pub fingerprint: String,
    pub optimizer: String,
    pub attempts: Vec<AttemptRecord>,
    /// Process CPU time the chunk took (s).
    pub cpu_seconds: f64,
    pub wall_seconds: f64,
}

/// An object prepared for synthesis.
pub struct PreparedObject {
    /// The energy weights and fingerprint of the object's configuration ([`JobConfig::for_mass`]
    /// of its mass at `strict`'s density).
    pub weights: EnergyWeights,
    pub fingerprint: String,
    pub field: TrilinearField,
    pub vertices: Vec<Vec3>,
    pub surface: ObjectPoints,
    pub model: ObjectModel,
}

/// An object's accepted, de-duplicated grasps as far as the chunks on disk go.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectProgress {
    pub task: ObjectTask,
    pub chunks: usize,
    pub attempts: usize,
    pub prefiltered: usize,
    pub isaac_passed: usize,
    /// Attempts passing `strict`, passing it clean, and accepted (holding in every perturbed run).
    pub strict_passed: usize,
    pub strict_clean: usize,
    pub accepted: usize,
    /// Attempts started from a kept grasp, and how many of them were accepted.
    pub neighbour_attempts: usize,
    pub neighbour_accepted: usize,
    /// Kept grasps (unique, at most `target`) with their `(chunk, attempt)` and record.
    pub kept: Vec<(usize, AttemptRecord)>,
    /// Unique accepted grasps before truncation to the target.
    pub unique: usize,
    pub cpu_seconds: f64,
    pub wall_seconds: f64,
    /// The target was reached or the attempt budget spent.
    pub complete: bool,
    /// Stopped early: under `give_up_yield` accepted after `give_up_attempts` attempts.
    pub not_holdable: bool,
}

/// Process CPU time (user + system) in seconds, from `/proc/self/stat`; wall time where unavailable.
pub fn process_cpu_seconds() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = &text[text.rfind(')')? + 2..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// A job: configuration, hand, acceptance test and output folder.
pub struct SynthJob {
    pub config: JobConfig,
    pub hand: SynthHand,
    pub out: PathBuf,
    pub cache_dir: PathBuf,
    acceptance: Acceptance,
}

impl SynthJob {
    /// A job writing under `out`, caching SDFs and decompositions under `cache_dir`.
    pub fn new(config: JobConfig, hand: SynthHand, out: &Path, cache_dir: &Path) -> Result<Self> {
        if config.chunk_size == 0 || config.object_points == 0 {
            return Err(SynthError::InvalidArgument(
                "chunk size and object points must be at least 1".into(),
            ));
        }
        let acceptance = Acceptance::new(&hand.model, config.acceptance.clone())?;
        Ok(SynthJob {
            config,
            hand,
            out: out.to_path_buf(),
            cache_dir: cache_dir.to_path_buf(),
            acceptance,
        })
    }

    /// Where chunk `chunk` of `object` lives.
    pub fn chunk_path(&self, object: &str, chunk: usize) -> PathBuf {
        self.out
            .join("chunks")
            .join(object)
            .join(format!("chunk_{chunk:05}.json"))
    }

    /// Loads the mesh, its SDF (cached), surface samples and the simulator's object.
    pub fn prepare(&self, task: &ObjectTask) -> Result<PreparedObject> {
        let fault = |message: String| SynthError::Object {
            object: task.name.clone(),
            path: task.mesh.clone(),
            message,
        };
        if !task.mesh.is_file() {
            return Err(fault("mesh file does not exist".into()));
        }
        let mesh = load_mesh(&task.mesh).map_err(|e| fault(e.to_string()))?;
        let config = self.config.for_mass(strict_mass(&mesh));
        let options = SdfOptions {
            resolution: self.config.sdf_resolution,
            padding: self.config.sdf_padding,
        };
        let (grid, _) = SdfCache::new(self.cache_dir.join("sdf"))
            .load_or_build(&mesh, &options)
            .map_err(|e| fault(e.to_string()))?;
        let decomposition = DecompositionCache::with_dir(self.cache_dir.join("decomposition"));
        let model = ObjectModel::new(task.name.clone(), mesh.clone(), &decomposition)
            .map_err(|e| fault(e.to_string()))?;
        Ok(PreparedObject {
            weights: config.weights,
            fingerprint: config.fingerprint(),
            field: TrilinearField::from_grid(&grid),
            vertices: mesh.vertices().to_vec(),
            surface: ObjectPoints::new(surface_samples(
                &mesh,
                self.config.object_points,
                fnv1a(task.name.as_bytes()),
            )),
            model,
        })
    }

    /// The synthesis energy of `obj` with this job's hand and the object's weights.
    pub fn energy<'a>(&'a self, obj: &'a PreparedObject) -> GraspEnergy<'a> {
        GraspEnergy {
            hand: &self.hand,
            field: &obj.field,
            object_points: &obj.surface,
            weights: obj.weights,
        }
    }

    /// One attempt: initialise (or start from a neighbour of one of the grasps the object kept,
    /// [`JobConfig::neighbours`]), optimise, pre-filter, simulate.
    pub fn run_attempt(
        &self,
        obj: &PreparedObject,
        object: &str,
        chunk: usize,
        attempt: usize,
        kept: &Parents,
    ) -> AttemptRecord {
        let mut rng = attempt_rng(self.config.seed, object, chunk, attempt);
        let energy = self.energy(obj);
        let search = self.config.neighbours;
        let parent = search.and_then(|n| n.draw_parent(kept, &mut rng));
        let result = match search.zip(parent) {
            Some((n, i)) => {
                let centre = obj.model.frame().centre_of_mass();
                n.neighbour(&energy, &self.config.init, kept.grasps[i], centre, &mut rng)
            }
            None => Initializer::new(&self.hand, &obj.vertices, self.config.init)
                .and_then(|init| self.config.optimizer.run(&energy, &init, &mut rng)),
        };
        let index = chunk * self.config.chunk_size + attempt;
        let mut record = AttemptRecord {
            attempt: index,
            parent,
            energy: EnergyTerms::default(),
            prefilter: false,
            isaac: None,
            strict: None,
            margin: None,
            other_engines: Vec::new(),
            accepted: false,
            grasp: None,
            error: None,
        };
        let opt = match result {
            Ok(o) => o,
            Err(e) => {
                record.error = Some(e.to_string());
                return record;
            }
        };
        let grasp = finalize_grasp(&self.hand.model, &opt.grasp);
        match energy.energy(&grasp, &opt.contacts) {
            Ok(t) => record.energy = round_terms(t),
            Err(e) => {
                record.error = Some(e.to_string());
                return record;
            }
        }
        record.prefilter = self.acceptance.prefilter(&record.energy);
        if record.prefilter {
            let verdicts = self.acceptance.judge(&obj.model, &grasp);
            record.accepted = verdicts.accepted();
            let first = verdicts.first;
            if first.strict.success {
                record.grasp = Some(grasp);
            }
            record.strict = Some(first.strict);
            record.isaac = first.isaac;
            record.margin = first.margin;
            record.other_engines = verdicts.then;
        }
        record
    }

    /// Computes chunk `chunk` (attempts in parallel, results in attempt order), given the grasps
    /// the object kept in the chunks before it.
    pub fn compute_chunk(
        &self,
        obj: &PreparedObject,
        object: &str,
        chunk: usize,
        kept: &Parents,
    ) -> ChunkRecord {
        let cpu0 = process_cpu_seconds();
        let wall = Instant::now();
        let attempts: Vec<AttemptRecord> = (0..self.config.chunk_size)
            .into_par_iter()
            .map(|a| self.run_attempt(obj, object, chunk, a, kept))
            .collect();
        let wall_seconds = wall.elapsed().as_secs_f64();
        let cpu_seconds = match (cpu0, process_cpu_seconds()) {
            (Some(a), Some(b)) => b - a,
            _ => wall_seconds,
        };
        ChunkRecord {
            version: FORMAT_VERSION,
            object: object.to_string(),
            chunk,
            fingerprint: obj.fingerprint.clone(),
            optimizer: self.config.optimizer.name().into(),
            attempts,
            cpu_seconds,
            wall_seconds,
        }
    }

    /// The fingerprint of the configuration `task`'s object is synthesised with
    /// ([`JobConfig::for_mass`]; reads the mesh).
    pub fn object_fingerprint(&self, task: &ObjectTask) -> Result<String> {
        let mesh = load_mesh(&task.mesh).map_err(|e| SynthError::Object {
            object: task.name.clone(),
            path: task.mesh.clone(),
            message: e.to_string(),
        })?;
        Ok(self.config.for_mass(strict_mass(&mesh)).fingerprint())
    }

    /// Reads a chunk file if present, checking it belongs to this job (`fingerprint`: the
    /// object's, [`SynthJob::object_fingerprint`]).
    pub fn read_chunk(
        &self,
        object: &str,
        chunk: usize,
        fingerprint: &str,
    ) -> Result<Option<ChunkRecord>> {
        let path = self.chunk_path(object, chunk);
        if !path.exists() {
            return Ok(None);
        }
        let text = std::fs::read_to_string(&path).map_err(|e| SynthError::io(&path, "read", e))?;
        let rec: ChunkRecord = serde_json::from_str(&text).map_err(|e| SynthError::Chunk {
            path: path.clone(),
            message: e.to_string(),
        })?;
        if rec.fingerprint != fingerprint || rec.object != object || rec.chunk != chunk {
            return Err(SynthError::Chunk {
                path,
                message: format!(
                    "belongs to {} chunk {} of configuration {}, not this job's {}; use another --out",
                    rec.object, rec.chunk, rec.fingerprint, fingerprint
                ),
            });
        }
        Ok(Some(rec))
    }

    fn write_chunk(&self, rec: &ChunkRecord) -> Result<()> {
        let path = self.chunk_path(&rec.object, rec.chunk);
        let text = serde_json::to_string(rec).map_err(|e| SynthError::io(&path, "serialise", e))?;
        geom::write_atomic(&path, text.as_bytes())?;
        Ok(())
    }

    /// Runs (or resumes) one object until its target is met; `compute` false only reads what exists.
    pub fn run_object(
        &self,
        task: &ObjectTask,
        compute: bool,
        mut on_chunk: impl FnMut(&ObjectProgress),
    ) -> Result<ObjectProgress> {
        let mut p = ObjectProgress {
            task: task.clone(),
            chunks: 0,
            attempts: 0,
            prefiltered: 0,
            isaac_passed: 0,
            strict_passed: 0,
            strict_clean: 0,
            accepted: 0,
            neighbour_attempts: 0,
            neighbour_accepted: 0,
            kept: Vec::new(),
            unique: 0,
            cpu_seconds: 0.0,
            wall_seconds: 0.0,
            complete: task.target == 0,
            not_holdable: false,
        };
        let max_attempts = self.config.max_attempts_per_grasp * task.target;
        let mut prepared: Option<PreparedObject> = None;
        let mut unique = GraspSet::new(self.hand.model.dof());
        let fingerprint = if p.complete {
            String::new()
        } else {
            self.object_fingerprint(task)?
        };
        while !p.complete {
            let rec = match self.read_chunk(&task.name, p.chunks, &fingerprint)? {
                Some(r) => r,
                None if compute => {
                    if prepared.is_none() {
                        prepared = Some(self.prepare(task)?);
                    }
                    let obj = prepared.as_ref().ok_or_else(|| {
                        SynthError::InvalidArgument(format!("object {} not prepared", task.name))
                    })?;
                    let kept = Parents::new(
                        p.kept
                            .iter()
                            .filter_map(|(_, a)| a.grasp.as_deref())
                            .collect(),
                        &p.kept.iter().map(|(_, a)| a.parent).collect::<Vec<_>>(),
                    )?;
                    let rec = self.compute_chunk(obj, &task.name, p.chunks, &kept);
                    self.write_chunk(&rec)?;
                    rec
                }
                None => break,
            };
            p.chunks += 1;
            p.cpu_seconds += rec.cpu_seconds;
            p.wall_seconds += rec.wall_seconds;
            for a in rec.attempts {
                p.attempts += 1;
                p.prefiltered += a.prefilter as usize;
                p.isaac_passed += a.isaac.as_ref().is_some_and(|v| v.success) as usize;
                let strict = a.strict.as_ref();
                p.strict_passed += strict.is_some_and(|v| v.success) as usize;
                p.strict_clean += strict.is_some_and(|v| v.success && v.clean) as usize;
                p.accepted += a.accepted as usize;
                if a.parent.is_some() {
                    p.neighbour_attempts += 1;
                    p.neighbour_accepted += a.accepted as usize;
                }
                let Some(g) = a.grasp.as_deref().filter(|_| a.accepted) else {
                    continue;
                };
                if unique
                    .iter()
                    .any(|u| near_duplicate(&self.hand.model, u, g, &self.config.dedup))
                {
                    continue;
                }
                unique.push(g)?;
                if p.kept.len() < task.target {
                    p.kept.push((rec.chunk, a));
                }
            }
            p.unique = unique.len();
            p.not_holdable = p.kept.len() < task.target
                && p.attempts >= self.config.give_up_attempts
                && (p.accepted as f64) < self.config.give_up_yield * p.attempts as f64;
            p.complete =
                p.kept.len() >= task.target || p.attempts >= max_attempts || p.not_holdable;
            on_chunk(&p);
        }
        Ok(p)
    }

    /// The hand's model (for writing outputs).
    pub fn hand_model(&self) -> &hand::HandModel {
        &self.hand.model
    }

    /// Re-checks that the kept grasps of `p` are mutually distinct (the greedy pass's invariant).
    pub fn check_unique(&self, p: &ObjectProgress) -> bool {
        let grasps: Vec<&[f64]> = p
            .kept
            .iter()
            .filter_map(|(_, a)| a.grasp.as_deref())
            .collect();
        dedup(&self.hand.model, &grasps, &self.config.dedup).len() == grasps.len()
    }
}

fn round_terms(t: EnergyTerms) -> EnergyTerms {
    let r = |v: f64| crate::accept::round(v, 1e-6);
    EnergyTerms {
        fc: r(t.fc),
        dis: r(t.dis),
        pen: r(t.pen),
        spen: r(t.spen),
        joints: r(t.joints),
        wrap: r(t.wrap),
        total: r(t.total),
        max_penetration: r(t.max_penetration),
        max_contact_distance: r(t.max_contact_distance),
    }
}
