//! Sensor noise: reproducible Gaussian measurement errors from a counter-based stream, so a
//! robot's noise depends only on its `noise_seed` and the measurement index, never on the
//! thread, the pack or the order of evaluation.

use crate::model::State;
use crate::real::{Lanes, sin_cos_unfused};

/// The SplitMix64 finalizer: a bijective mix of a 64-bit counter.
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// 2^52 as the bits of an f64: or-ing an integer below 2^52 into its mantissa and subtracting
/// 2^52 converts the integer exactly, with integer and float operations that vectorize on every
/// x86-64 (a u64 -> f64 conversion instruction needs AVX-512DQ).
const TWO_52_BITS: u64 = 0x4330_0000_0000_0000;
const TWO_52: f64 = 4_503_599_627_370_496.0;

/// An integer below 2^52 as an f64, exactly.
#[inline(always)]
fn small_to_f64(x: u64) -> f64 {
    f64::from_bits(TWO_52_BITS | x) - TWO_52
}

/// U(i) in [0, 1): the top 53 bits of h(i), times 2^-53. The 53-bit integer is converted in two
/// exact halves (below 2^21 and below 2^32), so the value is exactly `(h >> 11) as f64`.
#[inline(always)]
pub fn uniform(i: u64) -> f64 {
    let top = splitmix64(i) >> 11;
    let (hi, lo) = (top >> 32, top & 0xFFFF_FFFF);
    (small_to_f64(hi) * 4_294_967_296.0 + small_to_f64(lo)) * (1.0 / (1u64 << 53) as f64)
}

/// ln x for a normal positive x, branch-free so that it vectorizes: musl's (fdlibm's) log
/// without its special cases (x here is 1 - u1, in [2^-53, 1]): x = 2^k (1 + f) with 1 + f in
/// [sqrt(2)/2, sqrt(2)), ln(1 + f) = 2 artanh(s), s = f / (2 + f), by its minimax polynomial.
/// Below 1 ulp from the correctly rounded value.
#[allow(clippy::excessive_precision)] // the constants as fdlibm publishes them
#[inline(always)]
pub fn ln(x: f64) -> f64 {
    const LN2_HI: f64 = 6.931_471_803_691_238_164_90e-01;
    const LN2_LO: f64 = 1.908_214_929_270_587_700_02e-10;
    const LG: [f64; 7] = [
        6.666_666_666_666_735_130e-01,
        3.999_999_999_940_941_908e-01,
        2.857_142_874_366_239_149e-01,
        2.222_219_843_214_978_396e-01,
        1.818_357_216_161_805_012e-01,
        1.531_383_769_920_937_332e-01,
        1.479_819_860_511_658_591e-01,
    ];
    let bits = x.to_bits();
    // the high word moved so that its exponent field is k + 1023 with 1 + f in [sqrt(2)/2, sqrt(2))
    let hx = (bits >> 32) + (0x3ff0_0000 - 0x3fe6_a09e);
    let k = small_to_f64(hx >> 20) - 1023.0;
    let high = (hx & 0x000f_ffff) + 0x3fe6_a09e;
    let f = f64::from_bits((high << 32) | (bits & 0xFFFF_FFFF)) - 1.0;
    let hfsq = 0.5 * f * f;
    let s = f / (2.0 + f);
    let z = s * s;
    let w = z * z;
    let t1 = w * (LG[1] + w * (LG[3] + w * LG[5]));
    let t2 = z * (LG[0] + w * (LG[2] + w * (LG[4] + w * LG[6])));
    let r = t2 + t1;
    s * (hfsq + r) + k * LN2_LO - hfsq + f + k * LN2_HI
}

/// sigma times the standard normal of counters i and i + 1 (Box-Muller); exactly 0 where sigma
/// is 0 (no noise, no draw). Plain scalar code without branches: a loop of it over a pack's
/// lanes vectorizes, and each lane computes the same bits as one robot alone.
#[inline(always)]
fn draw(sigma: f64, i: u64) -> f64 {
    let (u1, u2) = (uniform(i), uniform(i.wrapping_add(1)));
    let (_, cos) = sin_cos_unfused(2.0 * std::f64::consts::PI * u2);
    let n = sigma * (-2.0 * ln(1.0 - u1)).sqrt() * cos;
    if sigma == 0.0 { 0.0 } else { n }
}

