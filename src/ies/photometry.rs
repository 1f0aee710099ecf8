//! Photometric facts of a profile: peak, aim, beam angle and power.
//!
//! All three photometric types are handled in their native polar form: the polar angle
//! `t` runs from one pole of the file's coordinate system (0) to the other (180 degrees),
//! and the horizontal angle turns around that polar axis. For type C, `t` is the vertical
//! angle (pole = nadir); for types A and B, `t` is the vertical angle + 90 (type A: pole =
//! nadir; type B: pole = the horizontal axis the planes share). In every type the solid
//! angle element is `sin t dt dphi`, so the quadratures are shared.
//!
//! Between samples the intensity is the bilinear interpolant of the grid (linear in the
//! vertical and in the horizontal angle); outside the measured vertical range it is zero.
//! Everything is computed in f64 (see the module docs of [`crate::ies`]).

use std::f64::consts::{PI, TAU};

use super::{HorizontalSymmetry, IesProfile, PhotometricType};

/// The quadrature rule for the integral over the polar angle. The integral over the
/// horizontal angle is always the trapezoid rule, which is exact for the interpolant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PowerMethod {
    /// The `shaping:ies:normalize` doc's patch sum, as OpenUSD's hdEmbree computes it: each
    /// grid cell contributes its mean corner intensity times `sin(t_mid) dt dphi`.
    PatchMidpoint,
    /// Each cell's mean corner intensity times the cell's exact solid angle
    /// `(cos t0 - cos t1) dphi`: the trapezoid rule in `cos t`.
    TrapezoidCos,
    /// Simpson's rule on each cell of the interpolant.
    Simpson,
    /// Adaptive Simpson on each cell, to a relative tolerance near 1e-14: the refined
    /// quadrature that [`IesProfile::power_estimate`] checks the default against.
    AdaptiveSimpson,
    /// The closed-form integral of the interpolant on each cell (the default: exact for
    /// the interpolant at the cost of the patch sum; see `docs/ies.md`).
    Exact,
}

impl PowerMethod {
    /// Every method, cheapest first.
    pub const ALL: [PowerMethod; 5] = [
        PowerMethod::PatchMidpoint,
        PowerMethod::TrapezoidCos,
        PowerMethod::Simpson,
        PowerMethod::Exact,
        PowerMethod::AdaptiveSimpson,
    ];

    /// The method [`IesProfile::power_estimate`] reports.
    pub const DEFAULT: PowerMethod = PowerMethod::Exact;

    pub fn name(self) -> &'static str {
        match self {
            PowerMethod::PatchMidpoint => "patch midpoint",
            PowerMethod::TrapezoidCos => "trapezoid in cos",
            PowerMethod::Simpson => "Simpson",
            PowerMethod::AdaptiveSimpson => "adaptive Simpson",
            PowerMethod::Exact => "exact (closed form)",
        }
    }
}

/// The profile power with the default method, and how far it is from the refined quadrature.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PowerEstimate {
    /// The integral of intensity over solid angle, in lumens (candela times steradians).
    pub lumens: f64,
    pub method: PowerMethod,
    /// `|lumens - adaptive| / |adaptive|` (0 when both are 0).
    pub relative_error: f64,
}

/// The brightest grid sample (the first one in file order when several tie).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Peak {
    /// Absolute candela.
    pub candela: f64,
    /// The file's vertical and horizontal angle of the sample, in degrees.
    pub vertical_angle: f64,
    pub horizontal_angle: f64,
    /// The angle between the peak direction and nadir, in degrees: the type C vertical
    /// angle, the polar angle UsdLux's `shaping:ies:angleScale` rescales.
    pub angle_from_nadir: f64,
}

/// Which way a profile points, for choosing the sign of `shaping:ies:angleScale`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Aim {
    /// The peak is below the horizon and more than half the flux goes downward: use a
    /// positive angleScale.
    Down,
    /// The peak is above the horizon and more than half the flux goes upward: use a
    /// negative angleScale.
    Up,
    /// The peak lies on the horizon (within 1e-6 degrees): neither sign scales it cleanly.
    Sideways,
    /// The peak and the bulk of the flux are on opposite sides (or the flux splits evenly).
    Ambiguous,
    /// No positive peak or no positive flux: nothing to aim.
    Dark,
}

/// An [`Aim`] with the numbers it was decided from, so a rule can show them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AimFacts {
    pub aim: Aim,
    pub peak: Peak,
    /// The share of the flux going below the horizon (0 for a dark profile). Type B
    /// profiles cover only the lower hemisphere by definition, so theirs is 1.
    pub downward_fraction: f64,
}

