//! The shipped checkpoint for the commands whose `--checkpoint` is optional
//! ([`model::shipped`] finds it).

use anyhow::Context;
use std::path::PathBuf;

/// The shipped checkpoint's directory; the error adds the flag that avoids it.
pub fn checkpoint() -> anyhow::Result<PathBuf> {
    model::shipped::checkpoint().context("no shipped checkpoint to use (or pass --checkpoint DIR)")
}
