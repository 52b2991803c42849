//! `a·b + c` as one fused multiply–add where the target has the instruction.

/// `a * b + c`, rounded once when the target has FMA (the host build of
/// `.cargo/config.toml` on any recent x86-64), else rounded twice: without the
/// instruction `f64::mul_add` is a slow library call. The two kinds of build therefore
/// differ in the last bits; each is deterministic.
#[inline(always)]
pub(crate) fn mul_add(a: f64, b: f64, c: f64) -> f64 {
    if cfg!(target_feature = "fma") { a.mul_add(b, c) } else { a * b + c }
}
