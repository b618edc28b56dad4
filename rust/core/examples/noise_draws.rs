//! What the sensor's Gaussian draws cost alone (issue 16): `PackSensor::measure` of a pack of 8
//! lanes with all five components noisy, compiled for AVX2 + FMA as the avx2 kernel is, in thread
//! CPU time (meaningful on a loaded machine), per robot-step and per draw.
//!
//!     cargo run --release -p passwmr-core --example noise_draws

#[cfg(all(target_arch = "x86_64", target_os = "linux"))]
mod probe {
    use passwmr_core::model::State;
    use passwmr_core::real::Lanes;
    use passwmr_core::sensor::{PackSensor, Sensor};

    #[repr(C)]
    struct Timespec {
        sec: i64,
        nsec: i64,
    }
    unsafe extern "C" {
        fn clock_gettime(clock: i32, tp: *mut Timespec) -> i32;
    }

    /// CPU seconds of this thread (CLOCK_THREAD_CPUTIME_ID).
    fn cpu() -> f64 {
        let mut t = Timespec { sec: 0, nsec: 0 };
        // SAFETY: a valid pointer to a timespec, as clock_gettime(2) requires.
        unsafe { clock_gettime(3, &mut t) };
        t.sec as f64 + t.nsec as f64 * 1e-9
    }

    #[target_feature(enable = "avx2,fma")]
    fn draws(pack: &PackSensor<8>, steps: u64) -> f64 {
        let mut error = State::from_element(Lanes::<8>([0.0; 8]));
        let mut seen = 0.0;
        for k in 0..steps {
            pack.measure(&mut error, &[k; 8], &[true; 8]);
            seen += error[0].0[0] + error[4].0[7]; // keeps the draws alive
        }
        seen
    }

    pub fn main() {
        if !(is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma")) {
            println!("this CPU lacks AVX2 or FMA");
            return;
        }
        let sigma = [0.01, 0.01, 0.1, 1.0, 1.0];
        let pack = PackSensor::new(std::array::from_fn(|i| Sensor::new(sigma, 1000 + i as u64)));
        let steps = 1_000_000u64;
        for _ in 0..5 {
            let start = cpu();
            // SAFETY: AVX2 and FMA were detected above.
            let seen = unsafe { draws(&pack, steps) };
            let per_robot_step = (cpu() - start) / (steps * 8) as f64 * 1e9;
            println!(
                "{per_robot_step:.1} ns CPU per robot-step (5 draws), {:.1} ns per draw [{seen:.3}]",
                per_robot_step / 5.0
            );
        }
    }
}

fn main() {
    #[cfg(all(target_arch = "x86_64", target_os = "linux"))]
    probe::main();
}
