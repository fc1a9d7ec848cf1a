//! The memory a call may ask for: every size a caller sets (step counts,
//! frequency counts, element and mode counts, filter orders) is turned into
//! the bytes it implies, with overflow-safe arithmetic, and refused with an
//! [`ArgumentError::TooLarge`] that states the size, the memory and the
//! limit, before anything is allocated. A size the machine could never hold
//! is an error like any other bad argument, not a panic or a killed process.
//!
//! The limit is one number for the process: [`DEFAULT_LIMIT_BYTES`] (4 GiB)
//! unless [`set_limit_bytes`] (or the environment variable
//! `MODALSPACE_MEMORY_LIMIT_BYTES`, read once at the first check) says
//! otherwise. It bounds what one call keeps (a simulation's record, an FRF's
//! samples, a model's matrices), not the whole process.
//!
//! # Examples
//!
//! ```
//! use modal_core::memory;
//! // 10^9 records of 7 f64 each: 56 GB, refused under the default limit.
//! let e = memory::check("n_steps", 1_000_000_000, "records", 7 * 8, "record fewer with decimation").unwrap_err();
//! assert_eq!(e.arg(), "n_steps");
//! assert!(e.to_string().contains("56.0 GB"), "{e}");
//! assert!(memory::check("n_steps", 1000, "records", 56, "record fewer").is_ok());
//! ```

use crate::error::{ArgName, ArgumentError};
use std::sync::atomic::{AtomicU64, Ordering};

/// The default limit (bytes): 4 GiB per call.
pub const DEFAULT_LIMIT_BYTES: u64 = 4 << 30;

/// The environment variable read once, at the first check, when
/// [`set_limit_bytes`] has not been called.
pub use crate::error::MEMORY_LIMIT_ENV as LIMIT_ENV;

/// 0: not set yet (read the environment at the first check).
static LIMIT: AtomicU64 = AtomicU64::new(0);

/// The limit in force (bytes).
pub fn limit_bytes() -> u64 {
    match LIMIT.load(Ordering::Relaxed) {
        0 => {
            let from_env = std::env::var(LIMIT_ENV)
                .ok()
                .and_then(|v| v.trim().parse::<u64>().ok())
                .filter(|&v| v > 0)
                .unwrap_or(DEFAULT_LIMIT_BYTES);
            // A concurrent set_limit_bytes wins over the environment.
            let _ = LIMIT.compare_exchange(0, from_env, Ordering::Relaxed, Ordering::Relaxed);
            LIMIT.load(Ordering::Relaxed)
        }
        v => v,
    }
}

/// Sets the limit (bytes, >= 1) for every later call of the process.
pub fn set_limit_bytes(bytes: u64) -> Result<(), ArgumentError> {
    if bytes == 0 {
        return Err(ArgumentError::out_of_range("bytes", 0, ">= 1"));
    }
    LIMIT.store(bytes, Ordering::Relaxed);
    Ok(())
}

/// `Ok(count * bytes_each)` when that fits the limit, else the error about
/// `arg` stating `count` `what` of `bytes_each` B, the total and the limit,
/// with `hint` (what the caller can change, never empty).
pub fn check(
    arg: impl Into<ArgName>,
    count: u128,
    what: &str,
    bytes_each: u128,
    hint: &'static str,
) -> Result<u128, ArgumentError> {
    let bytes = count.saturating_mul(bytes_each);
    let limit = limit_bytes();
    if bytes <= limit as u128 {
        return Ok(bytes);
    }
    Err(ArgumentError::TooLarge {
        arg: arg.into(),
        what: format!("{count} {what} of {bytes_each} B"),
        bytes: u64::try_from(bytes).unwrap_or(u64::MAX),
        limit,
        hint,
    })
}
