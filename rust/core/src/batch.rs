//! Many robots at once: rayon over tasks of a few packs, each pack stepping its robots in SIMD
//! lanes with the widest instruction set the CPU has (chosen at run time, so one wheel runs
//! everywhere). Lanes never mix and every kernel fuses the same multiply-adds (the sin/cos
//! polynomials'; in software on a CPU without FMA), so the results are the same bit for
//! bit whatever the thread count, the pack width or the instruction set.

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use crate::error::Error;
use crate::params::{Robot, Settings, batch_len, robots_from_columns};
use crate::run::{Outcome, RobotRun, Sample, SwitchRecord, run_pack};

/// Robots per rayon task: a few packs, enough to amortize the task, small enough to balance.
const TASK: usize = 32;

/// The instruction sets the batch kernel is compiled for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernel {
    /// x86-64 baseline (SSE2) or any other architecture: packs of 4. On x86-64 its fused
    /// multiply-adds are calls to the runtime's fma: the same bits, about 4x slower than unfused.
    Baseline,
    /// AVX2 and FMA: packs of 8 robots, two 256-bit registers per quantity.
    Avx2,
    /// AVX-512F and FMA: packs of 16 robots, two 512-bit registers per quantity (two
    /// independent chains keep the units busy: packs of 8 ran 1.8x slower).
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
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                kernels.push(Kernel::Avx2);
            }
            if std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("fma")
            {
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
            // SAFETY: `available()` saw the CPU report AVX2 and FMA before this kernel was chosen.
            Kernel::Avx2 => unsafe { packs_avx2(robots, settings, cancel) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: as above, for AVX-512F and FMA.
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
#[target_feature(enable = "avx2,fma")]
fn packs_avx2(robots: &[Robot], settings: &Settings, cancel: &AtomicBool) -> Option<Vec<RobotRun>> {
    packs::<8>(robots, settings, cancel)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,fma")]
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
    check_threads(threads)?;
    if threads == Some(1) || robots.len() <= TASK {
        // One task, or one thread: on the calling thread, without waking or building a pool
        // (a small call costs tens of microseconds less).
        let runs = kernel.run(robots, settings, cancel);
        return in_pool(None, 1, cancel, || runs);
    }
    let work = || -> Option<Vec<RobotRun>> {
        let tasks: Option<Vec<Vec<RobotRun>>> = robots
            .par_chunks(TASK)
            .map(|task| kernel.run(task, settings, cancel))
            .collect();
        tasks.map(|t| t.into_iter().flatten().collect())
    };
    in_pool(threads, robots.len().div_ceil(TASK), cancel, work)
}

/// Zero threads cannot run anything: refused wherever a thread count comes in.
fn check_threads(threads: Option<usize>) -> Result<(), Error> {
    if threads == Some(0) {
        return Err(Error::InvalidSetting {
            name: "threads",
            value: "0".into(),
            reason: "must be >= 1 (or None for all cores)".into(),
        });
    }
    Ok(())
}

/// Run `work` on rayon's global pool (`threads = None`) or on a pool of its own of at most
/// `units` threads, the pieces the work splits into: more could only idle (threads = 10,000 for
/// 200 robots spent a minute creating them), and results do not depend on the count. A `work`
/// that returns None, or a cancel flag raised meanwhile, means the run was interrupted.
pub fn in_pool<T: Send>(
    threads: Option<usize>,
    units: usize,
    cancel: &AtomicBool,
    work: impl FnOnce() -> Option<T> + Send,
) -> Result<T, Error> {
    check_threads(threads)?;
    let out = match threads.map(|n| n.min(units.max(1))) {
        None => work(),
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
    match out {
        Some(out) if !cancel.load(Ordering::Relaxed) => Ok(out),
        _ => Err(Error::Interrupted),
    }
}

/// Robots validated and run at a time by [`run_columns`]: memory then stays proportional to the
/// outputs, not to the per-robot working state of the whole batch.
const CHUNK: usize = 1 << 16;

/// What a batch reports: a summary per robot, and the logged switches and samples with the
/// index of their robot.
#[derive(Debug, Default)]
pub struct BatchOutput {
    pub outcomes: Vec<Outcome>,
    pub switches: Vec<(usize, SwitchRecord)>,
    pub trajectory: Vec<(usize, Sample)>,
}

/// The columns of robots start..stop (a column of one value is shared by all).
fn chunk<'a>(columns: &[&'a [f64]], start: usize, stop: usize) -> Vec<&'a [f64]> {
    columns
        .iter()
        .map(|c| if c.len() == 1 { *c } else { &c[start..stop] })
        .collect()
}

