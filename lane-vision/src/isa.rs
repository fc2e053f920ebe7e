//! Which compiled copy of the pixel loops runs: the portable x86-64 (or other) baseline, or,
//! on an x86-64 CPU that has them, the same code compiled for the x86-64-v3 instruction set
//! (AVX2, FMA, BMI1/2: Intel since 2013, AMD since 2015). The choice is made once per CPU at
//! run time, so one binary runs on the vehicle's computer whatever its CPU, and uses the wider
//! instructions where they are.
//!
//! The loops are the same Rust, compiled twice: integer arithmetic, and floating point that
//! Rust never contracts into fused multiply-adds, so both copies give the same bytes (the
//! warp's, the channels', CLAHE's and the exposure histogram's tests run each on every copy
//! this CPU has). On the park camera's 320x240 frame the v3 copies took CLAHE from 252 to
//! 172 us and the whole frame from 446 to 361 us at their minimum (`stage_times 3000`, AMD
//! EPYC; docs/lane-vision.md has the rest).
//!
//! Hand-written rather than the `multiversion` crate: that crate picks the copy itself, and
//! the tests here run every copy by name to check that they agree.

/// The instruction set a pixel loop is run with: the baseline, or x86-64-v3 where this CPU
/// has it. Only [`Isa::best`] and [`Isa::all`] make one above the baseline, after asking the
/// CPU, which is what makes the copies `multiversion!` runs sound.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Isa {
    v3: bool,
}

impl Isa {
    /// The baseline the crate is compiled for (x86-64's SSE2 by default).
    pub const BASELINE: Isa = Isa { v3: false };

    /// The widest instruction set this CPU runs (checked once; `std` caches the answer).
    #[must_use]
    pub fn best() -> Isa {
        Isa { v3: has_v3() }
    }

    /// Every instruction set this CPU runs, the baseline first (for tests that compare
    /// them).
    pub fn all() -> impl Iterator<Item = Isa> {
        [Isa::BASELINE]
            .into_iter()
            .chain(has_v3().then_some(Isa { v3: true }))
    }

    /// Whether this is the x86-64-v3 copy (true only where this CPU has it).
    #[must_use]
    pub fn is_v3(self) -> bool {
        self.v3
    }
}

/// Whether the CPU has every feature the x86-64-v3 copies are compiled with
/// (`multiversion!`'s `target_feature`).
fn has_v3() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("avx")
            && std::arch::is_x86_feature_detected!("fma")
            && std::arch::is_x86_feature_detected!("bmi1")
            && std::arch::is_x86_feature_detected!("bmi2")
            && std::arch::is_x86_feature_detected!("lzcnt")
            && std::arch::is_x86_feature_detected!("movbe")
            && std::arch::is_x86_feature_detected!("f16c")
            && std::arch::is_x86_feature_detected!("popcnt")
            && std::arch::is_x86_feature_detected!("sse4.2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Defines `fn name(isa: Isa, args...)` that runs the `#[inline(always)]` function `inner`
/// with `isa`'s instructions: `inner`'s body is inlined into a copy compiled with the
/// features and into the baseline one.
///
/// ```ignore
/// multiversion! {
///     /// Doc.
///     fn blend(isa, this: &Clahe, out: &mut [u8]) => blend_body;
/// }
/// ```
///
/// Not a closure handed to one function with the features: such a closure was not always
/// inlined into it (the blend's ran its baseline copy), where an `#[inline(always)]` function
/// always is.
macro_rules! multiversion {
    ($(#[$attr:meta])* $vis:vis fn $name:ident($isa:ident $(, $arg:ident: $ty:ty)* $(,)?)
        $(-> $ret:ty)? => $inner:path;) => {
        $(#[$attr])*
        $vis fn $name($isa: $crate::isa::Isa $(, $arg: $ty)*) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2,avx,fma,bmi1,bmi2,lzcnt,movbe,f16c,popcnt,sse4.2")]
            fn v3($($arg: $ty),*) $(-> $ret)? {
                $inner($($arg),*)
            }
            #[cfg(not(target_arch = "x86_64"))]
            let _ = $isa;
            #[cfg(target_arch = "x86_64")]
            if $isa.is_v3() {
                // SAFETY: an `Isa` is v3 only where the CPU reported every feature `v3`
                // enables (`Isa::best` and `Isa::all` ask it; the field is private).
                #[allow(unsafe_code)]
                return unsafe { v3($($arg),*) };
            }
            $inner($($arg),*)
        }
    };
}
pub(crate) use multiversion;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_baseline_comes_first_and_best_is_the_last_of_all() {
        let all: Vec<Isa> = Isa::all().collect();
        assert_eq!(all[0], Isa::BASELINE);
        assert_eq!(Isa::best(), *all.last().expect("the baseline at least"));
        multiversion! {
            /// The sum of `v`, on `isa`.
            fn sum(isa, v: &[u32]) -> u32 => sum_body;
        }
        #[inline(always)]
        fn sum_body(v: &[u32]) -> u32 {
            v.iter().sum()
        }
        // A CPU with the main features of v3 (this machine's) gets its copies, so that the
        // tests that run every copy run both.
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma")
            && std::arch::is_x86_feature_detected!("bmi2")
            && std::arch::is_x86_feature_detected!("movbe")
        {
            assert!(
                Isa::best().is_v3(),
                "x86-64-v3 reported, the baseline chosen"
            );
            assert_eq!(all.len(), 2);
        }
        let v: Vec<u32> = (0..1000).collect();
        for isa in all {
            assert_eq!(sum(isa, &v), 499_500);
        }
    }
}