/// Peak angles closer than this (degrees) to 90 count as on the horizon.
const HORIZON_TOLERANCE: f64 = 1e-6;

/// Tolerance when matching angles to poles, in degrees.
const POLE_TOLERANCE: f64 = 1e-9;

impl IesProfile {
    /// The native polar angle of each vertical angle, in degrees (see the module docs).
    fn polar_degrees(&self) -> Vec<f64> {
        let offset = match self.photometric_type() {
            PhotometricType::C => 0.0,
            PhotometricType::A | PhotometricType::B => 90.0,
        };
        self.vertical_angles().iter().map(|v| v + offset).collect()
    }

    fn polar_radians(&self) -> Vec<f64> {
        self.polar_degrees()
            .iter()
            .map(|t| t.to_radians())
            .collect()
    }

    /// The largest intensity magnitude: results are computed on values divided by it so
    /// that sums of candela near f64::MAX cannot overflow in between.
    fn magnitude(&self) -> f64 {
        (0..self.horizontal_angles().len())
            .flat_map(|h| self.candela_column(h))
            .fold(0.0_f64, |max, c| max.max(c.abs()))
    }

    /// The brightest sample.
    pub fn peak(&self) -> Peak {
        let vertical = self.vertical_angles();
        let horizontal = self.horizontal_angles();
        let mut best = (0, 0, f64::NEG_INFINITY);
        for h in 0..horizontal.len() {
            for (v, &c) in self.candela_column(h).iter().enumerate() {
                if c > best.2 {
                    best = (h, v, c);
                }
            }
        }
        let (h, v, candela) = best;
        let vertical_angle = vertical.get(v).copied().unwrap_or(0.0);
        let horizontal_angle = horizontal.get(h).copied().unwrap_or(0.0);
        let angle_from_nadir = match self.photometric_type() {
            PhotometricType::C => vertical_angle,
            PhotometricType::A => vertical_angle + 90.0,
            // Type B: the direction is (sin V, cos V sin H, -cos V cos H) with z up.
            PhotometricType::B => {
                let down = vertical_angle.to_radians().cos() * horizontal_angle.to_radians().cos();
                down.clamp(-1.0, 1.0).acos().to_degrees()
            }
        };
        Peak {
            candela,
            vertical_angle,
            horizontal_angle,
            angle_from_nadir,
        }
    }

    /// Which way the profile points, from the peak direction and the downward share of
    /// the flux (see [`Aim`]).
    pub fn aim(&self) -> AimFacts {
        let peak = self.peak();
        let (below, above) = self.flux_below_and_above_horizon();
        let total = below + above;
        if peak.candela <= 0.0 || total <= 0.0 {
            return AimFacts {
                aim: Aim::Dark,
                peak,
                downward_fraction: 0.0,
            };
        }
        let downward_fraction = below / total;
        let aim = if (peak.angle_from_nadir - 90.0).abs() <= HORIZON_TOLERANCE {
            Aim::Sideways
        } else if peak.angle_from_nadir < 90.0 && downward_fraction > 0.5 {
            Aim::Down
        } else if peak.angle_from_nadir > 90.0 && downward_fraction < 0.5 {
            Aim::Up
        } else {
            Aim::Ambiguous
        };
        AimFacts {
            aim,
            peak,
            downward_fraction,
        }
    }

    /// Flux (in units of the peak magnitude; only the ratio matters) below and above the
    /// horizon.
    fn flux_below_and_above_horizon(&self) -> (f64, f64) {
        let magnitude = self.magnitude();
        if magnitude == 0.0 {
            return (0.0, 0.0);
        }
        let polar = self.polar_radians();
        match self.photometric_type() {
            // Every type B direction with |H|, |V| <= 90 has z <= 0.
            PhotometricType::B => {
                let integrals = self.column_integrals(&polar, magnitude, PowerMethod::Exact);
                (self.azimuthal_integral(&integrals), 0.0)
            }
            PhotometricType::A if self.vertical_is_mirrored() => {
                let integrals = self.column_integrals(&polar, magnitude, PowerMethod::Exact);
                let half = self.azimuthal_integral(&integrals);
                (half, half)
            }
            PhotometricType::A | PhotometricType::C => {
                let (below, above): (Vec<f64>, Vec<f64>) = (0..self.horizontal_angles().len())
                    .map(|h| split_at_horizon(&polar, self.candela_column(h), magnitude))
                    .unzip();
                (
                    self.azimuthal_integral(&below),
                    self.azimuthal_integral(&above),
                )
            }
        }
    }

