//! Colour of a blackbody at a temperature, as a Rec.709 linear RGB multiplier.
//!
//! Two families:
//!
//! - [`BlackbodyMethod::UsdCoreSpline`]: what `UsdLuxBlackbodyTemperatureAsRgb`
//!   returns, and so what the schema means by `colorTemperature`. usd-core
//!   interpolates a 500 K table (John Walker's specrend values, 1000..10000 K)
//!   with a Catmull-Rom spline, divides by the Rec.709 luma (0.2126, 0.7152,
//!   0.0722) and clamps negatives to 0. The result therefore has unit
//!   *luminance*, not unit channels: 6500 K gives about (1.043, 0.984, 1.035),
//!   not the white the schema prose promises, because D65 is not on the
//!   Planckian locus. Temperatures are clamped to [1000, 10000] K first.
//!   Evaluated in f32 with usd-core's operation order, because usd-core
//!   computes it in f32 and we want its exact bits, not a better answer.
//! - [`BlackbodyMethod::PlanckCie1931`] and [`BlackbodyMethod::PlanckWyman`]:
//!   the physical colour, Planck's law integrated against the CIE 1931
//!   2-degree observer (the 1 nm table, or the Wyman–Sloan–Shirley 2013
//!   multi-lobe analytic fit), XYZ to linear Rec.709 (D65), then usd-core's
//!   luma normalisation and clamp, over the same [1000, 10000] K range.
//!   Evaluated in f64: sums of ~500 terms spanning 10 decades.

use std::sync::LazyLock;

use glam::{DMat3, DVec3};

use super::cie1931;

/// Which curve turns a temperature into RGB.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BlackbodyMethod {
    /// usd-core's Catmull-Rom spline through Walker's table (the conformance answer).
    UsdCoreSpline,
    /// Planck × tabulated CIE 1931 CMF, summed every `step_nm` nm (1 = full table;
    /// 5 is the CIE's abridged table).
    PlanckCie1931 { step_nm: usize },
    /// Planck × the Wyman–Sloan–Shirley multi-lobe CMF fit, summed every
    /// `step_nm` nm over 360..=830 nm.
    PlanckWyman { step_nm: usize },
}

impl BlackbodyMethod {
    /// A short name for reports and tables.
    pub fn name(self) -> &'static str {
        match self {
            BlackbodyMethod::UsdCoreSpline => "usd-core Catmull-Rom spline (f32)",
            BlackbodyMethod::PlanckCie1931 { step_nm: 1 } => "Planck x CIE 1931 table, 1 nm",
            BlackbodyMethod::PlanckCie1931 { step_nm: 5 } => "Planck x CIE 1931 table, 5 nm",
            BlackbodyMethod::PlanckCie1931 { .. } => "Planck x CIE 1931 table, coarse",
            BlackbodyMethod::PlanckWyman { step_nm: 1 } => "Planck x Wyman 2013 fit, 1 nm",
            BlackbodyMethod::PlanckWyman { step_nm: 5 } => "Planck x Wyman 2013 fit, 5 nm",
            BlackbodyMethod::PlanckWyman { .. } => "Planck x Wyman 2013 fit, coarse",
        }
    }
}

/// Lowest and highest temperature the schema allows; both families clamp to it.
pub const KELVIN_RANGE: (f32, f32) = (1000.0, 10000.0);

/// Rec.709 luma weights, as usd-core normalises with them.
const REC709_LUMA: [f32; 3] = [0.2126, 0.7152, 0.0722];

/// Second radiation constant h·c/k in nm·K (exact from the 2019 SI constants).
const SECOND_RADIATION_NM_K: f64 = 14_387_768.775_039_338;

/// The blackbody multiplier at `kelvin` (the authored f32 value) by `method`,
/// widened to f64. NaN temperatures give NaN channels.
pub fn blackbody_rgb(kelvin: f32, method: BlackbodyMethod) -> [f64; 3] {
    match method {
        BlackbodyMethod::UsdCoreSpline => usd_core_spline(kelvin).map(f64::from),
        BlackbodyMethod::PlanckCie1931 { step_nm } => {
            normalized_and_clamped(planck_rec709(kelvin, step_nm, tabulated_cmf))
        }
        BlackbodyMethod::PlanckWyman { step_nm } => {
            normalized_and_clamped(planck_rec709(kelvin, step_nm, wyman_cmf))
        }
    }
}

/// The physical blackbody colour, luma-normalised but *not* clamped: below
/// ~1900 K the blue channel is negative (outside the Rec.709 gamut).
pub fn planck_rgb_unclamped(kelvin: f32, step_nm: usize) -> [f64; 3] {
    luma_normalized(planck_rec709(kelvin, step_nm, tabulated_cmf))
}