/// The counter of component c of measurement j: key + 10 j + 2 c.
#[inline(always)]
fn counter(key: u64, j: u64, c: usize) -> u64 {
    key.wrapping_add(10u64.wrapping_mul(j))
        .wrapping_add(2 * c as u64)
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
        std::array::from_fn(|c| draw(self.sigma[c], counter(self.key, j, c)))
    }
}

/// The noise streams of a pack of L robots, lane by lane: each lane's draws are its robot's
/// [`Sensor::error`], bit for bit, whatever its pack mates.
#[derive(Debug, Clone, Copy)]
pub struct PackSensor<const L: usize> {
    sigma: [[f64; L]; 5],
    key: [u64; L],
    /// Whether any lane has noise on component c (a component without any is not drawn).
    noisy: [bool; 5],
}

impl<const L: usize> PackSensor<L> {
    pub fn new(lanes: [Sensor; L]) -> Self {
        let sigma = std::array::from_fn(|c| lanes.map(|s| s.sigma[c]));
        Self {
            sigma,
            key: lanes.map(|s| s.key),
            noisy: sigma.map(|lane| lane.iter().any(|&s| s != 0.0)),
        }
    }

    /// Lane i of component c of `error` := n_{j[i]} of lane i's robot, where `at[i]`; the other
    /// lanes keep their value.
    #[inline(always)]
    pub fn measure(&self, error: &mut State<Lanes<L>>, j: &[u64; L], at: &[bool; L]) {
        for c in 0..5 {
            if !self.noisy[c] {
                continue; // every lane's draw is 0, as error already holds for every lane
            }
            // a loop, not Lanes::from_fn: a closure this large is compiled apart, without the
            // kernel's SIMD instructions (it cost 37 % of a noisy run)
            let lane = &mut error[c].0;
            for i in 0..L {
                let n = draw(self.sigma[c][i], counter(self.key[i], j[i], c));
                lane[i] = if at[i] { n } else { lane[i] };
            }
        }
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

    #[test]
    fn uniforms_are_the_top_53_bits_exactly() {
        for i in (0..200_000u64).map(|i| i.wrapping_mul(0x9E37_79B9_7F4A_7C15)) {
            let exact = (splitmix64(i) >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
            assert_eq!(uniform(i).to_bits(), exact.to_bits(), "counter {i}");
        }
    }

    #[test]
    fn ln_is_within_an_ulp_of_libm_on_the_draws_range() {
        let ulp = |x: f64| f64::from_bits(x.to_bits() + 1) - x;
        let mut worst: f64 = 0.0;
        for i in 0..400_000u64 {
            // 1 - u1 over [2^-53, 1]: uniforms, and their small end on a log scale
            let x = if i % 2 == 0 {
                1.0 - uniform(i)
            } else {
                2f64.powf(-53.0 * (i as f64 / 400_000.0))
            };
            let exact = x.ln();
            worst = worst.max((ln(x) - exact).abs() / ulp(exact.abs().max(f64::MIN_POSITIVE)));
        }
        assert!(worst <= 1.0, "worst error {worst} ulp");
        assert_eq!(ln(1.0), 0.0);
        assert_eq!(ln(2f64.powi(-53)), -53.0 * std::f64::consts::LN_2);
    }

    #[test]
    fn a_lane_draws_what_its_robot_draws_alone() {
        let sensors: [Sensor; 4] = std::array::from_fn(|i| {
            let mut sigma = [0.1 * (i + 1) as f64, 0.0, 0.02, 0.5, 1e-3];
            sigma[i % 5] = 0.0;
            Sensor::new(sigma, 1000 + i as u64)
        });
        let pack = PackSensor::new(sensors);
        let mut error = State::from_element(Lanes::<4>([0.0; 4]));
        for j in 0..500u64 {
            let js = [j, 3 * j, j + 7, j / 2];
            let at = [true, j % 3 == 0, true, j % 2 == 1];
            let before = error;
            pack.measure(&mut error, &js, &at);
            for (i, sensor) in sensors.iter().enumerate() {
                let want = if at[i] {
                    sensor.error(js[i])
                } else {
                    std::array::from_fn(|c| before[c].0[i])
                };
                for c in 0..5 {
                    assert_eq!(
                        error[c].0[i].to_bits(),
                        want[c].to_bits(),
                        "lane {i}, c {c}"
                    );
                }
            }
        }
    }
}
