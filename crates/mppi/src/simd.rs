//! The widest vector instructions the CPU has, chosen at run time for the planner's hot loops.
//!
//! The build targets x86-64-v3 (AVX2, 8 f32 lanes per instruction; `.cargo/config.toml`). On a
//! CPU with AVX-512 (16 lanes) the hot loops — the batched model with its sampled inputs, the
//! agent and pair geometry, every cost term, the random bits and the Box–Muller transform — run a
//! second copy of their code, compiled with AVX-512 enabled, that [`simd_fn!`] selects on each
//! call from one flag. The two copies perform the same IEEE operations in the same order on each
//! lane (no fused multiply-adds that the other lacks, no reordered reductions: the loops are
//! lane-wise), so the plans are bit-identical either way — tested (`tests/simd.rs`) on any
//! machine that has both (the test passes without checking anything where the CPU lacks AVX-512).
//! A new hot loop — a new cost term's — gets the AVX-512 copy only inside `simd_fn!`; outside it,
//! it runs the AVX2 copy on every CPU, as correct and slower.
//!
//! The flag is detected once (`is_x86_feature_detected!`); `GRACHT_SIMD=avx2` in the environment
//! keeps the AVX2 copy, and [`set_level`] switches it (benchmarks and the test).
//!
//! The only `unsafe` of the crate is here: calling a `#[target_feature]` function, which is sound
//! because the flag is set to AVX-512 only when the CPU reports every feature it enables.

use std::sync::atomic::{AtomicU8, Ordering};

/// Which copy of the hot loops runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Level {
    /// The build's baseline: AVX2 + FMA (x86-64-v3).
    Avx2,
    /// AVX-512 (F, VL, BW, DQ): twice the lanes per instruction.
    Avx512,
}

impl Level {
    pub fn name(self) -> &'static str {
        match self {
            Level::Avx2 => "avx2",
            Level::Avx512 => "avx512",
        }
    }
}

const UNDECIDED: u8 = 0;
const AVX2: u8 = 1;
const AVX512: u8 = 2;
static LEVEL: AtomicU8 = AtomicU8::new(UNDECIDED);

/// Whether this CPU can run the AVX-512 copy.
pub fn avx512_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512vl")
            && std::arch::is_x86_feature_detected!("avx512bw")
            && std::arch::is_x86_feature_detected!("avx512dq")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

fn decide() -> u8 {
    let wanted = std::env::var("GRACHT_SIMD").ok();
    if wanted.as_deref().map(str::trim) == Some("avx2") || !avx512_available() {
        AVX2
    } else {
        AVX512
    }
}

/// The copy that runs now.
pub fn level() -> Level {
    if wide() { Level::Avx512 } else { Level::Avx2 }
}

/// Chooses the copy to run from now on (for the whole process); AVX-512 only where the CPU has
/// it. Returns the level in effect.
pub fn set_level(level: Level) -> Level {
    let code = match level {
        Level::Avx512 if avx512_available() => AVX512,
        _ => AVX2,
    };
    LEVEL.store(code, Ordering::Relaxed);
    self::level()
}

/// Whether the AVX-512 copy runs (decided on first use).
#[inline(always)]
pub fn wide() -> bool {
    match LEVEL.load(Ordering::Relaxed) {
        AVX512 => true,
        AVX2 => false,
        _ => {
            let code = decide();
            LEVEL.store(code, Ordering::Relaxed);
            code == AVX512
        }
    }
}

/// Defines a function (no return value, no generics) whose body is compiled twice — for the
/// baseline and with AVX-512 enabled — and runs the copy [`wide`] selects.
macro_rules! simd_fn {
    ($(#[$meta:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $body:block) => {
        $(#[$meta])*
        #[allow(unsafe_code)]
        $vis fn $name($($arg: $ty),*) {
            #[inline(always)]
            fn body($($arg: $ty),*) $body
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
            fn wide($($arg: $ty),*) {
                body($($arg),*)
            }
            #[cfg(target_arch = "x86_64")]
            if $crate::simd::wide() {
                // SAFETY: `simd::wide()` is true only when the CPU has every feature `wide`
                // is compiled with (`simd::avx512_available`).
                unsafe { wide($($arg),*) };
                return;
            }
            body($($arg),*)
        }
    };
}
pub(crate) use simd_fn;