/// usd-core's `UsdLuxBlackbodyTemperatureAsRgb`, reproduced in f32.
pub fn usd_core_spline(kelvin: f32) -> [f32; 3] {
    if kelvin.is_nan() {
        // usd-core indexes its table with the NaN (undefined behaviour); say so with NaN.
        return [f32::NAN; 3];
    }
    let (low, high) = KELVIN_RANGE;
    let along = ((kelvin - low) / (high - low)).clamp(0.0, 1.0);
    let segments = (KNOTS.len() - 1) as f32;
    let position = along * segments;
    let segment = position.floor();
    let within = position - segment;
    let first = segment as usize;
    let knots = [0, 1, 2, 3].map(|offset| padded_knot(first + offset));
    let mut rgb = [0.0f32; 3];
    for (channel, value) in rgb.iter_mut().enumerate() {
        // Left-to-right sums of weight × knot, as usd-core's vector arithmetic does
        // (starting from 0 is exact, so the rounding is the same).
        let power = CATMULL_ROM.map(|row| {
            row.iter()
                .zip(&knots)
                .fold(0.0f32, |sum, (weight, knot)| sum + weight * knot[channel])
        });
        *value = ((power[0] * within + power[1]) * within + power[2]) * within + power[3];
    }
    let luma = rgb[0] * REC709_LUMA[0] + rgb[1] * REC709_LUMA[1] + rgb[2] * REC709_LUMA[2];
    // usd-core divides by taking the reciprocal in double and scaling each float.
    let reciprocal = 1.0 / f64::from(luma);
    rgb.map(|value| ((f64::from(value) * reciprocal) as f32).max(0.0))
}

/// Catmull-Rom basis: rows give the u³, u², u, 1 coefficients of the four knots.
const CATMULL_ROM: [[f32; 4]; 4] = [
    [-0.5, 1.5, -1.5, 0.5],
    [1.0, -2.5, 2.0, -0.5],
    [-0.5, 0.0, 0.5, 0.0],
    [0.0, 1.0, 0.0, 0.0],
];

/// Knot `index` of the table with its first knot repeated once before and its
/// last knot repeated after, so every segment has four neighbours.
fn padded_knot(index: usize) -> [f32; 3] {
    let inner = index.saturating_sub(1).min(KNOTS.len() - 1);
    KNOTS[inner]
}

/// Linear Rec.709 RGB (D65) of a blackbody, in arbitrary units, or NaN.
fn planck_rec709(kelvin: f32, step_nm: usize, cmf: fn(usize) -> [f64; 3]) -> [f64; 3] {
    if kelvin.is_nan() {
        return [f64::NAN; 3];
    }
    let (low, high) = KELVIN_RANGE;
    let kelvin = f64::from(kelvin.clamp(low, high));
    let step = step_nm.max(1);
    let mut xyz = DVec3::ZERO;
    for row in (0..cie1931::CMF.len()).step_by(step) {
        let nm = cie1931::FIRST_NM + row as f64;
        // Planck's law without its constant factor, which the normalisation removes.
        let radiance = nm.powi(-5) / (SECOND_RADIATION_NM_K / (nm * kelvin)).exp_m1();
        xyz += DVec3::from_array(cmf(row)) * radiance;
    }
    (*XYZ_TO_REC709 * xyz).to_array()
}

fn tabulated_cmf(row: usize) -> [f64; 3] {
    cie1931::CMF[row]
}

/// Wyman, Sloan & Shirley, "Simple Analytic Approximations to the CIE XYZ
/// Colour Matching Functions", JCGT 2(2), 2013: the multi-lobe fit.
fn wyman_cmf(row: usize) -> [f64; 3] {
    let nm = cie1931::FIRST_NM + row as f64;
    let lobe = |centre: f64, below: f64, above: f64| {
        let width = if nm < centre { below } else { above };
        let t = (nm - centre) / width;
        (-0.5 * t * t).exp()
    };
    [
        1.056 * lobe(599.8, 37.9, 31.0) + 0.362 * lobe(442.0, 16.0, 26.7)
            - 0.065 * lobe(501.1, 20.4, 26.2),
        0.821 * lobe(568.8, 46.9, 40.5) + 0.286 * lobe(530.9, 16.3, 31.1),
        1.217 * lobe(437.0, 11.8, 36.0) + 0.681 * lobe(459.0, 26.0, 13.8),
    ]
}

fn luma_normalized(rgb: [f64; 3]) -> [f64; 3] {
    let luma: f64 = rgb
        .iter()
        .zip(REC709_LUMA)
        .map(|(value, weight)| value * f64::from(weight))
        .sum();
    rgb.map(|value| value / luma)
}

fn normalized_and_clamped(rgb: [f64; 3]) -> [f64; 3] {
    // Not f64::max, which would turn NaN into 0.
    luma_normalized(rgb).map(|value| if value < 0.0 { 0.0 } else { value })
}