fn offset(error: Error, start: usize, columns: &[&[f64]]) -> Error {
    match error {
        Error::InvalidValue {
            field,
            robot,
            value,
            reason,
        } => {
            let shared = crate::COLUMNS
                .iter()
                .position(|c| c.name == field)
                .is_some_and(|j| columns[j].len() == 1);
            let robot = if shared { robot } else { robot + start };
            Error::InvalidValue {
                field,
                robot,
                value,
                reason,
            }
        }
        other => other,
    }
}

/// The robots start..stop of the columns, built (and validated) in pieces of 4,096 in parallel
/// (on a pool of `threads`, as [`in_pool`]). An error is the first piece's that has one (within
/// a piece, as [`robots_from_columns`] reports: by column, then robot), whatever the threads.
fn robots_in(
    columns: &[&[f64]],
    (start, stop): (usize, usize),
    settings: &Settings,
    threads: Option<usize>,
    cancel: &AtomicBool,
) -> Result<Vec<Robot>, Error> {
    // Pieces small enough that each is built in cache.
    const PIECE: usize = 4096;
    let piece = |a: usize| {
        let b = (a + PIECE).min(stop);
        robots_from_columns(&chunk(columns, a, b), settings).map_err(|e| offset(e, a, columns))
    };
    if stop - start <= PIECE {
        return piece(start); // one piece: no pool to wake or build
    }
    let starts: Vec<usize> = (start..stop).step_by(PIECE).collect();
    let pieces: Vec<Result<Vec<Robot>, Error>> = in_pool(threads, starts.len(), cancel, || {
        Some(starts.par_iter().map(|&a| piece(a)).collect())
    })?;
    let mut robots = Vec::with_capacity(stop - start);
    for piece in pieces {
        robots.extend(piece?);
    }
    Ok(robots)
}

/// Check every robot of the columns (see [`robots_from_columns`]) without running any.
pub fn validate_columns(
    columns: &[&[f64]],
    settings: &Settings,
    threads: Option<usize>,
) -> Result<(), Error> {
    let n = batch_len(columns)?;
    settings.validate()?;
    let cancel = AtomicBool::new(false);
    check_threads(threads)?;
    for start in (0..n).step_by(CHUNK) {
        let stop = (start + CHUNK).min(n);
        robots_in(columns, (start, stop), settings, threads, &cancel)?;
    }
    Ok(())
}

/// Validate and run the robots of the columns chunk by chunk, in input order. Every robot is
/// validated before any runs: a batch of one chunk is, as its chunk is built; a larger one is
/// checked whole first.
pub fn run_columns(
    columns: &[&[f64]],
    settings: &Settings,
    threads: Option<usize>,
    cancel: &AtomicBool,
) -> Result<BatchOutput, Error> {
    let n = batch_len(columns)?;
    settings.validate()?;
    check_threads(threads)?;
    if n > CHUNK {
        validate_columns(columns, settings, threads)?;
    }
    let mut out = BatchOutput {
        outcomes: Vec::with_capacity(n),
        ..BatchOutput::default()
    };
    for start in (0..n).step_by(CHUNK) {
        let stop = (start + CHUNK).min(n);
        let robots = robots_in(columns, (start, stop), settings, threads, cancel)?;
        for (i, run) in run_batch(&robots, settings, threads, cancel)?
            .into_iter()
            .enumerate()
        {
            out.outcomes.push(run.outcome);
            out.switches
                .extend(run.switches.into_iter().map(|s| (start + i, s)));
            out.trajectory
                .extend(run.trajectory.into_iter().map(|s| (start + i, s)));
        }
    }
    Ok(out)
}
