//! `Model.sample`'s sampling options: the fields of [`SamplerSettings`], named as its fields
//! (`gagrasp sample`'s flags with underscores), with its defaults.

use crate::options::{choice, count, real, unsigned, Options};
use model::{GuidePoint, SamplerSettings};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Every option's name, in the order `gagrasp sample --help` lists the flags.
pub const NAMES: [&str; 12] = [
    "n",
    "seed",
    "guidance",
    "guidance_last",
    "guidance_clip",
    "guidance_penetration",
    "ddim",
    "eta",
    "guide_at",
    "batch",
    "polish_steps",
    "polish_oversample",
];

/// The settings of a call: the defaults with each option given replacing its own.
pub fn settings(options: &Options<'_>) -> PyResult<SamplerSettings> {
    let mut s = SamplerSettings::default();
    for (name, v) in options.given() {
        match name {
            "n" => s.n = count(name, v)?,
            "seed" => s.seed = unsigned(name, v)?,
            "guidance" => s.guidance = real(name, v)?,
            "guidance_last" => s.guidance_last = count(name, v)?,
            "guidance_clip" => s.guidance_clip = real(name, v)?,
            "guidance_penetration" => s.guidance_penetration = real(name, v)?,
            "ddim" => s.ddim = count(name, v)?,
            "eta" => s.eta = real(name, v)?,
            "guide_at" => s.guide_at = choice(name, v, &GuidePoint::ALL, GuidePoint::name)?,
            "batch" => s.batch = count(name, v)?,
            "polish_steps" => s.polish_steps = unsigned(name, v)? as usize,
            "polish_oversample" => s.polish_oversample = count(name, v)?,
            // the other options given (the object's: cloud, scale) are the caller's
            _ => {}
        }
    }
    Ok(s)
}

/// The defaults as a dict, one entry per option.
pub fn defaults(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = SamplerSettings::default();
    let out = PyDict::new(py);
    out.set_item("n", d.n)?;
    out.set_item("seed", d.seed)?;
    out.set_item("guidance", d.guidance)?;
    out.set_item("guidance_last", d.guidance_last)?;
    out.set_item("guidance_clip", d.guidance_clip)?;
    out.set_item("guidance_penetration", d.guidance_penetration)?;
    out.set_item("ddim", d.ddim)?;
    out.set_item("eta", d.eta)?;
    out.set_item("guide_at", d.guide_at.name())?;
    out.set_item("batch", d.batch)?;
    out.set_item("polish_steps", d.polish_steps)?;
    out.set_item("polish_oversample", d.polish_oversample)?;
    Ok(out)
}
