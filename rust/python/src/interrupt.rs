//! Heavy work runs with the interpreter detached, on a worker thread, while the calling thread
//! polls for signals so that Ctrl-C stops the run within a fraction of a second.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// Run `work(cancel)` detached from the interpreter. If a signal handler raises (Ctrl-C gives
/// KeyboardInterrupt), `cancel` is set, the work is awaited, and the handler's exception returned.
pub fn detach_interruptible<T, F>(py: Python<'_>, work: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce(&AtomicBool) -> T + Send,
{
    let cancel = AtomicBool::new(false);
    py.detach(|| {
        let caller = std::thread::current();
        std::thread::scope(|scope| {
            let worker = scope.spawn(|| {
                let out = work(&cancel);
                caller.unpark();
                out
            });
            let mut signal = Ok(());
            while !worker.is_finished() {
                std::thread::park_timeout(SIGNAL_POLL);
                if signal.is_ok() && !worker.is_finished() {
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
