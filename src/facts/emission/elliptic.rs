//! Carlson's symmetric elliptic integrals R_F, R_D, R_G and the arithmetic-
//! geometric mean, in f64.
//!
//! The integrals use Carlson's duplication theorem followed by a Taylor
//! expansion about the mean (B. C. Carlson, "Numerical computation of real or
//! complex elliptic integrals", Numer. Algorithms 10, 1995). The stopping rule
//! bounds the truncation error below f64's unit round-off, so results are good
//! to a few ulps. f64 because they feed areas compared against 1e-12
//! references; callers pre-scale the arguments so they stay far inside f64's
//! range.

/// Unit round-off of f64, the target truncation error of the expansions.
const ROUND_OFF: f64 = f64::EPSILON / 2.0;

/// Carlson's R_F(x, y, z) = ½∫₀^∞ dt / √((t+x)(t+y)(t+z)).
///
/// Needs x, y, z >= 0; NaN otherwise, +inf when two arguments are zero (the
/// integral diverges there).
pub fn carlson_rf(x: f64, y: f64, z: f64) -> f64 {
    if !(x >= 0.0 && y >= 0.0 && z >= 0.0) {
        return f64::NAN;
    }
    if [x, y, z].iter().any(|v| v.is_infinite()) {
        // An infinite argument makes the integrand vanish.
        return 0.0;
    }
    if zero_count(x, y, z) >= 2 {
        return f64::INFINITY;
    }
    let mean0 = (x + y + z) / 3.0;
    let spread0 = (mean0 - x)
        .abs()
        .max((mean0 - y).abs())
        .max((mean0 - z).abs());
    let mut threshold = (3.0 * ROUND_OFF).powf(-1.0 / 6.0) * spread0;
    let (mut xn, mut yn, mut zn, mut mean) = (x, y, z, mean0);
    let mut quarter_power = 1.0;
    while threshold >= mean {
        let lambda = duplication_lambda(xn, yn, zn);
        xn = (xn + lambda) / 4.0;
        yn = (yn + lambda) / 4.0;
        zn = (zn + lambda) / 4.0;
        mean = (mean + lambda) / 4.0;
        threshold /= 4.0;
        quarter_power /= 4.0;
    }
    let dx = (mean0 - x) * quarter_power / mean;
    let dy = (mean0 - y) * quarter_power / mean;
    let dz = -(dx + dy);
    let e2 = dx * dy - dz * dz;
    let e3 = dx * dy * dz;
    (1.0 - e2 / 10.0 + e3 / 14.0 + e2 * e2 / 24.0 - 3.0 * e2 * e3 / 44.0) / mean.sqrt()
}

/// Carlson's R_D(x, y, z) = (3/2)∫₀^∞ dt / ((t+z)√((t+x)(t+y)(t+z))).
///
/// Needs x, y >= 0 (not both zero) and z > 0; NaN otherwise, +inf when the
/// integral diverges.
pub fn carlson_rd(x: f64, y: f64, z: f64) -> f64 {
    if !(x >= 0.0 && y >= 0.0 && z >= 0.0) {
        return f64::NAN;
    }
    if z == 0.0 || (x == 0.0 && y == 0.0) {
        return f64::INFINITY;
    }
    if [x, y, z].iter().any(|v| v.is_infinite()) {
        return 0.0;
    }
    let mean0 = (x + y + 3.0 * z) / 5.0;
    let spread0 = (mean0 - x)
        .abs()
        .max((mean0 - y).abs())
        .max((mean0 - z).abs());
    let mut threshold = (ROUND_OFF / 4.0).powf(-1.0 / 6.0) * spread0;
    let (mut xn, mut yn, mut zn, mut mean) = (x, y, z, mean0);
    let mut quarter_power = 1.0;
    let mut tail_sum = 0.0;
    while threshold >= mean {
        let lambda = duplication_lambda(xn, yn, zn);
        tail_sum += quarter_power / (zn.sqrt() * (zn + lambda));
        xn = (xn + lambda) / 4.0;
        yn = (yn + lambda) / 4.0;
        zn = (zn + lambda) / 4.0;
        mean = (mean + lambda) / 4.0;
        threshold /= 4.0;
        quarter_power /= 4.0;
    }
    let dx = (mean0 - x) * quarter_power / mean;
    let dy = (mean0 - y) * quarter_power / mean;
    let dz = -(dx + dy) / 3.0;
    let xy = dx * dy;
    let z2 = dz * dz;
    let e2 = xy - 6.0 * z2;
    let e3 = (3.0 * xy - 8.0 * z2) * dz;
    let e4 = 3.0 * (xy - z2) * z2;
    let e5 = xy * z2 * dz;
    let series = 1.0 - 3.0 * e2 / 14.0 + e3 / 6.0 + 9.0 * e2 * e2 / 88.0
        - 3.0 * e4 / 22.0
        - 9.0 * e2 * e3 / 52.0
        + 3.0 * e5 / 26.0;
    quarter_power * series / (mean * mean.sqrt()) + 3.0 * tail_sum
}

