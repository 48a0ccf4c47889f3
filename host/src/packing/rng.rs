//! The generator's random stream: `xoshiro256**` seeded by `SplitMix64`, normal deviates
//! by the polar Box–Muller method with a portable logarithm (the same bits everywhere).

/// `xoshiro256**` seeded through `SplitMix64`.
pub(super) struct Rng {
    pub(super) s: [u64; 4],
}

pub(super) fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl Rng {
    pub(super) fn new(seed: u64) -> Self {
        let mut sm = seed;
        Self {
            s: [
                splitmix64(&mut sm),
                splitmix64(&mut sm),
                splitmix64(&mut sm),
                splitmix64(&mut sm),
            ],
        }
    }

    pub(super) fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform in [0, 1), 53 random bits (the cast is exact).
    #[allow(clippy::cast_precision_loss)]
    pub(super) fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
    }

    /// Standard normal, Marsaglia's polar form of Box–Muller.
    pub(super) fn normal(&mut self) -> f64 {
        loop {
            let u = 2.0 * self.uniform() - 1.0;
            let v = 2.0 * self.uniform() - 1.0;
            let s = u * u + v * v;
            if s > 0.0 && s < 1.0 {
                return u * (-2.0 * ln(s) / s).sqrt();
            }
        }
    }
}

/// Natural logarithm of a finite x > 0 from IEEE-exact operations only, so it gives
/// the same bits on every platform (the platform `ln` may differ in the last ulp).
/// Accurate to a few ulps.
pub(super) fn ln(value: f64) -> f64 {
    let (mut value, mut exponent) = (value, 0_i32);
    if value < f64::MIN_POSITIVE {
        value *= 18_014_398_509_481_984.0; // 2^54: make subnormals normal
        exponent = -54;
    }
    let bits = value.to_bits();
    exponent += ((bits >> 52) & 0x7ff) as i32 - 1023;
    let mut mantissa = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
    if mantissa > std::f64::consts::SQRT_2 {
        mantissa *= 0.5;
        exponent += 1;
    }
    // ln m = 2·atanh(s), s = (m−1)/(m+1), |s| <= 0.1716: atanh(s)/s = Σ s^2k/(2k+1).
    let s = (mantissa - 1.0) / (mantissa + 1.0);
    let s2 = s * s;
    let mut series = 0.0;
    for k in (0..=12_u32).rev() {
        series = series * s2 + 1.0 / f64::from(2 * k + 1);
    }
    2.0 * s * series + f64::from(exponent) * std::f64::consts::LN_2
}
