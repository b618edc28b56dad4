//! Sensor noise: reproducible Gaussian measurement errors from a counter-based stream, so a
//! robot's noise depends only on its `noise_seed` and the measurement index, never on the
//! thread, the pack or the order of evaluation.

use crate::real::sin_cos_unfused;

/// The SplitMix64 finalizer: a bijective mix of a 64-bit counter.
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// U(i) in [0, 1): the top 53 bits of h(i).
fn uniform(i: u64) -> f64 {
    (splitmix64(i) >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// The noise stream of one robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensor {
    /// Standard deviations of the errors on x, y, theta, v, w.
    pub sigma: [f64; 5],
    /// h(noise_seed).
    pub key: u64,
}

impl Sensor {
    pub fn new(sigma: [f64; 5], noise_seed: u64) -> Self {
        Self {
            sigma,
            key: splitmix64(noise_seed),
        }
    }

    pub fn is_noisy(&self) -> bool {
        self.sigma.iter().any(|&s| s > 0.0)
    }

    /// The measurement error n_j (Box-Muller on two uniforms per component).
    pub fn error(&self, j: u64) -> [f64; 5] {
        std::array::from_fn(|c| {
            if self.sigma[c] == 0.0 {
                return 0.0;
            }
            let i = self
                .key
                .wrapping_add(10u64.wrapping_mul(j))
                .wrapping_add(2 * c as u64);
            let (u1, u2) = (uniform(i), uniform(i.wrapping_add(1)));
            let (_, cos) = sin_cos_unfused(2.0 * std::f64::consts::PI * u2);
            self.sigma[c] * (-2.0 * (1.0 - u1).ln()).sqrt() * cos
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_are_standard_normal_and_reproducible() {
        let sensor = Sensor::new([1.0, 2.0, 0.0, 0.5, 1.0], 42);
        let n = 50_000;
        let draws: Vec<[f64; 5]> = (0..n).map(|j| sensor.error(j)).collect();
        for (c, sigma) in sensor.sigma.iter().enumerate() {
            let mean = draws.iter().map(|d| d[c]).sum::<f64>() / n as f64;
            let var = draws.iter().map(|d| (d[c] - mean).powi(2)).sum::<f64>() / n as f64;
            assert!(
                mean.abs() < 0.02 * sigma.max(1.0),
                "component {c}: mean {mean}"
            );
            assert!(
                (var.sqrt() - sigma).abs() < 0.02 * sigma.max(0.01),
                "component {c}: sd {}",
                var.sqrt()
            );
        }
        assert_eq!(sensor.error(7), Sensor::new(sensor.sigma, 42).error(7));
        assert_ne!(sensor.error(7), Sensor::new(sensor.sigma, 43).error(7));
    }
}