    /// Combines per-horizontal-angle polar integrals into the integral over the full
    /// circle of azimuths, extending by the file's symmetry.
    fn azimuthal_integral(&self, column_integrals: &[f64]) -> f64 {
        let horizontal = self.horizontal_angles();
        if horizontal.len() == 1 {
            return TAU * column_integrals.first().copied().unwrap_or(0.0);
        }
        let covered: f64 = horizontal
            .windows(2)
            .zip(column_integrals.windows(2))
            .map(|(angles, integrals)| {
                (angles[1] - angles[0]).to_radians() * 0.5 * (integrals[0] + integrals[1])
            })
            .sum();
        let symmetry = match self.horizontal_symmetry() {
            HorizontalSymmetry::Quadrant => 4.0,
            HorizontalSymmetry::Bilateral
            | HorizontalSymmetry::Bilateral90To270
            | HorizontalSymmetry::Lateral => 2.0,
            HorizontalSymmetry::Rotational
            | HorizontalSymmetry::None
            | HorizontalSymmetry::Hemisphere => 1.0,
        };
        let vertical_mirror = if self.vertical_is_mirrored() {
            2.0
        } else {
            1.0
        };
        covered * symmetry * vertical_mirror
    }

    /// The integral of intensity over solid angle, in lumens, with the given polar rule.
    /// Infinite only when the true value exceeds f64::MAX.
    pub fn power(&self, method: PowerMethod) -> f64 {
        let magnitude = self.magnitude();
        if magnitude == 0.0 {
            return 0.0;
        }
        let integrals = self.column_integrals(&self.polar_radians(), magnitude, method);
        self.azimuthal_integral(&integrals) * magnitude
    }

    /// The polar integral of each horizontal angle's column (values divided by
    /// `magnitude`), with the rule's weights computed once for all columns.
    fn column_integrals(&self, polar: &[f64], magnitude: f64, method: PowerMethod) -> Vec<f64> {
        let columns = (0..self.horizontal_angles().len()).map(|h| self.candela_column(h));
        match polar_weights(polar, method) {
            Some(weights) => columns
                .map(|column| {
                    weights
                        .iter()
                        .zip(column)
                        .map(|(w, c)| w * (c / magnitude))
                        .sum()
                })
                .collect(),
            None => columns
                .map(|column| {
                    let cells = polar.windows(2).zip(column.windows(2));
                    cells
                        .map(|(t, c)| adaptive_cell(t[0], t[1], c[0] / magnitude, c[1] / magnitude))
                        .sum()
                })
                .collect(),
        }
    }

    /// The power with [`PowerMethod::DEFAULT`], checked against the adaptive quadrature.
    pub fn power_estimate(&self) -> PowerEstimate {
        let lumens = self.power(PowerMethod::DEFAULT);
        let refined = self.power(PowerMethod::AdaptiveSimpson);
        let scale = refined.abs().max(lumens.abs());
        let relative_error = if lumens == refined || scale == 0.0 {
            0.0
        } else {
            (lumens - refined).abs() / scale
        };
        PowerEstimate {
            lumens,
            method: PowerMethod::DEFAULT,
            relative_error,
        }
    }

    /// The full angle, in degrees, between the two directions where the intensity falls to
    /// half the peak, on the great circle through the polar axis and the peak: walking from
    /// the peak both ways with linear interpolation between samples, and treating the edge
    /// of the measured range as a drop to zero. `None` when the intensity never falls to
    /// half (an isotropic profile) or the profile is dark.
    pub fn beam_angle(&self) -> Option<f64> {
        let peak = self.peak();
        // Candela values are finite (validated), so `<=` also covers "not positive".
        if peak.candela <= 0.0 {
            return None;
        }
        let ring = self.ring_through_peak(&peak)?;
        let half = 0.5 * peak.candela;
        let forward = walk_to_half(&ring.points, ring.peak_index, half, true)?;
        let backward = walk_to_half(&ring.points, ring.peak_index, half, false)?;
        Some(forward + backward)
    }

    /// The polar angles of the vertical samples over the whole polar range, with the
    /// vertical index each comes from (types A/B with 0..90 are mirrored to -90..90).
    fn expanded_polar(&self) -> Vec<(f64, usize)> {
        let polar = self.polar_degrees();
        if !self.vertical_is_mirrored() {
            return polar.into_iter().zip(0..).collect();
        }
        let mirrored = polar
            .iter()
            .enumerate()
            .skip(1)
            .rev()
            .map(|(k, t)| (180.0 - t, k));
        mirrored.chain(polar.iter().copied().zip(0..)).collect()
    }

