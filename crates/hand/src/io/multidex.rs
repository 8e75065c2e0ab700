//! MultiDex grasp files: `shadowhand.pt` (`{'info': {...}, 'metadata': [(q[33], object, robot), ...]}`)
//! and the MultiDex_UR variant (`[(q[33], object_rot_mat[3, 3], object), ...]` items).

use std::collections::BTreeMap;
use std::path::Path;

use crate::error::{HandError, Result};
use crate::io::pickle::Pickle;
use crate::io::torch::{TorchFile, TorchWriter};
use crate::pose::Mat3;

/// One grasp record.
#[derive(Debug, Clone, PartialEq)]
pub struct MultiDexItem {
    /// `[t, r6, q]`, 33 floats for the ShadowHand.
    pub q: Vec<f64>,
    /// `contactdb+alarm_clock` style name.
    pub object: String,
    /// `shadowhand` (original layout); in the UR layout the file does not name the robot and this is empty.
    pub robot: String,
    /// MultiDex_UR only: the object rotation the grasp was expressed under.
    pub object_rotation: Option<Mat3>,
}

/// A MultiDex file in memory.
#[derive(Debug, Clone, PartialEq)]
pub struct MultiDexFile {
    /// The `info` dict as stored (robot_name, num_total, num_upper_object, num_per_object in DRO-Grasp's copies).
    pub info: Pickle,
    pub items: Vec<MultiDexItem>,
}

impl MultiDexFile {
    /// A file holding `items`, with `info` computed as DRO-Grasp documents it.
    pub fn new(robot: &str, items: Vec<MultiDexItem>) -> Self {
        let mut per_object: BTreeMap<&str, i64> = BTreeMap::new();
        for it in &items {
            *per_object.entry(it.object.as_str()).or_insert(0) += 1;
        }
        let info = Pickle::Dict(vec![
            (Pickle::Str("robot_name".into()), Pickle::Str(robot.into())),
            (
                Pickle::Str("num_total".into()),
                Pickle::Int(items.len() as i64),
            ),
            (
                Pickle::Str("num_upper_object".into()),
                Pickle::Int(per_object.values().copied().max().unwrap_or(0)),
            ),
            (
                Pickle::Str("num_per_object".into()),
                Pickle::Dict(
                    per_object
                        .iter()
                        .map(|(k, v)| (Pickle::Str(k.to_string()), Pickle::Int(*v)))
                        .collect(),
                ),
            ),
        ]);
        MultiDexFile { info, items }
    }

    /// Reads either layout; every item must hold a 33-element (or `expected_len`) finite q.
    pub fn read(path: impl AsRef<Path>, expected_len: usize) -> Result<MultiDexFile> {
        let path = path.as_ref();
        let source = path.display().to_string();
        let file = TorchFile::read(path)?;
        let bad = |m: String| HandError::format(source.clone(), "MultiDex file", m);
        let metadata = file.root.get("metadata").ok_or_else(|| {
            bad("no 'metadata' key (expected a dict with 'info' and 'metadata')".into())
        })?;
        let info = file.root.get("info").cloned().unwrap_or(Pickle::None);
        let list = metadata
            .as_seq()
            .ok_or_else(|| bad("'metadata' is not a list".into()))?;
        let mut items = Vec::with_capacity(list.len());
        for (i, item) in list.iter().enumerate() {
            let fields = item
                .as_seq()
                .filter(|f| f.len() == 3)
                .ok_or_else(|| bad(format!("metadata[{i}] is not a 3-tuple")))?;
            let (shape, q) = file.tensor(&fields[0], &format!("metadata[{i}][0]"))?;
            if q.len() != expected_len || shape.iter().product::<usize>() != expected_len {
                return Err(HandError::shape(
                    source.clone(),
                    format!("metadata[{i}][0] of {expected_len} floats"),
                    format!("shape {shape:?}"),
                ));
            }
            if let Some(k) = q.iter().position(|v| !v.is_finite()) {
                return Err(HandError::NonFinite {
                    source_name: source.clone(),
                    location: format!("metadata[{i}][0][{k}]"),
                });
            }
            let item = match (&fields[1], &fields[2]) {
                (Pickle::Str(object), Pickle::Str(robot)) => MultiDexItem {
                    q,
                    object: object.clone(),
                    robot: robot.clone(),
                    object_rotation: None,
                },
                (rot, Pickle::Str(object)) => {
                    let (shape, r) = file.tensor(rot, &format!("metadata[{i}][1]"))?;
                    if shape != [3, 3] {
                        return Err(HandError::shape(
                            source.clone(),
                            format!("metadata[{i}][1] of shape [3, 3]"),
                            format!("{shape:?}"),
                        ));
                    }
                    MultiDexItem {
                        q,
                        object: object.clone(),
                        robot: String::new(),
                        object_rotation: Some([
                            [r[0], r[1], r[2]],
                            [r[3], r[4], r[5]],
                            [r[6], r[7], r[8]],
                        ]),
                    }
                }
                _ => {
                    return Err(bad(format!(
                        "metadata[{i}] is neither (q, object, robot) nor (q, rotation, object)"
                    )))
                }
            };
            items.push(item);
        }
        Ok(MultiDexFile { info, items })
    }

    /// Writes the same layout (UR when every item has an object rotation), f32 tensors in one storage
    /// per field (each item a view), atomically.
    pub fn write(&self, path: impl AsRef<Path>) -> Result<()> {
        geom::write_atomic(path.as_ref(), &self.to_bytes()?)?;
        Ok(())
    }

    /// The file's bytes (a PyTorch zip archive holding the pickled dict).
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        let mut w = TorchWriter::default();
        let flat: Vec<f32> = self
            .items
            .iter()
            .flat_map(|it| it.q.iter().map(|&v| v as f32))
            .collect();
        let q_key = w.add_f32(&flat);
        let ur = !self.items.is_empty() && self.items.iter().all(|it| it.object_rotation.is_some());
        let rot_key = ur.then(|| {
            let r: Vec<f32> = self
                .items
                .iter()
                .flat_map(|it| {
                    it.object_rotation
                        .unwrap_or_default()
                        .into_iter()
                        .flatten()
                        .map(|v| v as f32)
                })
                .collect();
            w.add_f32(&r)
        });
        let mut offset = 0;
        let mut list = Vec::with_capacity(self.items.len());
        for (i, it) in self.items.iter().enumerate() {
            let q = w.tensor(&q_key, offset, &[it.q.len()]);
            offset += it.q.len();
            list.push(Pickle::Tuple(match &rot_key {
                Some(k) => vec![
                    q,
                    w.tensor(k, 9 * i, &[3, 3]),
                    Pickle::Str(it.object.clone()),
                ],
                None => vec![
                    q,
                    Pickle::Str(it.object.clone()),
                    Pickle::Str(it.robot.clone()),
                ],
            }));
        }
        let root = Pickle::Dict(vec![
            (Pickle::Str("info".into()), self.info.clone()),
            (Pickle::Str("metadata".into()), Pickle::List(list)),
        ]);
        w.to_bytes(&root)
    }
}
