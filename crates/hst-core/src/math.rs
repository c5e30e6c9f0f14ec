//! Small float helpers on top of `libm` (no `std` float methods in `no_std`).

/// sgn of eq. 35: +1, 0 or −1.
#[inline]
pub fn sgn(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Saturation to [−1, 1], the boundary-layer replacement sat(s/Φ) of sgn.
#[inline]
pub fn sat_unit(x: f64) -> f64 {
    clamp(x, -1.0, 1.0)
}

/// `x` limited to `[lo, hi]`; NaN passes through (callers check finiteness).
#[inline]
pub fn clamp(x: f64, lo: f64, hi: f64) -> f64 {
    if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

/// |x|.
#[inline]
pub fn abs(x: f64) -> f64 {
    libm::fabs(x)
}