    /// The intensities of the half-plane at `azimuth` (degrees), one per vertical angle,
    /// interpolated between horizontal angles; `None` where the file has no data.
    fn half_plane(&self, azimuth: f64) -> Option<Vec<f64>> {
        let horizontal = self.horizontal_angles();
        let around = azimuth.rem_euclid(360.0);
        let folded = match self.horizontal_symmetry() {
            HorizontalSymmetry::Rotational => return Some(self.candela_column(0).to_vec()),
            HorizontalSymmetry::Quadrant => {
                let half = if around > 180.0 {
                    360.0 - around
                } else {
                    around
                };
                if half > 90.0 { 180.0 - half } else { half }
            }
            HorizontalSymmetry::Bilateral => {
                if around > 180.0 {
                    360.0 - around
                } else {
                    around
                }
            }
            HorizontalSymmetry::Bilateral90To270 => {
                if around < 90.0 {
                    180.0 - around
                } else if around > 270.0 {
                    540.0 - around
                } else {
                    around
                }
            }
            HorizontalSymmetry::None => around,
            HorizontalSymmetry::Lateral | HorizontalSymmetry::Hemisphere => {
                let signed = (azimuth + 180.0).rem_euclid(360.0) - 180.0;
                if signed.abs() > 90.0 + POLE_TOLERANCE {
                    return None;
                }
                if self.horizontal_symmetry() == HorizontalSymmetry::Lateral {
                    signed.abs()
                } else {
                    signed
                }
            }
        };
        let (&first, &last) = (horizontal.first()?, horizontal.last()?);
        let folded = folded.clamp(first, last);
        let upper = horizontal
            .partition_point(|&a| a < folded)
            .clamp(1, horizontal.len() - 1);
        let (a0, a1) = (horizontal[upper - 1], horizontal[upper]);
        let weight = ((folded - a0) / (a1 - a0)).clamp(0.0, 1.0);
        let (c0, c1) = (self.candela_column(upper - 1), self.candela_column(upper));
        Some(
            c0.iter()
                .zip(c1)
                .map(|(x, y)| x + weight * (y - x))
                .collect(),
        )
    }

    /// The samples on the great circle through the polar axis and the peak, in order of
    /// arc position: the peak's half-plane, then the opposite one.
    fn ring_through_peak(&self, peak: &Peak) -> Option<Ring> {
        let horizontal = self.horizontal_angles();
        let peak_column = horizontal
            .iter()
            .position(|&h| h == peak.horizontal_angle)?;
        let peak_vertical = self
            .vertical_angles()
            .iter()
            .position(|&v| v == peak.vertical_angle)?;
        let plane = self.candela_column(peak_column);
        let opposite = self.half_plane(peak.horizontal_angle + 180.0);
        let polar = self.expanded_polar();
        let (&(t_min, _), &(t_max, _)) = (polar.first()?, polar.last()?);
        let reaches_nadir = t_min <= POLE_TOLERANCE;
        let reaches_zenith = t_max >= 180.0 - POLE_TOLERANCE;

        let mut points: Vec<RingPoint> = polar
            .iter()
            .map(|&(t, k)| RingPoint {
                arc: t,
                value: plane.get(k).copied().unwrap_or(0.0),
                dark_after: false,
            })
            .collect();
        // The mirrored half comes first in `expanded_polar`, the file's own samples after.
        let peak_index = polar.iter().rposition(|&(_, k)| k == peak_vertical)?;
        if let Some(last) = points.last_mut() {
            last.dark_after = !reaches_zenith || opposite.is_none();
        }
        if let Some(opposite) = opposite {
            // A pole both half-planes reach is one point, already on the ring.
            let shared_pole = |t: f64| {
                (reaches_zenith && t >= 180.0 - POLE_TOLERANCE)
                    || (reaches_nadir && t <= POLE_TOLERANCE)
            };
            let interior = polar.iter().rev().filter(|&&(t, _)| !shared_pole(t));
            points.extend(interior.map(|&(t, k)| RingPoint {
                arc: 360.0 - t,
                value: opposite.get(k).copied().unwrap_or(0.0),
                dark_after: false,
            }));
            if let Some(last) = points.last_mut() {
                last.dark_after = !reaches_nadir;
            }
        }
        Some(Ring { points, peak_index })
    }
}

