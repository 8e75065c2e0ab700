//! PyTorch's zip checkpoint format (`torch.save`, `_use_new_zipfile_serialization=True`):
//! `<prefix>/data.pkl` is a pickle whose tensors are
//! `torch._utils._rebuild_tensor_v2(persistent_id(('storage', torch.XStorage, key, location, numel)),
//! offset, size, stride, requires_grad, hooks)`, and `<prefix>/data/<key>` holds each storage's raw
//! little-endian elements.

use std::collections::HashMap;
use std::io::{Cursor, Read, Write};
use std::path::Path;

use crate::error::{HandError, Result};
use crate::io::pickle::{read_pickle, write_pickle, Pickle};

/// Element types of torch storages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DType {
    F64,
    F32,
    F16,
    BF16,
    I64,
    I32,
    I16,
    I8,
    U8,
    Bool,
}

impl DType {
    fn from_storage(name: &str) -> Option<DType> {
        Some(match name {
            "DoubleStorage" => DType::F64,
            "FloatStorage" => DType::F32,
            "HalfStorage" => DType::F16,
            "BFloat16Storage" => DType::BF16,
            "LongStorage" => DType::I64,
            "IntStorage" => DType::I32,
            "ShortStorage" => DType::I16,
            "CharStorage" => DType::I8,
            "ByteStorage" => DType::U8,
            "BoolStorage" => DType::Bool,
            _ => return None,
        })
    }

    fn storage_name(self) -> &'static str {
        match self {
            DType::F64 => "DoubleStorage",
            DType::F32 => "FloatStorage",
            DType::F16 => "HalfStorage",
            DType::BF16 => "BFloat16Storage",
            DType::I64 => "LongStorage",
            DType::I32 => "IntStorage",
            DType::I16 => "ShortStorage",
            DType::I8 => "CharStorage",
            DType::U8 => "ByteStorage",
            DType::Bool => "BoolStorage",
        }
    }

    /// Bytes per element.
    pub fn size(self) -> usize {
        match self {
            DType::F64 | DType::I64 => 8,
            DType::F32 | DType::I32 => 4,
            DType::F16 | DType::BF16 | DType::I16 => 2,
            DType::I8 | DType::U8 | DType::Bool => 1,
        }
    }

    fn decode(self, b: &[u8]) -> f64 {
        match self {
            DType::F64 => f64::from_le_bytes(b.try_into().unwrap_or([0; 8])),
            DType::F32 => f32::from_le_bytes(b.try_into().unwrap_or([0; 4])) as f64,
            DType::F16 => f16_to_f64(u16::from_le_bytes([b[0], b[1]])),
            DType::BF16 => f32::from_bits((u16::from_le_bytes([b[0], b[1]]) as u32) << 16) as f64,
            DType::I64 => i64::from_le_bytes(b.try_into().unwrap_or([0; 8])) as f64,
            DType::I32 => i32::from_le_bytes(b.try_into().unwrap_or([0; 4])) as f64,
            DType::I16 => i16::from_le_bytes([b[0], b[1]]) as f64,
            DType::I8 => b[0] as i8 as f64,
            DType::U8 | DType::Bool => b[0] as f64,
        }
    }
}

fn f16_to_f64(h: u16) -> f64 {
    let sign = if h & 0x8000 != 0 { -1.0 } else { 1.0 };
    let exp = ((h >> 10) & 0x1f) as i32;
    let frac = (h & 0x3ff) as f64;
    sign * match exp {
        0 => frac * 2f64.powi(-24),
        31 if frac == 0.0 => f64::INFINITY,
        31 => f64::NAN,
        _ => (1.0 + frac / 1024.0) * 2f64.powi(exp - 15),
    }
}

/// A tensor found in the pickle: a strided view of a storage.
#[derive(Debug, Clone, PartialEq)]
pub struct TensorRef {
    pub storage: String,
    pub dtype: DType,
    pub offset: usize,
    pub shape: Vec<usize>,
    pub stride: Vec<usize>,
}

/// A loaded `.pt` file: the pickled object with tensors resolved, and the raw storages.
#[derive(Debug, Clone)]
pub struct TorchFile {
    /// The object; tensors appear as `Pickle::Call` of `torch._utils._rebuild_tensor_v2` (see [`TorchFile::tensor`]).
    pub root: Pickle,
    storages: HashMap<String, Vec<u8>>,
    source: String,
}

