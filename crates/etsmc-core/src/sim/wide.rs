//! Harness loops compiled for the CPU's widest vectors (README, Performance): a pass
//! written as plain loops over lanes runs inside [`wide`], which compiles it for AVX2
//! where the CPU has it and as written elsewhere.
//!
//! The bits do not depend on the choice: Rust never fuses a multiplication and an
//! addition by itself, so a loop compiled for AVX2 computes every value with the same
//! correctly rounded operations as the plain build, four lanes at a time instead of two.

/// `f()`, compiled for AVX2 where this CPU has it (`f` must be `#[inline(always)]` for
/// its body to be compiled so; what it calls without inlining keeps its own build).
#[inline(always)]
pub(crate) fn wide<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
    if let Some(avx2) = fearless_simd::Level::new().as_avx2() {
        use fearless_simd::Simd;
        return avx2.vectorize(f);
    }
    f()
}