/// XYZ to linear Rec.709, derived from the Rec.709 primaries and the D65 white
/// chromaticity (ITU-R BT.709-6) rather than typed in.
static XYZ_TO_REC709: LazyLock<DMat3> = LazyLock::new(|| {
    let column = |x: f64, y: f64| DVec3::new(x / y, 1.0, (1.0 - x - y) / y);
    let primaries = DMat3::from_cols(column(0.64, 0.33), column(0.30, 0.60), column(0.15, 0.06));
    let white = column(0.3127, 0.3290);
    let weights = primaries.inverse() * white;
    let rgb_to_xyz = primaries * DMat3::from_diagonal(weights);
    rgb_to_xyz.inverse()
});

/// usd-core's knot table, 1000..=10000 K in 500 K steps, each scaled so its
/// largest channel is 1. Recovered from usd-core's own answers at the knot
/// temperatures by `tools/extract_blackbody_table.py` (the values are John
/// Walker's, "Colour Rendering of Spectra", specrend.c).
const KNOTS: [[f32; 3]; 19] = [
    [1.000000, 0.027490, 0.000000], // 1000 K
    [1.000000, 0.149664, 0.000000], // 1500 K
    [1.000000, 0.256644, 0.008095], // 2000 K
    [1.000000, 0.372033, 0.067450], // 2500 K
    [1.000000, 0.476725, 0.153601], // 3000 K
    [1.000000, 0.570376, 0.259196], // 3500 K
    [1.000000, 0.653480, 0.377155], // 4000 K
    [1.000000, 0.726878, 0.501606], // 4500 K
    [1.000000, 0.791543, 0.628050], // 5000 K
    [1.000000, 0.848462, 0.753228], // 5500 K
    [1.000000, 0.898581, 0.874905], // 6000 K
    [1.000000, 0.942771, 0.991642], // 6500 K
    [0.906947, 0.890456, 1.000000], // 7000 K
    [0.828247, 0.841838, 1.000000], // 7500 K
    [0.765791, 0.801896, 1.000000], // 8000 K
    [0.715255, 0.768579, 1.000000], // 8500 K
    [0.673683, 0.740423, 1.000000], // 9000 K
    [0.638992, 0.716359, 1.000000], // 9500 K
    [0.609681, 0.695588, 1.000000], // 10000 K
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spline_passes_through_knots_with_unit_luma() {
        for (index, knot) in KNOTS.iter().enumerate() {
            let kelvin = 1000.0 + 500.0 * index as f32;
            let rgb = usd_core_spline(kelvin);
            let largest = rgb.iter().cloned().fold(0.0, f32::max);
            for channel in 0..3 {
                assert!((rgb[channel] / largest - knot[channel]).abs() < 1e-6);
            }
            let luma: f32 = rgb.iter().zip(REC709_LUMA).map(|(v, w)| v * w).sum();
            assert!((luma - 1.0).abs() < 1e-6, "{kelvin} K: luma {luma}");
        }
    }

    #[test]
    fn spline_clamps_outside_range_and_survives_nan() {
        assert_eq!(usd_core_spline(-f32::INFINITY), usd_core_spline(1000.0));
        assert_eq!(usd_core_spline(0.0), usd_core_spline(1000.0));
        assert_eq!(usd_core_spline(f32::MAX), usd_core_spline(10000.0));
        assert_eq!(usd_core_spline(f32::INFINITY), usd_core_spline(10000.0));
        assert!(usd_core_spline(f32::NAN).iter().all(|v| v.is_nan()));
        assert!(blackbody_rgb(f32::NAN, BlackbodyMethod::PlanckWyman { step_nm: 5 })[0].is_nan());
    }

    #[test]
    fn physical_curve_is_white_near_d65_and_red_when_cold() {
        // D65's correlated colour temperature is ~6504 K; it sits off the locus,
        // so the blackbody is only close to white there.
        let near_white = blackbody_rgb(6504.0, BlackbodyMethod::PlanckCie1931 { step_nm: 1 });
        assert!(
            near_white.iter().all(|c| (c - 1.0).abs() < 0.05),
            "{near_white:?}"
        );
        let cold = planck_rgb_unclamped(1000.0, 1);
        assert!(cold[0] > cold[1] && cold[2] < 0.0, "{cold:?}");
    }

    #[test]
    fn rec709_matrix_maps_d65_white_to_equal_rgb() {
        let white = DVec3::new(0.3127 / 0.3290, 1.0, (1.0 - 0.3127 - 0.3290) / 0.3290);
        let rgb = *XYZ_TO_REC709 * white;
        assert!((rgb - DVec3::ONE).abs().max_element() < 1e-14, "{rgb}");
    }
}
