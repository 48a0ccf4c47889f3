//! The one place float functions are called.
//!
//! Method-call math (`x.sqrt()`) in a `no_std` crate resolves to different implementations
//! depending on what else is linked (std inside unit tests, micromath's approximations when
//! `F32Ext` is in scope, libm otherwise). Every float function of the kernel is called here,
//! as a function, backed by `libm` (correctly rounded `sqrt`, the same bits on every target).
//! `kernel/clippy.toml` forbids the methods elsewhere.

#[cfg(all(feature = "f64", feature = "approx-math"))]
compile_error!("the `approx-math` feature approximates f32 math; it does not combine with `f64`");

/// The name of this build's arithmetic: `f32`, `f64` or `f32-approx`.
pub const PRECISION: &str = if cfg!(feature = "f64") {
    "f64"
} else if cfg!(feature = "approx-math") {
    "f32-approx"
} else {
    "f32"
};

/// The kernel's floating-point type: `f32` by default, `f64` with the `f64` feature.
#[cfg(not(feature = "f64"))]
pub type Real = f32;
/// The kernel's floating-point type: `f32` by default, `f64` with the `f64` feature.
#[cfg(feature = "f64")]
pub type Real = f64;

/// The kernel's internal 3-vector (glam; never part of the public API).
#[cfg(not(feature = "f64"))]
pub(crate) type Vec3 = glam::Vec3A;
/// The kernel's internal 3-vector (glam; never part of the public API).
#[cfg(feature = "f64")]
pub(crate) type Vec3 = glam::DVec3;

/// π in the kernel's precision.
#[cfg(not(feature = "f64"))]
pub const PI: Real = core::f32::consts::PI;
/// π in the kernel's precision.
#[cfg(feature = "f64")]
pub const PI: Real = core::f64::consts::PI;

/// Square root (IEEE correctly rounded).
#[inline(always)]
#[cfg(not(any(feature = "f64", feature = "approx-math")))]
pub fn sqrt(x: Real) -> Real {
    libm::sqrtf(x)
}
/// Square root: micromath's approximation (the `approx-math` build, for the speed
/// against accuracy study; see [`sqrt_approx`]).
#[inline(always)]
#[cfg(all(not(feature = "f64"), feature = "approx-math"))]
pub fn sqrt(x: Real) -> Real {
    sqrt_approx(x)
}
/// Square root (IEEE correctly rounded).
#[inline(always)]
#[cfg(feature = "f64")]
pub fn sqrt(x: Real) -> Real {
    libm::sqrt(x)
}

/// Largest integer not above `x`.
#[inline(always)]
#[cfg(not(feature = "f64"))]
pub fn floor(x: Real) -> Real {
    libm::floorf(x)
}
/// Largest integer not above `x`.
#[inline(always)]
#[cfg(feature = "f64")]
pub fn floor(x: Real) -> Real {
    libm::floor(x)
}

/// Natural exponential.
#[inline]
#[cfg(not(feature = "f64"))]
pub fn exp(x: Real) -> Real {
    libm::expf(x)
}
/// Natural exponential.
#[inline]
#[cfg(feature = "f64")]
pub fn exp(x: Real) -> Real {
    libm::exp(x)
}

/// Sine.
#[inline]
#[cfg(not(feature = "f64"))]
pub fn sin(x: Real) -> Real {
    libm::sinf(x)
}
/// Sine.
#[inline]
#[cfg(feature = "f64")]
pub fn sin(x: Real) -> Real {
    libm::sin(x)
}

/// Cosine.
#[inline]
#[cfg(not(feature = "f64"))]
pub fn cos(x: Real) -> Real {
    libm::cosf(x)
}
/// Cosine.
#[inline]
#[cfg(feature = "f64")]
pub fn cos(x: Real) -> Real {
    libm::cos(x)
}

/// Natural logarithm.
#[inline]
#[cfg(not(feature = "f64"))]
pub fn ln(x: Real) -> Real {
    libm::logf(x)
}
/// Natural logarithm.
#[inline]
#[cfg(feature = "f64")]
pub fn ln(x: Real) -> Real {
    libm::log(x)
}

/// Absolute value (exact; no libm call needed, spelled here for uniformity).
#[inline(always)]
pub fn abs(x: Real) -> Real {
    if x < 0.0 {
        -x
    } else {
        x
    }
}

/// Euclidean length of a vector.
#[inline(always)]
pub(crate) fn length(v: Vec3) -> Real {
    sqrt(v.length_squared())
}

/// Square root in `f64`, for the few double-precision reductions (critical step).
#[inline]
pub fn sqrt64(x: f64) -> f64 {
    libm::sqrt(x)
}

/// Approximate square root (micromath; up to about 6 % error, measured in the tests), for charted speed/accuracy trades
/// only; never used by a default code path.
#[inline]
pub fn sqrt_approx(x: f32) -> f32 {
    micromath::F32::sqrt(micromath::F32(x)).0
}

/// Vector from a plain array.
#[inline(always)]
pub(crate) fn vec3(a: [Real; 3]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

/// Plain array from a vector.
#[inline(always)]
pub(crate) fn array(v: Vec3) -> [Real; 3] {
    [v.x, v.y, v.z]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[cfg(not(feature = "approx-math"))]
    fn sqrt_is_exact() {
        assert_eq!(sqrt(4.0), 2.0);
        assert!(abs(sqrt(2.0) - core::f64::consts::SQRT_2 as Real) <= Real::EPSILON);
    }

    #[test]
    fn approx_sqrt_is_approximate_but_close() {
        let mut worst: f32 = 0.0;
        for k in 1..1000 {
            let x = k as f32 * 0.37;
            let exact = libm::sqrtf(x);
            worst = worst.max(((sqrt_approx(x) - exact) / exact).abs());
        }
        assert!(worst > 1e-4 && worst < 0.07, "micromath sqrt error {worst}");
    }
}