/// Carlson's R_G(x, y, z) = (1/4π)∫∫ √(x sin²θcos²φ + y sin²θsin²φ + z cos²θ) dΩ.
///
/// Uses 2R_G = z R_F − (x−z)(y−z)R_D/3 + √(xy/z) with z the middle argument,
/// which makes every term non-negative (no cancellation). Needs x, y, z >= 0.
pub fn carlson_rg(x: f64, y: f64, z: f64) -> f64 {
    if !(x >= 0.0 && y >= 0.0 && z >= 0.0) {
        return f64::NAN;
    }
    let mut sorted = [x, y, z];
    sorted.sort_by(f64::total_cmp);
    let [low, middle, high] = sorted;
    if middle == 0.0 {
        // R_G(0, 0, w) = √w / 2 (R_F and R_D both diverge there).
        return high.sqrt() / 2.0;
    }
    if high.is_infinite() {
        return f64::INFINITY;
    }
    let rf_term = middle * carlson_rf(low, high, middle);
    let rd_term = (middle - low) * (high - middle) * carlson_rd(low, high, middle) / 3.0;
    let root_term = (low * high / middle).sqrt();
    (rf_term + rd_term + root_term) / 2.0
}

/// The arithmetic-geometric mean of a, b >= 0, with the Gauss–Kummer sum
/// Σ 2^(n−1) c_n² that the ellipse perimeter needs (c_0² = a² − b²).
///
/// Returns (AGM, sum). Converges quadratically: at most ~6 steps in f64.
pub fn agm_with_sum(a: f64, b: f64) -> (f64, f64) {
    let (mut an, mut bn) = (a.max(b), a.min(b));
    // c_0² = (a−b)(a+b) avoids cancellation in a² − b².
    let mut sum = 0.5 * (an - bn) * (an + bn);
    let mut weight = 0.5;
    for _ in 0..64 {
        if an - bn <= an * f64::EPSILON {
            break;
        }
        let cn = (an - bn) / 2.0;
        let next_a = (an + bn) / 2.0;
        bn = (an * bn).sqrt();
        an = next_a;
        weight *= 2.0;
        sum += weight * cn * cn;
    }
    (an, sum)
}

fn duplication_lambda(x: f64, y: f64, z: f64) -> f64 {
    let (sx, sy, sz) = (x.sqrt(), y.sqrt(), z.sqrt());
    sx * sy + sx * sz + sy * sz
}

fn zero_count(x: f64, y: f64, z: f64) -> usize {
    [x, y, z].iter().filter(|v| **v == 0.0).count()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn assert_close(actual: f64, expected: f64, relative: f64) {
        let error = ((actual - expected) / expected).abs();
        assert!(error <= relative, "{actual} vs {expected}: rel {error:e}");
    }

    #[test]
    fn closed_forms() {
        // R_F(0,1,1) = π/2, R_F(x,x,x) = 1/√x, R_D(x,x,x) = x^(-3/2).
        assert_close(carlson_rf(0.0, 1.0, 1.0), PI / 2.0, 4e-16);
        assert_close(carlson_rf(4.0, 4.0, 4.0), 0.5, 4e-16);
        assert_close(carlson_rd(4.0, 4.0, 4.0), 0.125, 4e-16);
        // R_D(0, 2, 1) = 3·Γ(3/4)² / √(2π) is Carlson's own test value.
        assert_close(carlson_rd(0.0, 2.0, 1.0), 1.797_210_352_103_388_3, 4e-16);
        // R_G(0, 1, 1) = π/4 and R_G(x, x, x) = √x.
        assert_close(carlson_rg(0.0, 1.0, 1.0), PI / 4.0, 4e-16);
        assert_close(carlson_rg(9.0, 9.0, 9.0), 3.0, 4e-16);
        assert_close(carlson_rg(0.0, 0.0, 16.0), 2.0, 0.0);
    }

    #[test]
    fn invalid_and_divergent_arguments_do_not_panic() {
        assert!(carlson_rf(-1.0, 1.0, 1.0).is_nan());
        assert!(carlson_rf(f64::NAN, 1.0, 1.0).is_nan());
        assert_eq!(carlson_rf(0.0, 0.0, 1.0), f64::INFINITY);
        assert_eq!(carlson_rd(1.0, 1.0, 0.0), f64::INFINITY);
        assert!(carlson_rg(1.0, f64::NAN, 1.0).is_nan());
        assert_eq!(carlson_rf(1.0, 1.0, f64::INFINITY), 0.0);
    }

    #[test]
    fn agm_of_equal_numbers_is_itself() {
        assert_eq!(agm_with_sum(3.0, 3.0), (3.0, 0.0));
        // AGM(1, √2) = 1.198140234735592207… (Gauss's constant relation).
        let (mean, _) = agm_with_sum(1.0, 2f64.sqrt());
        assert_close(mean, 1.198_140_234_735_592_2, 4e-16);
    }
}
