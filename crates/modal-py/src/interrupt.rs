//! Ctrl-C during long native calls: the work runs on a worker thread with a
//! [`Cancel`] token installed (modal-core's long loops poll it), while the
//! calling thread, without the GIL, wakes every [`CHECK_INTERVAL`] to run
//! `Python::check_signals` with the GIL. On a pending signal (a
//! `KeyboardInterrupt` from Python's default SIGINT handler) it cancels
//! the token, waits for the worker to stop (the loops poll every few
//! hundred steps) and raises the signal handler's exception; the partial
//! result is dropped.

use modal_core::cancel::{with_token, Cancel};
use pyo3::prelude::*;
use std::sync::mpsc;
use std::time::Duration;

/// How often the calling thread looks for a pending signal.
pub const CHECK_INTERVAL: Duration = Duration::from_millis(50);

/// Runs `work` with the GIL released and Ctrl-C honoured: `work`'s result,
/// or the exception of a signal handler (`KeyboardInterrupt`) raised while
/// it ran, within about [`CHECK_INTERVAL`] plus one poll of the loop.
pub fn interruptible<R: Send>(py: Python<'_>, work: impl FnOnce() -> R + Send) -> PyResult<R> {
    let token = &Cancel::new();
    py.detach(move || {
        std::thread::scope(|s| {
            let (done, finished) = mpsc::channel();
            let worker = s.spawn(move || {
                let r = with_token(token, work);
                // The receiver waits until this arrives or the work is cancelled.
                let _ = done.send(());
                r
            });
            loop {
                match finished.recv_timeout(CHECK_INTERVAL) {
                    Ok(()) | Err(mpsc::RecvTimeoutError::Disconnected) => break,
                    Err(mpsc::RecvTimeoutError::Timeout) => {
                        if let Err(e) = Python::attach(|py| py.check_signals()) {
                            token.cancel();
                            // The loops stop at their next poll; the result is dropped.
                            let _ = join(worker);
                            return Err(e);
                        }
                    }
                }
            }
            Ok(join(worker))
        })
    })
}

/// The worker's result; its panic continues on this thread (pyo3 turns it
/// into `PanicException`, as for work run on the calling thread).
fn join<R>(worker: std::thread::ScopedJoinHandle<'_, R>) -> R {
    worker.join().unwrap_or_else(|p| std::panic::resume_unwind(p))
}
