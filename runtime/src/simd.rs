//! The instruction set the lane code runs with (issue 12, item 2): the batch simulator's
//! lockstep trial ([`crate::batch`]) and a model's functions in [`Lanes`](crate::lanes::Lanes)
//! (through [`crate::erased`]), for the commands' model type
//! [`DynModel`](crate::erased::DynModel) ([`Model::WIDE_BATCH`](crate::model::Model::WIDE_BATCH)), are compiled three times, for the portable target (SSE2 on
//! x86-64), for AVX2 and for AVX-512 (F, DQ, VL), and the widest the processor has is chosen
//! at run time ([`Isa::detected`]).
//!
//! The three copies compute **the same bits**: a lane operation is the IEEE operation of each
//! lane whatever the vector width, and Rust never contracts `a * b + c` into a fused
//! multiply-add, so only the number of lanes per instruction (and the 32 vector registers of
//! AVX-512) differ. A test (`tests/it/batch.rs`) runs the batch under each instruction set the
//! machine has ([`limited`]) and compares every bit.

use std::cell::Cell;

/// An instruction set of the lane code, narrowest first.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Isa {
    /// The build's target (SSE2 on x86-64, every other architecture).
    Portable,
    /// AVX2 (four doubles per instruction).
    Avx2,
    /// AVX-512 F, DQ and VL (eight doubles per instruction, 32 vector registers).
    Avx512,
}

impl Isa {
    /// The widest instruction set of this processor that the lane code has a copy for.
    pub fn detected() -> Isa {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx512dq")
                && std::arch::is_x86_feature_detected!("avx512vl")
            {
                return Isa::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                return Isa::Avx2;
            }
        }
        Isa::Portable
    }

    /// Every instruction set this processor runs, narrowest first.
    pub fn available() -> Vec<Isa> {
        let top = Isa::detected();
        [Isa::Portable, Isa::Avx2, Isa::Avx512]
            .into_iter()
            .filter(|&i| i <= top)
            .collect()
    }
}

thread_local! {
    /// The widest instruction set this thread's lane code may use ([`limited`]).
    static LIMIT: Cell<Isa> = const { Cell::new(Isa::Avx512) };
}

/// The instruction set the lane code on this thread runs with: the processor's widest, at
/// most the thread's limit ([`limited`]).
#[inline]
pub fn current() -> Isa {
    LIMIT.with(Cell::get).min(detected_cached())
}

/// [`Isa::detected`], computed once.
#[inline]
fn detected_cached() -> Isa {
    static DETECTED: std::sync::OnceLock<Isa> = std::sync::OnceLock::new();
    *DETECTED.get_or_init(Isa::detected)
}

/// Runs `f` with this thread's lane code limited to `isa` (the benchmarks and tests compare
/// the copies with it); the previous limit is restored afterwards, also on a panic.
pub fn limited<T>(isa: Isa, f: impl FnOnce() -> T) -> T {
    struct Restore(Isa);
    impl Drop for Restore {
        fn drop(&mut self) {
            LIMIT.with(|l| l.set(self.0));
        }
    }
    let _restore = Restore(LIMIT.with(|l| l.replace(isa)));
    f()
}

/// Defines `$name` running the body `$body` (over the arguments) in the copy for the
/// instruction set [`current`] names: the body is written once and compiled three times, in
/// the portable copy (inlined into `$name`) and in two `#[target_feature]` copies that are
/// never inlined. The body's callees must be `#[inline(always)]` to be compiled into the wide
/// copies (a call to a function without it runs that function's portable code). The generic
/// parameters are given in brackets (`[M: Model, const L: usize]`), and `$name`'s own
/// attributes (its `#[inline]`) before it.
#[macro_export]
#[doc(hidden)]
macro_rules! simd_dispatch {
    (
        $(#[$meta:meta])*
        $vis:vis fn $name:ident [$($gen:tt)*] ($($arg:ident : $aty:ty),* $(,)?) $(-> $ret:ty)?
        $body:block
    ) => {
        $(#[$meta])*
        $vis fn $name<$($gen)*>($($arg: $aty),*) $(-> $ret)? {
            #[inline(always)]
            fn portable<$($gen)*>($($arg: $aty),*) $(-> $ret)? $body
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2")]
            #[inline(never)]
            fn avx2<$($gen)*>($($arg: $aty),*) $(-> $ret)? {
                portable($($arg),*)
            }
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx512f,avx512dq,avx512vl")]
            #[inline(never)]
            fn avx512<$($gen)*>($($arg: $aty),*) $(-> $ret)? {
                portable($($arg),*)
            }
            match $crate::simd::current() {
                #[cfg(target_arch = "x86_64")]
                // SAFETY: `current` names an instruction set the processor has.
                $crate::simd::Isa::Avx512 => unsafe { avx512($($arg),*) },
                #[cfg(target_arch = "x86_64")]
                // SAFETY: as above.
                $crate::simd::Isa::Avx2 => unsafe { avx2($($arg),*) },
                _ => portable($($arg),*),
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_nest_and_restore() {
        let top = current();
        limited(Isa::Portable, || {
            assert_eq!(current(), Isa::Portable);
            limited(Isa::Avx512, || assert_eq!(current(), Isa::detected()));
            assert_eq!(current(), Isa::Portable);
        });
        assert_eq!(current(), top);
        let r = std::panic::catch_unwind(|| limited(Isa::Portable, || panic!("inside")));
        assert!(r.is_err());
        assert_eq!(current(), top, "the limit is restored after a panic");
    }

    #[test]
    fn the_detected_set_is_available() {
        let all = Isa::available();
        assert_eq!(all[0], Isa::Portable);
        assert_eq!(*all.last().unwrap(), Isa::detected());
    }
}
