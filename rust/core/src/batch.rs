//! Many robots at once: rayon over tasks of a few packs, each pack stepping its robots in SIMD
//! lanes with the widest instruction set the CPU has (chosen at run time, so one wheel runs
//! everywhere). Lanes never mix and no operation is fused, so the results are the same bit for
//! bit whatever the thread count, the pack width or the instruction set.

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use crate::error::Error;
use crate::params::{Robot, Settings};
use crate::run::{RobotRun, run_pack};

/// Robots per rayon task: a few packs, enough to amortize the task, small enough to balance.
const TASK: usize = 32;

/// The instruction sets the batch kernel is compiled for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernel {
    /// x86-64 baseline (SSE2) or any other architecture: packs of 4.
    Baseline,
    /// AVX2: packs of 4 robots, one 256-bit register per quantity.
    Avx2,
    /// AVX-512F: packs of 8 robots, one 512-bit register per quantity.
    Avx512,
}

impl Kernel {
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Baseline => "baseline",
            Kernel::Avx2 => "avx2",
            Kernel::Avx512 => "avx512",
        }
    }

    /// The kernels this CPU can run, narrowest first.
    pub fn available() -> Vec<Kernel> {
        let mut kernels = vec![Kernel::Baseline];
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                kernels.push(Kernel::Avx2);
            }
            if std::arch::is_x86_feature_detected!("avx512f") {
                kernels.push(Kernel::Avx512);
            }
        }
        kernels
    }

    /// The widest available kernel, or the one named by PASSWMR_KERNEL if this CPU has it.
    pub fn detect() -> Kernel {
        let available = Kernel::available();
        let wanted = std::env::var("PASSWMR_KERNEL").ok();
        available
            .iter()
            .copied()
            .find(|k| wanted.as_deref() == Some(k.name()))
            .unwrap_or(available[available.len() - 1])
    }

    /// Run `robots` in packs; only call with a kernel from [`Kernel::available`].
    fn run(
        self,
        robots: &[Robot],
        settings: &Settings,
        cancel: &AtomicBool,
    ) -> Option<Vec<RobotRun>> {
        match self {
            Kernel::Baseline => packs::<4>(robots, settings, cancel),
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `available()` saw the CPU report AVX2 before this kernel could be chosen.
            Kernel::Avx2 => unsafe { packs_avx2(robots, settings, cancel) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: as above, for AVX-512F.
            Kernel::Avx512 => unsafe { packs_avx512(robots, settings, cancel) },
            #[cfg(not(target_arch = "x86_64"))]
            _ => packs::<4>(robots, settings, cancel),
        }
    }
}

#[inline(always)]
fn packs<const L: usize>(
    robots: &[Robot],
    settings: &Settings,
    cancel: &AtomicBool,
) -> Option<Vec<RobotRun>> {
    let mut runs = Vec::with_capacity(robots.len());
    for pack in robots.chunks(L) {
        runs.extend(run_pack::<L>(pack, settings, cancel)?);
    }
    Some(runs)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn packs_avx2(robots: &[Robot], settings: &Settings, cancel: &AtomicBool) -> Option<Vec<RobotRun>> {
    packs::<8>(robots, settings, cancel)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn packs_avx512(
    robots: &[Robot],
    settings: &Settings,
    cancel: &AtomicBool,
) -> Option<Vec<RobotRun>> {
    packs::<16>(robots, settings, cancel)
}

/// Run every robot; `threads = None` uses rayon's global pool. Results are in input order.
pub fn run_batch(
    robots: &[Robot],
    settings: &Settings,
    threads: Option<usize>,
    cancel: &AtomicBool,
) -> Result<Vec<RobotRun>, Error> {
    run_batch_with(Kernel::detect(), robots, settings, threads, cancel)
}

/// [`run_batch`] with a chosen kernel (one of [`Kernel::available`]).
pub fn run_batch_with(
    kernel: Kernel,
    robots: &[Robot],
    settings: &Settings,
    threads: Option<usize>,
    cancel: &AtomicBool,
) -> Result<Vec<RobotRun>, Error> {
    if !Kernel::available().contains(&kernel) {
        return Err(Error::InvalidSetting {
            name: "kernel",
            value: kernel.name().into(),
            reason: "this CPU lacks its instruction set".into(),
        });
    }
    let work = || -> Option<Vec<RobotRun>> {
        let tasks: Option<Vec<Vec<RobotRun>>> = robots
            .par_chunks(TASK)
            .map(|task| kernel.run(task, settings, cancel))
            .collect();
        tasks.map(|t| t.into_iter().flatten().collect())
    };
    let runs = match threads {
        None => work(),
        Some(0) => {
            return Err(Error::InvalidSetting {
                name: "threads",
                value: "0".into(),
                reason: "must be >= 1 (or None for all cores)".into(),
            });
        }
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| Error::InvalidSetting {
                name: "threads",
                value: n.to_string(),
                reason: e.to_string(),
            })?
            .install(work),
    };
    match runs {
        Some(runs) if !cancel.load(Ordering::Relaxed) => Ok(runs),
        _ => Err(Error::Interrupted),
    }
}
