//! The built-in ShadowHand, built once per process and shared by every call.

use crate::errors::Outcome;
use hand::HandModel;
use std::sync::{Arc, OnceLock};

static SHADOWHAND: OnceLock<Arc<HandModel>> = OnceLock::new();

/// The built-in ShadowHand.
pub fn get() -> Outcome<Arc<HandModel>> {
    if let Some(hand) = SHADOWHAND.get() {
        return Ok(hand.clone());
    }
    let built = Arc::new(HandModel::shadowhand()?);
    Ok(SHADOWHAND.get_or_init(|| built).clone())
}