impl TorchFile {
    /// Reads a torch zip checkpoint.
    pub fn read(path: impl AsRef<Path>) -> Result<TorchFile> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|e| HandError::io(path, "cannot read", e))?;
        Self::from_bytes(&bytes, &path.display().to_string())
    }

    /// Parses the bytes of a torch zip checkpoint; `source` names it in errors.
    pub fn from_bytes(bytes: &[u8], source: &str) -> Result<TorchFile> {
        let bad = |m: String| HandError::format(source, "torch checkpoint", m);
        if !bytes.starts_with(b"PK\x03\x04") {
            return Err(bad(if bytes.starts_with(&[0x80]) {
                "legacy (non-zip) torch serialisation is not supported; re-save with torch >= 1.6"
                    .into()
            } else {
                "not a zip archive (wrong magic)".into()
            }));
        }
        let mut zip =
            zip::ZipArchive::new(Cursor::new(bytes)).map_err(|e| bad(format!("bad zip: {e}")))?;
        let pkl_name = zip
            .file_names()
            .find(|n| n.ends_with("/data.pkl") || *n == "data.pkl")
            .map(str::to_string)
            .ok_or_else(|| bad("no data.pkl record".into()))?;
        let prefix = pkl_name.trim_end_matches("data.pkl").to_string();
        let mut read_entry = |name: &str| -> Result<Vec<u8>> {
            let mut f = zip
                .by_name(name)
                .map_err(|e| bad(format!("record {name}: {e}")))?;
            let mut v = Vec::new();
            f.read_to_end(&mut v)
                .map_err(|e| bad(format!("record {name}: {e}")))?;
            Ok(v)
        };
        let pkl = read_entry(&pkl_name)?;
        let root = read_pickle(&pkl).map_err(|m| bad(format!("{pkl_name}: {m}")))?;
        let mut storages = HashMap::new();
        let mut keys = Vec::new();
        collect_storage_keys(&root, &mut keys);
        for key in keys {
            if let std::collections::hash_map::Entry::Vacant(slot) = storages.entry(key) {
                let data = read_entry(&format!("{prefix}data/{}", slot.key()))?;
                slot.insert(data);
            }
        }
        Ok(TorchFile {
            root,
            storages,
            source: source.to_string(),
        })
    }

    /// Interprets `v` as a tensor: its view description, or None if `v` is not a tensor.
    pub fn tensor_ref(v: &Pickle) -> Option<TensorRef> {
        let Pickle::Call { callable, args } = v else {
            return None;
        };
        if !(callable.is_global("torch._utils", "_rebuild_tensor_v2")
            || callable.is_global("torch._utils", "_rebuild_tensor"))
        {
            return None;
        }
        let a = args.as_seq()?;
        let Pickle::PersistentId(id) = a.first()? else {
            return None;
        };
        let id = id.as_seq()?;
        let dtype = match id.get(1)? {
            Pickle::Global { name, .. } => DType::from_storage(name)?,
            _ => return None,
        };
        let dims = |p: &Pickle| -> Option<Vec<usize>> {
            p.as_seq()?
                .iter()
                .map(|x| x.as_int().map(|i| i as usize))
                .collect()
        };
        Some(TensorRef {
            storage: id.get(2)?.as_str()?.to_string(),
            dtype,
            offset: a.get(1)?.as_int()? as usize,
            shape: dims(a.get(2)?)?,
            stride: dims(a.get(3)?)?,
        })
    }

    /// The elements of tensor `v` in row-major order, as f64, with its shape.
    pub fn tensor(&self, v: &Pickle, what: &str) -> Result<(Vec<usize>, Vec<f64>)> {
        let bad = |m: String| {
            HandError::format(
                self.source.clone(),
                "torch checkpoint",
                format!("{what}: {m}"),
            )
        };
        let t = Self::tensor_ref(v).ok_or_else(|| bad("not a tensor".into()))?;
        let data = self
            .storages
            .get(&t.storage)
            .ok_or_else(|| bad(format!("storage {} missing", t.storage)))?;
        if t.shape.len() != t.stride.len() {
            return Err(bad(format!(
                "shape {:?} and stride {:?} differ in rank",
                t.shape, t.stride
            )));
        }
        let n: usize = t.shape.iter().product();
        let elems = data.len() / t.dtype.size();
        let max = t.offset
            + t.shape
                .iter()
                .zip(&t.stride)
                .map(|(s, st)| s.saturating_sub(1) * st)
                .sum::<usize>();
        if n > 0 && max >= elems {
            return Err(bad(format!(
                "view reaches element {max} of a storage of {elems} (truncated?)"
            )));
        }
        let mut out = Vec::with_capacity(n);
        let mut idx = vec![0usize; t.shape.len()];
        for _ in 0..n {
            let e = t.offset + idx.iter().zip(&t.stride).map(|(i, s)| i * s).sum::<usize>();
            out.push(
                t.dtype
                    .decode(&data[e * t.dtype.size()..(e + 1) * t.dtype.size()]),
            );
            for d in (0..idx.len()).rev() {
                idx[d] += 1;
                if idx[d] < t.shape[d] {
                    break;
                }
                idx[d] = 0;
            }
        }
        Ok((t.shape, out))
    }
}

