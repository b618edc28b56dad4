//! Shared helpers of the integration tests: robots built through the public column API.

#![allow(dead_code)]

use passwmr_core::{COLUMNS, Robot, Settings, SupervisorKind, robots_from_columns};

/// Every column by name with the core's default (columns.rs); the required ones, the start
/// x0, y0, theta0, at 0.
pub fn defaults() -> Vec<(&'static str, f64)> {
    COLUMNS
        .iter()
        .map(|c| (c.name, c.default.unwrap_or(0.0)))
        .collect()
}

pub fn settings(supervisor: SupervisorKind, dt: f64, t_end: f64) -> Settings {
    Settings {
        dt,
        t_end,
        supervisor,
        controller: passwmr_core::Controller::Switching,
        decouple: true,
        log_switches: 1000,
        record_every: None,
        world: None,
        reference: passwmr_core::supervisor::Reference::Switched,
        switching: passwmr_core::Switching::Event,
    }
}

/// Robots from per-robot overrides of the defaults, by column name (a name the core does not
/// know fails the test rather than being ignored).
pub fn robots(
    overrides: &[&[(&str, f64)]],
    settings: &Settings,
) -> Result<Vec<Robot>, passwmr_core::Error> {
    for (name, _) in overrides.iter().flat_map(|o| o.iter()) {
        assert!(
            COLUMNS.iter().any(|c| c.name == *name),
            "no input column {name:?}"
        );
    }
    let columns: Vec<Vec<f64>> = defaults()
        .iter()
        .map(|(name, default)| {
            overrides
                .iter()
                .map(|o| {
                    o.iter()
                        .find(|(n, _)| n == name)
                        .map_or(*default, |(_, v)| *v)
                })
                .collect()
        })
        .collect();
    let slices: Vec<&[f64]> = columns.iter().map(Vec::as_slice).collect();
    robots_from_columns(&slices, settings)
}

pub fn robot(overrides: &[(&str, f64)], settings: &Settings) -> Robot {
    robots(&[overrides], settings).expect("valid robot")[0]
}

/// A deterministic pseudo-random stream in [0, 1): the core's own SplitMix64 over a counter.
pub struct Stream(pub u64);

impl Stream {
    pub fn next(&mut self) -> f64 {
        let z = passwmr_core::sensor::splitmix64(self.0);
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    pub fn uniform(&mut self, low: f64, high: f64) -> f64 {
        low + (high - low) * self.next()
    }
}

/// n random robots (start, b, theta2, d and tau_d drawn from the stream of `seed`), the rest the
/// defaults.
pub fn random_robots(n: usize, settings: &Settings, seed: u64) -> Vec<Robot> {
    let mut stream = Stream(seed);
    let rows: Vec<Vec<(&str, f64)>> = (0..n)
        .map(|_| {
            vec![
                ("x0", stream.uniform(-2.0, 2.0)),
                ("y0", stream.uniform(-2.0, 2.0)),
                ("theta0", stream.uniform(-3.1, 3.1)),
                ("b", stream.uniform(0.5, 3.0)),
                ("theta2", stream.uniform(0.6, 1.5)),
                ("d", stream.uniform(0.0, 0.3)),
                ("tau_d", stream.uniform(0.0, 1.0)),
            ]
        })
        .collect();
    let refs: Vec<&[(&str, f64)]> = rows.iter().map(Vec::as_slice).collect();
    robots(&refs, settings).unwrap()
}

/// The fig4 preset's robot (python/passwmr/presets.py): m = 1, b = 106, k_v = 2e4
/// (|lambda| = 141.4 rad/s), k_w = 400, b_w = 40, delta_o = 10, delta_m = 0.01, tau_d = 0.5.
pub const FIG4: [(&str, f64); 11] = [
    ("x0", 0.5),
    ("y0", 1.0),
    ("b", 106.0),
    ("k_v", 2.0e4),
    ("k_w", 400.0),
    ("b_w", 40.0),
    ("delta_o", 10.0),
    ("delta_m", 0.01),
    ("tau_d", 0.5),
    ("d", 0.05),
    ("theta2", std::f64::consts::FRAC_PI_2),
];

/// Debug prints every float's shortest round-trip form (NaN included, which == would not
/// equate), so equal strings mean bit-identical runs.
pub fn bits(runs: &[passwmr_core::RobotRun]) -> String {
    format!("{runs:?}")
}

/// The robots' runs are the same bit for bit whatever the thread count, the kernel and the
/// pack width (each robot alone, in a pack of one lane, is the reference).
pub fn assert_bit_identical_across_threads_and_kernels(robots: &[Robot], settings: &Settings) {
    use passwmr_core::{Kernel, run_batch, run_batch_with, run_robot};
    let cancel = std::sync::atomic::AtomicBool::new(false);
    let alone: Vec<_> = robots
        .iter()
        .map(|r| run_robot(r, settings, &cancel).unwrap())
        .collect();
    for threads in [Some(1), Some(3), None] {
        let runs = run_batch(robots, settings, threads, &cancel).unwrap();
        assert_eq!(bits(&runs), bits(&alone), "threads {threads:?}");
    }
    for kernel in Kernel::available() {
        let packed = run_batch_with(kernel, robots, settings, Some(2), &cancel).unwrap();
        assert_eq!(bits(&packed), bits(&alone), "kernel {}", kernel.name());
    }
}
