//! One worker pool instead of two (measured in `benches/layers.rs`, see the commit log).
//!
//! candle 0.11 runs every element-wise op over at least 64 Ki elements on its own spin-barrier
//! pool (`candle-bp-*`, `CANDLE_NUM_THREADS - 1` workers beside the calling thread), while the
//! custom ops and candle's matmul run on rayon. On a machine with few, shared cores the two pools
//! compete: the caller spins in the barrier until a descheduled worker gets a core back. Every
//! backward node pays one such element-wise op (candle accumulates each gradient onto zeros), so
//! on this project's 2-core machine about a quarter of a block's fwd+bwd samples were that spin.
//! With one candle thread the element-wise ops run inline (they are memory-bound and short) and
//! rayon keeps the cores. Results are bitwise unchanged.

/// Environment variable read once by candle when its pool is first used.
pub const CANDLE_THREADS_VAR: &str = "CANDLE_NUM_THREADS";

/// Runs candle's element-wise ops on the calling thread, unless `CANDLE_NUM_THREADS` is already
/// set. Call it at program start, before the first tensor op (candle reads the variable once);
/// later calls change nothing. Returns the value in effect.
pub fn single_candle_pool() -> String {
    match std::env::var(CANDLE_THREADS_VAR) {
        Ok(v) => v,
        Err(_) => {
            std::env::set_var(CANDLE_THREADS_VAR, "1");
            "1".into()
        }
    }
}
