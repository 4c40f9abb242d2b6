//! Run-time choice of the vector instructions the renderer's frame passes run with.
//!
//! A default build targets the architecture's baseline (x86-64: SSE2 only), so that a binary runs
//! on any machine of its architecture. The renderer's texture and road reads are vector gathers,
//! which the baseline lacks; so its three frame passes (tracing a band of tiles, re-tracing a
//! band's silhouette edges, developing a band) are compiled three times on x86-64 — for the
//! baseline, for AVX2 + FMA and for AVX-512 — and the best one the CPU supports is taken at run
//! time. The images are the same on every path: Rust neither fuses nor reorders float operations
//! whatever the target features, and the image-hash test renders on each path the CPU has.
//!
//! This is the crate's only `unsafe` code: calling a function compiled with target features is
//! sound only on a CPU that has them, which [`Isa::available`] checks with
//! `is_x86_feature_detected!` before any such call.

#![allow(unsafe_code)]

use std::sync::atomic::{AtomicU8, Ordering};

/// An instruction-set level the frame passes are compiled for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Isa {
    /// The architecture's baseline (what a default build assumes).
    Baseline = 1,
    /// x86-64 with AVX2, FMA, BMI1/2, LZCNT, POPCNT, F16C, MOVBE (x86-64-v3).
    Avx2 = 2,
    /// x86-64-v3 plus AVX-512 F, BW, CD, DQ, VL (x86-64-v4).
    Avx512 = 3,
}

/// 0: not chosen yet; else the level the renderer uses.
static CHOSEN: AtomicU8 = AtomicU8::new(0);

impl Isa {
    /// Every level, lowest first.
    pub const ALL: [Isa; 3] = [Isa::Baseline, Isa::Avx2, Isa::Avx512];

    /// The level's name.
    pub fn name(self) -> &'static str {
        match self {
            Isa::Baseline => "baseline",
            Isa::Avx2 => "avx2",
            Isa::Avx512 => "avx512",
        }
    }

    /// Whether this CPU runs code of this level.
    pub fn available(self) -> bool {
        match self {
            Isa::Baseline => true,
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => {
                std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
                    && std::arch::is_x86_feature_detected!("bmi1")
                    && std::arch::is_x86_feature_detected!("bmi2")
                    && std::arch::is_x86_feature_detected!("lzcnt")
                    && std::arch::is_x86_feature_detected!("popcnt")
                    && std::arch::is_x86_feature_detected!("f16c")
                    && std::arch::is_x86_feature_detected!("movbe")
            }
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => {
                Isa::Avx2.available()
                    && std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("avx512bw")
                    && std::arch::is_x86_feature_detected!("avx512cd")
                    && std::arch::is_x86_feature_detected!("avx512dq")
                    && std::arch::is_x86_feature_detected!("avx512vl")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The best level this CPU runs.
    pub fn best() -> Isa {
        Isa::ALL
            .into_iter()
            .rev()
            .find(|i| i.available())
            .unwrap_or(Isa::Baseline)
    }

    /// The level named `name` (`baseline`, `avx2`, `avx512`).
    pub fn from_name(name: &str) -> Option<Isa> {
        Isa::ALL.into_iter().find(|i| i.name() == name)
    }

    /// The level the renderer uses: the best one, unless [`Isa::choose`] or the environment
    /// variable `ALIGHT_RENDER_ISA` (a level's name, for measurements) said otherwise.
    pub fn current() -> Isa {
        match CHOSEN.load(Ordering::Relaxed) {
            2 => Isa::Avx2,
            3 => Isa::Avx512,
            1 => Isa::Baseline,
            _ => {
                let asked = std::env::var("ALIGHT_RENDER_ISA")
                    .ok()
                    .and_then(|n| Isa::from_name(&n))
                    .filter(|i| i.available());
                let isa = asked.unwrap_or_else(Isa::best);
                CHOSEN.store(isa as u8, Ordering::Relaxed);
                isa
            }
        }
    }

    /// Use `isa` from now on (all renderers of the process), if this CPU runs it; returns
    /// whether it does. For tests and measurements: the images are the same on every level.
    pub fn choose(isa: Isa) -> bool {
        let ok = isa.available();
        if ok {
            CHOSEN.store(isa as u8, Ordering::Relaxed);
        }
        ok
    }
}

/// Defines the function `$name`, which runs `$imp` — an `#[inline(always)]` function of the same
/// arguments, whose callees on the hot path are `#[inline(always)]` too — compiled for the current
/// level: three copies of the pass on x86-64 (baseline, AVX2, AVX-512), one elsewhere.
macro_rules! multiversion {
    ($(#[$meta:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) => $imp:path;) => {
        $(#[$meta])*
        #[allow(unsafe_code, clippy::too_many_arguments)]
        $vis fn $name($($arg: $ty),*) {
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt,f16c,movbe")]
            unsafe fn avx2($($arg: $ty),*) {
                $imp($($arg),*)
            }
            #[cfg(target_arch = "x86_64")]
            #[target_feature(
                enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt,f16c,movbe,avx512f,avx512bw,avx512cd,avx512dq,avx512vl"
            )]
            unsafe fn avx512($($arg: $ty),*) {
                $imp($($arg),*)
            }
            match $crate::isa::Isa::current() {
                #[cfg(target_arch = "x86_64")]
                // SAFETY: `Isa::current` is only ever a level that `Isa::available` confirmed on
                // this CPU, so the target features the copy is compiled with are present.
                $crate::isa::Isa::Avx512 => unsafe { avx512($($arg),*) },
                #[cfg(target_arch = "x86_64")]
                // SAFETY: as above.
                $crate::isa::Isa::Avx2 => unsafe { avx2($($arg),*) },
                _ => $imp($($arg),*),
            }
        }
    };
}
pub(crate) use multiversion;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_are_ordered_and_the_baseline_always_runs() {
        assert!(Isa::Baseline.available());
        assert!(Isa::best().available());
        assert!(Isa::Avx2 < Isa::Avx512);
        if Isa::Avx512.available() {
            assert!(Isa::Avx2.available());
        }
        assert_eq!(Isa::from_name("avx2"), Some(Isa::Avx2));
        assert_eq!(Isa::from_name("sse9"), None);
    }
}
