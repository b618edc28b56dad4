//! Heavy work runs with the interpreter detached, on a worker thread, while the calling thread
//! polls for signals so that Ctrl-C stops the run within a fraction of a second.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// Robot-steps of work below which a run is brief: about a millisecond on one core.
pub const BRIEF: u64 = 1 << 16;

/// Run `work(cancel)` detached from the interpreter. If a signal handler raises (Ctrl-C gives
/// KeyboardInterrupt), `cancel` is set, the work is awaited, and the handler's exception returned.
/// `robot_steps` is the size of the work: one under [`BRIEF`] runs on the calling thread, as
/// a watcher thread would cost more than the run and no one could press Ctrl-C in time.
pub fn detach_interruptible<T, F>(py: Python<'_>, robot_steps: u64, work: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce(&AtomicBool) -> T + Send,
{
    let cancel = AtomicBool::new(false);
    if robot_steps < BRIEF {
        return Ok(py.detach(|| work(&cancel)));
    }
    // Set by the worker before it wakes the caller: `is_finished` may still be false right
    // after the wake-up, and waiting on it would cost a whole poll period.
    let finished = AtomicBool::new(false);
    py.detach(|| {
        let caller = std::thread::current();
        std::thread::scope(|scope| {
            let worker = scope.spawn(|| {
                // Set on the way out even if `work` panics: the caller would otherwise park
                // forever, and Ctrl-C could not reach it.
                let _done = Done(&finished, &caller);
                work(&cancel)
            });
            let mut signal = Ok(());
            while !finished.load(Ordering::Acquire) {
                std::thread::park_timeout(SIGNAL_POLL);
                if signal.is_ok() && !finished.load(Ordering::Acquire) {
                    signal = Python::attach(|py| py.check_signals());
                    if signal.is_err() {
                        cancel.store(true, Ordering::Relaxed);
                    }
                }
            }
            let out = worker
                .join()
                .map_err(|_| PyRuntimeError::new_err("passwmr: the simulation thread panicked"))?;
            signal.map(|()| out)
        })
    })
}

/// Marks the work finished and wakes the caller when dropped (at return or in a panic).
struct Done<'a>(&'a AtomicBool, &'a std::thread::Thread);

impl Drop for Done<'_> {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Release);
        self.1.unpark();
    }
}
