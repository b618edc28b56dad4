//! Runs with subnormal numbers flushed to zero. A robot that settles drives its state towards
//! zero; once squares and products fall below 2.2e-308 every SIMD operation on them takes a
//! microcode assist (measured: 41 ns per robot-step against 6.9 for the other robots of the
//! default sweep). Flush-to-zero (results) and denormals-are-zero (inputs) make those values
//! exact zeros instead: nothing above 2.2e-308 changes, and every kernel, thread count and pack
//! width still computes the same bits because every run holds [`flush_subnormals`].

/// Subnormals flushed to zero on this thread until the returned guard drops (also on a panic),
/// which restores the caller's mode. A guard, not a closure: the run loops stay inlined into
/// each kernel's target-feature function (through a closure they ran 4x slower).
#[inline(always)]
#[must_use = "the mode is restored when the guard drops"]
pub fn flush_subnormals() -> Flush {
    Flush::set()
}

/// The thread's floating-point control word while a run holds it.
pub struct Flush {
    #[cfg_attr(
        not(any(target_arch = "x86_64", target_arch = "aarch64")),
        allow(dead_code)
    )]
    saved: u64,
}

#[cfg(target_arch = "x86_64")]
impl Flush {
    /// MXCSR bit 15: flush-to-zero; bit 6: denormals-are-zero (every x86-64 CPU with SSE2 has DAZ
    /// but the first Pentium 4 steppings, which cannot run x86-64).
    const BITS: u32 = (1 << 15) | (1 << 6);

    #[inline(always)]
    fn set() -> Flush {
        let mut saved: u32 = 0;
        // SAFETY: stmxcsr/ldmxcsr read and write the SSE control word of this thread only; the
        // value written is the one read with two mode bits set, no exception unmasked.
        unsafe {
            std::arch::asm!("stmxcsr [{}]", in(reg) &mut saved, options(nostack));
            let flushed = saved | Self::BITS;
            std::arch::asm!("ldmxcsr [{}]", in(reg) &flushed, options(nostack, readonly));
        }
        Flush {
            saved: u64::from(saved),
        }
    }
}

#[cfg(target_arch = "x86_64")]
impl Drop for Flush {
    #[inline(always)]
    fn drop(&mut self) {
        let saved = self.saved as u32;
        // SAFETY: restores the control word read in `set`.
        unsafe { std::arch::asm!("ldmxcsr [{}]", in(reg) &saved, options(nostack, readonly)) }
    }
}

#[cfg(target_arch = "aarch64")]
impl Flush {
    /// FPCR bit 24 (FZ): flush subnormal inputs and results to zero.
    const BITS: u64 = 1 << 24;

    #[inline(always)]
    fn set() -> Flush {
        let saved: u64;
        // SAFETY: FPCR is this thread's floating-point control register; only FZ is changed.
        unsafe {
            std::arch::asm!("mrs {}, fpcr", out(reg) saved, options(nostack));
            std::arch::asm!("msr fpcr, {}", in(reg) saved | Self::BITS, options(nostack));
        }
        Flush { saved }
    }
}

#[cfg(target_arch = "aarch64")]
impl Drop for Flush {
    #[inline(always)]
    fn drop(&mut self) {
        // SAFETY: restores the register read in `set`.
        unsafe { std::arch::asm!("msr fpcr, {}", in(reg) self.saved, options(nostack)) }
    }
}

/// Other architectures run with the default mode: the same results above 2.2e-308, subnormals
/// kept (and slower).
#[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
impl Flush {
    #[inline(always)]
    fn set() -> Flush {
        Flush { saved: 0 }
    }
}

#[cfg(test)]
mod tests {
    use super::flush_subnormals;

    #[test]
    #[cfg(any(target_arch = "x86_64", target_arch = "aarch64"))]
    fn a_subnormal_result_is_zero_inside_and_kept_outside() {
        let tiny = std::hint::black_box(f64::MIN_POSITIVE);
        let half = std::hint::black_box(0.5);
        let guard = flush_subnormals();
        let inside = std::hint::black_box(tiny) * half;
        drop(guard);
        assert_eq!(inside, 0.0);
        assert!(tiny * half > 0.0, "the caller's mode is restored");
    }

    #[test]
    fn values_above_the_subnormal_range_are_unchanged() {
        let a: f64 = std::hint::black_box(1.0e-300);
        let b: f64 = std::hint::black_box(3.0e-7);
        let guard = flush_subnormals();
        let inside = std::hint::black_box(a) * b;
        drop(guard);
        assert_eq!(inside.to_bits(), (a * b).to_bits());
    }
}
