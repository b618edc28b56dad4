//! Many teams at once: teams of one size in packs of SIMD lanes (team/pack.rs), rayon over the
//! packs, each pack compiled for the widest instruction set the CPU has (as the robots' batch,
//! crate::batch). Lanes never mix and every kernel computes the same operations, so the results
//! are the same bit for bit whatever the number of threads, the pack mates or the kernel.

use std::sync::atomic::AtomicBool;

use rayon::prelude::*;

use crate::batch::{Kernel, in_pool};
use crate::error::Error;
use crate::params::Settings;
use crate::team::pack::run_pack;
use crate::team::params::Team;
use crate::team::run::TeamRun;

/// Teams per pack of each kernel: one 512-bit (AVX-512), 256-bit (AVX2) or 128-bit register
/// pair per quantity.
fn width(kernel: Kernel) -> usize {
    match kernel {
        Kernel::Baseline => 4,
        Kernel::Avx2 => 8,
        Kernel::Avx512 => 16,
    }
}

/// Run one pack of teams of one size; only call with a kernel from [`Kernel::available`].
fn run_kernel(
    kernel: Kernel,
    teams: &[&Team],
    settings: &Settings,
    cancel: &AtomicBool,
) -> Option<Vec<TeamRun>> {
    match kernel {
        Kernel::Baseline => run_pack::<4>(teams, settings, cancel),
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `available()` saw the CPU report AVX2 and FMA before this kernel was chosen.
        Kernel::Avx2 => unsafe { pack_avx2(teams, settings, cancel) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above, for AVX-512F and FMA.
        Kernel::Avx512 => unsafe { pack_avx512(teams, settings, cancel) },
        #[cfg(not(target_arch = "x86_64"))]
        _ => run_pack::<4>(teams, settings, cancel),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn pack_avx2(teams: &[&Team], settings: &Settings, cancel: &AtomicBool) -> Option<Vec<TeamRun>> {
    run_pack::<8>(teams, settings, cancel)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,fma")]
fn pack_avx512(teams: &[&Team], settings: &Settings, cancel: &AtomicBool) -> Option<Vec<TeamRun>> {
    run_pack::<16>(teams, settings, cancel)
}

/// The packs of a batch: team indices grouped by team size (input order within a size), at
/// most `width` to a pack.
fn packs(teams: &[Team], width: usize) -> Vec<Vec<usize>> {
    let mut order: Vec<usize> = (0..teams.len()).collect();
    order.sort_by_key(|&i| teams[i].n()); // stable: input order within a size
    let mut packs: Vec<Vec<usize>> = Vec::new();
    for i in order {
        match packs.last_mut() {
            Some(p) if p.len() < width && teams[p[0]].n() == teams[i].n() => p.push(i),
            _ => packs.push(vec![i]),
        }
    }
    packs
}

/// Run every team; `threads = None` uses rayon's global pool. Results are in the order of `teams`.
pub fn run_teams(
    teams: &[Team],
    settings: &Settings,
    threads: Option<usize>,
    cancel: &AtomicBool,
) -> Result<Vec<TeamRun>, Error> {
    run_teams_with(Kernel::detect(), teams, settings, threads, cancel)
}

/// [`run_teams`] with a chosen kernel (one of [`Kernel::available`]).
pub fn run_teams_with(
    kernel: Kernel,
    teams: &[Team],
    settings: &Settings,
    threads: Option<usize>,
    cancel: &AtomicBool,
) -> Result<Vec<TeamRun>, Error> {
    if !Kernel::available().contains(&kernel) {
        return Err(Error::InvalidSetting {
            name: "kernel",
            value: kernel.name().into(),
            reason: "this CPU lacks its instruction set".into(),
        });
    }
    let packs = packs(teams, width(kernel));
    let work = || -> Option<Vec<Vec<TeamRun>>> {
        packs
            .par_iter()
            .map(|p| {
                let members: Vec<&Team> = p.iter().map(|&i| &teams[i]).collect();
                run_kernel(kernel, &members, settings, cancel)
            })
            .collect()
    };
    let runs = in_pool(threads, packs.len(), cancel, work)?;
    // back to the order of `teams`
    let mut slots: Vec<Option<TeamRun>> = (0..teams.len()).map(|_| None).collect();
    for (p, pack_runs) in packs.iter().zip(runs) {
        for (&i, run) in p.iter().zip(pack_runs) {
            slots[i] = Some(run);
        }
    }
    Ok(slots.into_iter().flatten().collect())
}

/// Run one team alone (a pack of one); None if `cancel` was raised meanwhile.
pub fn run_team(team: &Team, settings: &Settings, cancel: &AtomicBool) -> Option<TeamRun> {
    run_kernel(Kernel::detect(), &[team], settings, cancel).map(|mut runs| runs.remove(0))
}
