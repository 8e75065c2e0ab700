//! NumPy `.npy` arrays (format 1.0/2.0: magic `\x93NUMPY`, version, header dict, raw C-order data) and
//! `.npz` archives of them; numeric arrays as f64 and unicode string arrays (`<U n`, UCS-4).

use std::io::{Cursor, Read, Write};
use std::path::Path;

use crate::error::{GeomError, Result};

/// An array read from a `.npy`.
#[derive(Debug, Clone, PartialEq)]
pub enum NpyArray {
    /// Any numeric dtype widened to f64, with its shape.
    Numeric { shape: Vec<usize>, data: Vec<f64> },
    /// A unicode string array.
    Strings {
        shape: Vec<usize>,
        data: Vec<String>,
    },
}

/// Encodes an f64 array as `.npy` (`<f8`).
pub fn npy_f64(shape: &[usize], data: &[f64]) -> Vec<u8> {
    let mut out = header("<f8", shape);
    data.iter()
        .for_each(|v| out.extend_from_slice(&v.to_le_bytes()));
    out
}

/// Encodes strings as a `.npy` `<U n` array (n = longest string in characters).
pub fn npy_strings(data: &[String]) -> Vec<u8> {
    let width = data
        .iter()
        .map(|s| s.chars().count())
        .max()
        .unwrap_or(1)
        .max(1);
    let mut out = header(&format!("<U{width}"), &[data.len()]);
    for s in data {
        let mut n = 0;
        for c in s.chars() {
            out.extend_from_slice(&(c as u32).to_le_bytes());
            n += 1;
        }
        out.extend(std::iter::repeat_n(0u8, 4 * (width - n)));
    }
    out
}

fn header(descr: &str, shape: &[usize]) -> Vec<u8> {
    let dims = match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let mut dict = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {dims}, }}");
    while (10 + dict.len() + 1) % 64 != 0 {
        dict.push(' ');
    }
    dict.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(dict.len() as u16).to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    out
}

/// Decodes a `.npy`; `source` names it in errors.
pub fn parse_npy(bytes: &[u8], source: &str) -> Result<NpyArray> {
    let bad = |m: String| GeomError::malformed(source, "npy array", m);
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(bad("wrong magic (expected \\x93NUMPY)".into()));
    }
    let (len, start) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 if bytes.len() >= 12 => (
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
            12,
        ),
        v => return Err(bad(format!("unsupported format version {v}"))),
    };
    let text = bytes
        .get(start..start + len)
        .and_then(|h| std::str::from_utf8(h).ok())
        .ok_or_else(|| bad("truncated or non-text header".into()))?;
    let field = |key: &str| -> Option<&str> {
        let i = text.find(&format!("'{key}'"))? + key.len() + 2;
        Some(text[i..].trim_start().strip_prefix(':')?.trim_start())
    };
    let descr = field("descr")
        .and_then(|s| s.strip_prefix('\'')?.split('\'').next())
        .ok_or_else(|| bad(format!("no descr in header {text:?}")))?;
    if field("fortran_order").is_some_and(|s| s.starts_with("True")) {
        return Err(bad("Fortran-order arrays are not supported".into()));
    }
    let shape_text = field("shape")
        .and_then(|s| s.strip_prefix('(')?.split(')').next())
        .ok_or_else(|| bad(format!("no shape in header {text:?}")))?;
    let shape: Vec<usize> = shape_text
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse()
                .map_err(|_| bad(format!("bad shape {shape_text:?}")))
        })
        .collect::<Result<_>>()?;
    let n: usize = shape.iter().product();
    let body = &bytes[start + len..];
    let (kind, width) = (
        descr.as_bytes().get(1).copied().unwrap_or(b'?'),
        descr[2.min(descr.len())..].parse::<usize>().unwrap_or(0),
    );
    if descr.starts_with('>') {
        return Err(bad(format!("big-endian dtype {descr:?} is not supported")));
    }
    let need = n * if kind == b'U' { 4 * width } else { width };
    if body.len() < need || width == 0 {
        return Err(bad(format!(
            "dtype {descr:?} shape {shape:?} needs {need} data bytes, found {} (truncated?)",
            body.len()
        )));
    }
    let elem = |i: usize| &body[i * width..(i + 1) * width];
    let data: Vec<f64> = match (kind, width) {
        (b'f', 8) => (0..n)
            .map(|i| f64::from_le_bytes(elem(i).try_into().unwrap_or([0; 8])))
            .collect(),
        (b'f', 4) => (0..n)
            .map(|i| f32::from_le_bytes(elem(i).try_into().unwrap_or([0; 4])) as f64)
            .collect(),
        (b'i', 8) => (0..n)
            .map(|i| i64::from_le_bytes(elem(i).try_into().unwrap_or([0; 8])) as f64)
            .collect(),
        (b'i', 4) => (0..n)
            .map(|i| i32::from_le_bytes(elem(i).try_into().unwrap_or([0; 4])) as f64)
            .collect(),
        (b'U', w) => {
            let data = (0..n)
                .map(|i| {
                    body[i * 4 * w..(i + 1) * 4 * w]
                        .chunks_exact(4)
                        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                        .take_while(|&c| c != 0)
                        .map(|c| char::from_u32(c).unwrap_or('\u{fffd}'))
                        .collect()
                })
                .collect();
            return Ok(NpyArray::Strings { shape, data });
        }
        _ => return Err(bad(format!("unsupported dtype {descr:?}"))),
    };
    Ok(NpyArray::Numeric { shape, data })
}

/// Reads a `.npy` file.
pub fn read_npy(path: impl AsRef<Path>) -> Result<NpyArray> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|e| GeomError::io(path, "cannot read", e))?;
    parse_npy(&bytes, &path.display().to_string())
}

/// Writes named `.npy` payloads into a `.npz` (zip, stored) atomically.
pub fn write_npz(path: impl AsRef<Path>, arrays: &[(&str, Vec<u8>)]) -> Result<()> {
    let path = path.as_ref();
    let err = |e: String| GeomError::malformed(path.display().to_string(), "npz archive", e);
    let mut zip = zip::ZipWriter::new(Cursor::new(Vec::new()));
    let opts =
        zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    for (name, data) in arrays {
        zip.start_file(format!("{name}.npy"), opts)
            .map_err(|e| err(e.to_string()))?;
        zip.write_all(data).map_err(|e| err(e.to_string()))?;
    }
    let bytes = zip.finish().map_err(|e| err(e.to_string()))?.into_inner();
    crate::write_atomic(path, &bytes)?;
    Ok(())
}

/// Reads every array of a `.npz`, by name (without `.npy`).
pub fn read_npz(path: impl AsRef<Path>) -> Result<Vec<(String, NpyArray)>> {
    let path = path.as_ref();
    let source = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| GeomError::io(path, "cannot read", e))?;
    let bad = |m: String| GeomError::malformed(source.clone(), "npz archive", m);
    let mut zip = zip::ZipArchive::new(Cursor::new(bytes))
        .map_err(|e| bad(format!("not a zip archive: {e}")))?;
    let mut out = Vec::new();
    for i in 0..zip.len() {
        let mut f = zip.by_index(i).map_err(|e| bad(e.to_string()))?;
        let name = f.name().trim_end_matches(".npy").to_string();
        let mut data = Vec::new();
        f.read_to_end(&mut data)
            .map_err(|e| bad(format!("{name}: {e}")))?;
        out.push((name.clone(), parse_npy(&data, &format!("{source}:{name}"))?));
    }
    Ok(out)
}