struct RingPoint {
    /// Arc position in degrees, 0 at the pole, increasing through the peak's half-plane.
    arc: f64,
    value: f64,
    /// No data between this point and the next: the intensity drops to zero.
    dark_after: bool,
}

struct Ring {
    points: Vec<RingPoint>,
    peak_index: usize,
}

/// The arc distance from `start` to where the intensity first falls to `half`, walking
/// forward or backward around the ring; `None` if it never does.
fn walk_to_half(points: &[RingPoint], start: usize, half: f64, forward: bool) -> Option<f64> {
    let count = points.len();
    let mut index = start;
    let mut distance = 0.0;
    for _ in 0..count {
        let next = if forward {
            (index + 1) % count
        } else {
            (index + count - 1) % count
        };
        let gap_is_dark = if forward {
            points[index].dark_after
        } else {
            points[next].dark_after
        };
        if gap_is_dark {
            return Some(distance);
        }
        let (here, there) = (&points[index], &points[next]);
        let step = if forward {
            there.arc - here.arc
        } else {
            here.arc - there.arc
        }
        .rem_euclid(360.0);
        if there.value <= half {
            // The fraction first: `step * (here - half)` overflows for candela near f64::MAX.
            let fraction = (here.value - half) / (here.value - there.value);
            return Some(distance + step * fraction);
        }
        distance += step;
        index = next;
    }
    None
}

/// `(sin x - x cos x) / x`, accurate near 0 where the difference cancels.
fn sin_minus_x_cos_over_x(x: f64) -> f64 {
    if x.abs() >= 0.5 {
        return (x.sin() - x * x.cos()) / x;
    }
    // Taylor series: sum over n >= 1 of (-1)^(n+1) 2n x^(2n) / (2n+1)!; 8 terms leave a
    // truncation below 1e-20 relative for |x| < 0.5.
    let square = x * x;
    let (mut sum, mut power, mut factorial, mut sign) = (0.0, square, 6.0, 1.0);
    for n in 1..=8 {
        let n = f64::from(n);
        sum += sign * 2.0 * n * power / factorial;
        power *= square;
        factorial *= (2.0 * n + 2.0) * (2.0 * n + 3.0);
        sign = -sign;
    }
    sum
}

/// Weights `(w0, w1)` with `w0 f(a) + w1 f(b)` = the integral over `[a, b]` (radians) of
/// `f sin t` for `f` linear between `f(a)` and `f(b)`.
fn exact_cell_weights(a: f64, b: f64) -> (f64, f64) {
    let (middle, half_width) = (0.5 * (a + b), 0.5 * (b - a));
    let even = middle.sin() * half_width.sin();
    let odd = middle.cos() * sin_minus_x_cos_over_x(half_width);
    (even - odd, even + odd)
}

/// Per-sample weights of a polar rule over the grid, or `None` for a rule that is not a
/// fixed linear combination of the samples (adaptive).
fn polar_weights(polar: &[f64], method: PowerMethod) -> Option<Vec<f64>> {
    let mut weights = vec![0.0; polar.len()];
    for (k, cell) in polar.windows(2).enumerate() {
        let (a, b) = (cell[0], cell[1]);
        let middle = 0.5 * (a + b);
        let (w0, w1) = match method {
            PowerMethod::PatchMidpoint => {
                let w = 0.5 * (b - a) * middle.sin();
                (w, w)
            }
            PowerMethod::TrapezoidCos => {
                // (cos a - cos b) / 2, written without the cancellation.
                let w = middle.sin() * (0.5 * (b - a)).sin();
                (w, w)
            }
            PowerMethod::Simpson => {
                let sixth = (b - a) / 6.0;
                let middle_sine = 2.0 * middle.sin();
                (
                    sixth * (a.sin() + middle_sine),
                    sixth * (middle_sine + b.sin()),
                )
            }
            PowerMethod::Exact => exact_cell_weights(a, b),
            PowerMethod::AdaptiveSimpson => return None,
        };
        weights[k] += w0;
        weights[k + 1] += w1;
    }
    Some(weights)
}