fn collect_storage_keys(v: &Pickle, keys: &mut Vec<String>) {
    if let Some(t) = TorchFile::tensor_ref(v) {
        keys.push(t.storage);
        return;
    }
    match v {
        Pickle::List(items) | Pickle::Tuple(items) => {
            items.iter().for_each(|x| collect_storage_keys(x, keys))
        }
        Pickle::Dict(items) => items.iter().for_each(|(k, x)| {
            collect_storage_keys(k, keys);
            collect_storage_keys(x, keys)
        }),
        Pickle::Call { callable, args } => {
            collect_storage_keys(callable, keys);
            collect_storage_keys(args, keys)
        }
        Pickle::Build { object, state } => {
            collect_storage_keys(object, keys);
            collect_storage_keys(state, keys)
        }
        _ => {}
    }
}

/// Builds checkpoint contents: storages are added, then referenced from the pickled object.
#[derive(Debug, Default)]
pub struct TorchWriter {
    storages: Vec<(DType, Vec<u8>)>,
}

impl TorchWriter {
    /// Adds an f32 storage and returns its key.
    pub fn add_f32(&mut self, values: &[f32]) -> String {
        let bytes = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        self.storages.push((DType::F32, bytes));
        (self.storages.len() - 1).to_string()
    }

    /// A tensor view `(storage key, offset, shape)` with contiguous strides, on the CPU.
    pub fn tensor(&self, key: &str, offset: usize, shape: &[usize]) -> Pickle {
        let index: usize = key.parse().unwrap_or(0);
        let (dtype, bytes) = &self.storages[index.min(self.storages.len().saturating_sub(1))];
        let numel = bytes.len() / dtype.size();
        let mut stride = vec![1usize; shape.len()];
        for d in (0..shape.len().saturating_sub(1)).rev() {
            stride[d] = stride[d + 1] * shape[d + 1];
        }
        let ints = |v: &[usize]| Pickle::Tuple(v.iter().map(|&x| Pickle::Int(x as i64)).collect());
        Pickle::Call {
            callable: Box::new(Pickle::Global {
                module: "torch._utils".into(),
                name: "_rebuild_tensor_v2".into(),
            }),
            args: Box::new(Pickle::Tuple(vec![
                Pickle::PersistentId(Box::new(Pickle::Tuple(vec![
                    Pickle::Str("storage".into()),
                    Pickle::Global {
                        module: "torch".into(),
                        name: dtype.storage_name().into(),
                    },
                    Pickle::Str(key.into()),
                    Pickle::Str("cpu".into()),
                    Pickle::Int(numel as i64),
                ]))),
                Pickle::Int(offset as i64),
                ints(shape),
                ints(&stride),
                Pickle::Bool(false),
                Pickle::Call {
                    callable: Box::new(Pickle::Global {
                        module: "collections".into(),
                        name: "OrderedDict".into(),
                    }),
                    args: Box::new(Pickle::Tuple(vec![])),
                },
            ])),
        }
    }

    /// Serialises `root` and the storages as a zip archive `archive/{data.pkl, data/<key>, version, byteorder}`
    /// (stored, uncompressed, as torch writes them).
    pub fn to_bytes(&self, root: &Pickle) -> Result<Vec<u8>> {
        let err = |e: String| HandError::format("torch writer", "torch checkpoint", e);
        let mut zip = zip::ZipWriter::new(Cursor::new(Vec::new()));
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Stored)
            .last_modified_time(zip::DateTime::default());
        let mut put = |name: &str, data: &[u8]| -> Result<()> {
            zip.start_file(name, opts).map_err(|e| err(e.to_string()))?;
            zip.write_all(data).map_err(|e| err(e.to_string()))
        };
        put("archive/data.pkl", &write_pickle(root))?;
        put("archive/byteorder", b"little")?;
        for (i, (_, bytes)) in self.storages.iter().enumerate() {
            put(&format!("archive/data/{i}"), bytes)?;
        }
        put("archive/version", b"3\n")?;
        Ok(zip.finish().map_err(|e| err(e.to_string()))?.into_inner())
    }
}
