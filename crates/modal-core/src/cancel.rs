//! Cooperative cancellation of long computations: a front end (Python on
//! Ctrl-C, a CLI on SIGINT) raises a [`Cancel`] flag from another thread,
//! and the long loops (the simulation steppers, `lsim`, the Monte-Carlo
//! samples, the dense and Hessenberg FRF kernels) poll it, every
//! [`POLL_INTERVAL`] cheap iterations ([`requested`]) or every expensive
//! one ([`cancelled`]: a sample, a dense solve), and stop early.
//!
//! A loop that stops early returns what it holds so far as if it had
//! finished (a simulation's record ends early, an FRF holds NaN at the
//! frequencies it did not reach, a Monte-Carlo run has fewer samples): the
//! caller that raised the flag knows it did and discards the result
//! (`modalspace` raises `KeyboardInterrupt`). Without a token on
//! the thread (every caller that never cancels), a poll is one relaxed
//! atomic load every [`POLL_INTERVAL`] iterations.
//!
//! The flag itself is `core`-only (no_std); the per-thread installation
//! ([`with_token`], [`requested`]) needs `std`.

use core::sync::atomic::{AtomicBool, Ordering};

/// Loop iterations between two polls of the flag: at ~1 us per step a
/// loop notices a cancellation within a fraction of a millisecond.
pub const POLL_INTERVAL: usize = 256;

/// A flag that asks a long computation to stop; shared by reference
/// between the thread that computes and the one that cancels.
#[derive(Debug, Default)]
pub struct Cancel(AtomicBool);

impl Cancel {
    /// A flag not raised.
    pub const fn new() -> Self {
        Self(AtomicBool::new(false))
    }

    /// Asks the computation to stop.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::Release);
    }

    /// Whether [`Self::cancel`] was called.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Acquire)
    }
}

#[cfg(feature = "std")]
mod scope {
    use super::{Cancel, POLL_INTERVAL};
    use core::sync::atomic::{AtomicUsize, Ordering};
    use std::cell::Cell;

    /// Threads that have a token installed (so a poll on a process
    /// without any is one load).
    static INSTALLED: AtomicUsize = AtomicUsize::new(0);

    std::thread_local! {
        static CURRENT: Cell<Option<&'static Cancel>> = const { Cell::new(None) };
    }

    /// Runs `f` with `token` as this thread's cancellation flag: the loops
    /// `f` runs on this thread poll it through [`requested`]. The previous
    /// token (if any) is back when `f` returns or unwinds.
    pub fn with_token<R>(token: &Cancel, f: impl FnOnce() -> R) -> R {
        struct Restore(Option<&'static Cancel>);
        impl Drop for Restore {
            fn drop(&mut self) {
                CURRENT.with(|c| c.set(self.0));
                INSTALLED.fetch_sub(1, Ordering::Relaxed);
            }
        }
        // SAFETY: the reference is only reachable through CURRENT, which
        // `Restore` resets before `token`'s borrow ends (also on unwind).
        let token: &'static Cancel = unsafe { &*(token as *const Cancel) };
        INSTALLED.fetch_add(1, Ordering::Relaxed);
        let _restore = Restore(CURRENT.with(|c| c.replace(Some(token))));
        f()
    }

    /// This thread's token, to hand to worker threads ([`with_current`]).
    pub fn current() -> Option<&'static Cancel> {
        if INSTALLED.load(Ordering::Relaxed) == 0 {
            return None;
        }
        CURRENT.with(|c| c.get())
    }

    /// Runs `f` under `token` (from [`current`] on the spawning thread),
    /// or plainly for `None`.
    pub fn with_current<R>(token: Option<&Cancel>, f: impl FnOnce() -> R) -> R {
        match token {
            Some(t) => with_token(t, f),
            None => f(),
        }
    }

    /// The poll of a long loop at iteration `k`: true when this thread's
    /// token was cancelled, checked every [`POLL_INTERVAL`] iterations.
    #[inline]
    pub fn requested(k: usize) -> bool {
        k.is_multiple_of(POLL_INTERVAL) && cancelled()
    }

    /// Whether this thread's token was cancelled: the poll of a loop whose
    /// every iteration is long (a Monte-Carlo sample).
    #[inline]
    pub fn cancelled() -> bool {
        current().is_some_and(Cancel::is_cancelled)
    }
}

#[cfg(feature = "std")]
pub use scope::{cancelled, current, requested, with_current, with_token};

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::*;

    #[test]
    fn a_loop_sees_its_own_threads_token_only() {
        assert!(!requested(0), "no token installed");
        let token = Cancel::new();
        let other = Cancel::new();
        other.cancel();
        with_token(&token, || {
            assert!(!requested(0));
            token.cancel();
            assert!(requested(0) && !requested(1), "polled every POLL_INTERVAL");
            assert!(requested(POLL_INTERVAL));
            std::thread::scope(|s| {
                s.spawn(|| assert!(!requested(0), "another thread has no token"));
                let t = current();
                s.spawn(move || with_current(t, || assert!(requested(0), "handed over")));
            });
        });
        assert!(!requested(0), "restored");
        with_token(&Cancel::new(), || assert!(!requested(0)));
    }
}