/// The polar integral of one column split at the horizon (t = 90 degrees), exact for the
/// interpolant: (below, above).
fn split_at_horizon(polar: &[f64], column: &[f64], magnitude: f64) -> (f64, f64) {
    let horizon = PI / 2.0;
    let (mut below, mut above) = (0.0, 0.0);
    for (t, c) in polar.windows(2).zip(column.windows(2)) {
        let (a, b, fa, fb) = (t[0], t[1], c[0] / magnitude, c[1] / magnitude);
        let cell = |a: f64, b: f64, fa: f64, fb: f64| {
            let (w0, w1) = exact_cell_weights(a, b);
            w0 * fa + w1 * fb
        };
        if b <= horizon {
            below += cell(a, b, fa, fb);
        } else if a >= horizon {
            above += cell(a, b, fa, fb);
        } else {
            let at_horizon = fa + (fb - fa) * (horizon - a) / (b - a);
            below += cell(a, horizon, fa, at_horizon);
            above += cell(horizon, b, at_horizon, fb);
        }
    }
    (below, above)
}

/// Adaptive Simpson on one cell of the interpolant times `sin t`.
fn adaptive_cell(a: f64, b: f64, fa: f64, fb: f64) -> f64 {
    let width = b - a;
    let integrand = |t: f64| (fa + (fb - fa) * ((t - a) / width)) * t.sin();
    let middle = 0.5 * (a + b);
    let (ya, ym, yb) = (integrand(a), integrand(middle), integrand(b));
    let whole = width / 6.0 * (ya + 4.0 * ym + yb);
    let tolerance = 1e-14 * fa.abs().max(fb.abs()) * width;
    adaptive_step(&integrand, a, b, [ya, ym, yb], whole, tolerance, 30)
}

fn adaptive_step(
    integrand: &dyn Fn(f64) -> f64,
    a: f64,
    b: f64,
    [ya, ym, yb]: [f64; 3],
    whole: f64,
    tolerance: f64,
    depth: u32,
) -> f64 {
    let middle = 0.5 * (a + b);
    let (left_middle, right_middle) = (0.5 * (a + middle), 0.5 * (middle + b));
    let (yl, yr) = (integrand(left_middle), integrand(right_middle));
    let left = (middle - a) / 6.0 * (ya + 4.0 * yl + ym);
    let right = (b - middle) / 6.0 * (ym + 4.0 * yr + yb);
    let refinement = left + right - whole;
    if depth == 0 || refinement.abs() <= 15.0 * tolerance {
        // Richardson extrapolation of the two Simpson estimates.
        return left + right + refinement / 15.0;
    }
    adaptive_step(
        integrand,
        a,
        middle,
        [ya, yl, ym],
        left,
        0.5 * tolerance,
        depth - 1,
    ) + adaptive_step(
        integrand,
        middle,
        b,
        [ym, yr, yb],
        right,
        0.5 * tolerance,
        depth - 1,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn series_matches_direct_formula_where_both_are_accurate() {
        for x in [0.3_f64, 0.45, 0.4999] {
            let direct = (x.sin() - x * x.cos()) / x;
            let series = sin_minus_x_cos_over_x(x);
            assert!(
                (direct - series).abs() <= 1e-15 * direct.abs() * 10.0,
                "{x}"
            );
        }
        // Near zero the leading term x^2/3 dominates.
        let x = 1e-5_f64;
        assert!((sin_minus_x_cos_over_x(x) / (x * x / 3.0) - 1.0).abs() < 1e-9);
        assert_eq!(sin_minus_x_cos_over_x(0.0), 0.0);
    }

    #[test]
    fn exact_weights_integrate_linear_times_sine() {
        // Integral of t sin t on [0, pi] is pi; of sin t is 2.
        let (w0, w1) = exact_cell_weights(0.0, PI);
        assert!((w0 * 0.0 + w1 * PI - PI).abs() < 1e-15);
        assert!((w0 + w1 - 2.0).abs() < 1e-15);
        // A tiny cell: the weights still sum to cos a - cos b.
        let (a, b) = (1.0, 1.0 + 1e-9);
        let (w0, w1) = exact_cell_weights(a, b);
        let expected = 2.0 * (0.5 * (a + b)).sin() * (0.5 * (b - a)).sin();
        assert!(((w0 + w1) / expected - 1.0).abs() < 1e-12);
        assert!(w0 > 0.0 && w1 > 0.0);
    }

    #[test]
    fn adaptive_cell_agrees_with_closed_form() {
        let (w0, w1) = exact_cell_weights(0.2, 1.3);
        let exact = w0 * 2.0 + w1 * 0.5;
        let adaptive = adaptive_cell(0.2, 1.3, 2.0, 0.5);
        assert!((adaptive / exact - 1.0).abs() < 1e-13, "{adaptive} {exact}");
        assert_eq!(adaptive_cell(0.0, 1.0, 0.0, 0.0), 0.0);
    }
}
