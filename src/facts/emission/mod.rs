//! Emission of a light: intensity, exposure, color, temperature and size factor.
//!
//! Following UsdLux's LightAPI, each channel of a light's luminance is
//!
//! ```text
//! L = intensity · 2^exposure · color · (enableColorTemperature ? blackbody(T) : 1) / sizeFactor
//! ```
//!
//! Inputs arrive as authored (f32 attributes widened to f64, f64 transforms).
//! The product is formed in the log2 domain ([`Scaled`]: an exact power of two
//! times an f64 mantissa), so no factor can overflow or underflow on the way;
//! only the final value is rounded, once to f64 (`rgb`) and once, for the
//! classification, to the f32 a renderer would hold. Each channel says whether
//! it lands in f32's normal range and, if not, which factor pushed it out.

pub mod area;
pub mod blackbody;
mod cie1931;
pub mod elliptic;
pub mod scaled;

use glam::{DMat3, DMat4};

pub use area::{EllipsoidAreaMethod, MeshArea, MeshError, MeshGeometry, PerimeterMethod};
pub use blackbody::BlackbodyMethod;
pub use scaled::Scaled;

/// The shape (schema family) of a light, with its geometry attributes.
#[derive(Clone, Copy, Debug)]
pub enum LightShape<'a> {
    /// RectLight: `inputs:width` along local X, `inputs:height` along local Y.
    Rect { width: f64, height: f64 },
    /// DiskLight: `inputs:radius` in the local XY plane.
    Disk { radius: f64 },
    /// SphereLight: `inputs:radius` (a radius, not a diameter).
    Sphere { radius: f64 },
    /// CylinderLight: `inputs:length` along local X, `inputs:radius`; caps do not emit.
    Cylinder { length: f64, radius: f64 },
    /// A prim with MeshLightAPI.
    Mesh(MeshGeometry<'a>),
    /// DistantLight: `inputs:angle`, the angular diameter in degrees.
    Distant { angle_degrees: f64 },
    /// DomeLight, DomeLight_1 and PortalLight: `normalize` is ignored.
    DomeFamily,
    /// Lights with no calculable size (e.g. a PluginLight): size factor 1.
    Unsized,
}

/// Which numerical method to use where there is a choice.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Methods {
    pub blackbody: BlackbodyMethod,
    pub ellipsoid: EllipsoidAreaMethod,
    pub perimeter: PerimeterMethod,
}

impl Default for Methods {
    /// usd-core's blackbody (the schema's definition, bit-exact), Carlson's
    /// R_G for ellipsoids (7e-16 at ~0.3 µs; quadrature is as exact but ~10⁴×
    /// slower, Thomsen 1% off) and the AGM for perimeters (6e-15 at ~40 ns,
    /// 6× faster than Carlson's 4e-16; both far below the f32 inputs' 6e-8).
    /// Measured by benches/emission_methods.rs, see docs/emission.md.
    fn default() -> Self {
        Methods {
            blackbody: BlackbodyMethod::UsdCoreSpline,
            ellipsoid: EllipsoidAreaMethod::Carlson,
            perimeter: PerimeterMethod::Agm,
        }
    }
}

/// What the emission of one light depends on.
#[derive(Clone, Copy, Debug)]
pub struct EmissionInputs<'a> {
    /// `inputs:intensity` (authored f32, widened).
    pub intensity: f64,
    /// `inputs:exposure` (authored f32, widened).
    pub exposure: f64,
    /// `inputs:color` (authored color3f, widened).
    pub color: [f64; 3],
    /// `inputs:enableColorTemperature`.
    pub enable_color_temperature: bool,
    /// `inputs:colorTemperature` in kelvin (authored f32; evaluated as f32, as usd-core does).
    pub color_temperature: f64,
    /// `inputs:normalize`.
    pub normalize: bool,
    pub shape: LightShape<'a>,
    /// Local-to-world transform, glam column-vector convention (`world * p`).
    pub world: DMat4,
    pub methods: Methods,
}

impl<'a> EmissionInputs<'a> {
    /// The schema's fallback values for `shape` at the origin.
    pub fn new(shape: LightShape<'a>) -> Self {
        EmissionInputs {
            intensity: 1.0,
            exposure: 0.0,
            color: [1.0; 3],
            enable_color_temperature: false,
            color_temperature: 6500.0,
            normalize: false,
            shape,
            world: DMat4::IDENTITY,
            methods: Methods::default(),
        }
    }
}

/// One factor of the emission product.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Factor {
    Intensity,
    Exposure,
    Color,
    ColorTemperature,
    SizeFactor,
}

impl Factor {
    const ALL: [Factor; 5] = [
        Factor::Intensity,
        Factor::Exposure,
        Factor::Color,
        Factor::ColorTemperature,
        Factor::SizeFactor,
    ];

    /// The attribute (or derived quantity) this factor comes from.
    pub fn attribute(self) -> &'static str {
        match self {
            Factor::Intensity => "inputs:intensity",
            Factor::Exposure => "inputs:exposure",
            Factor::Color => "inputs:color",
            Factor::ColorTemperature => "inputs:colorTemperature",
            Factor::SizeFactor => "sizeFactor (inputs:normalize)",
        }
    }
}

/// Where one channel of L lands in a renderer's f32.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Range {
    /// A normal f32.
    Normal,
    /// Rounds to f32 infinity (|L| >= ~2^128), or is infinite; `factor`
    /// contributes the most to the magnitude.
    Overflow { factor: Factor },
    /// An f32 subnormal (|L| < 2^-126): precision is lost; `factor` pulls the
    /// magnitude down the most.
    Denormal { factor: Factor },
    /// Non-zero but rounds to f32 zero (|L| <= 2^-150).
    Underflow { factor: Factor },
    /// Exactly zero because `factor` is zero (or the size factor infinite).
    Zero { factor: Factor },
    /// `factor` is NaN.
    Nan { factor: Factor },
    /// 0·inf or inf/inf between two factors: no value at all.
    Indeterminate { infinite: Factor, vanishing: Factor },
}

/// The classification of one channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Channel {
    pub range: Range,
    /// Factors that are negative in this channel (non-physical emission,
    /// even when an even number of them makes L positive).
    pub negative: FactorSet,
}

/// A small set of [`Factor`]s.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct FactorSet(u8);

impl FactorSet {
    fn bit(factor: Factor) -> u8 {
        1 << factor as u8
    }

    /// Adds a factor.
    pub fn insert(&mut self, factor: Factor) {
        self.0 |= Self::bit(factor);
    }

    /// True when `factor` is in the set.
    pub fn contains(self, factor: Factor) -> bool {
        self.0 & Self::bit(factor) != 0
    }

    /// True when no factor is in the set.
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// The factors in the set, in product order.
    pub fn iter(self) -> impl Iterator<Item = Factor> {
        Factor::ALL
            .into_iter()
            .filter(move |factor| self.contains(*factor))
    }
}

/// log2 of each factor's magnitude, to explain a classification.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FactorLog2 {
    pub intensity: f64,
    /// The exposure itself (log2 of 2^exposure).
    pub exposure: f64,
    pub color: [f64; 3],
    pub blackbody: [f64; 3],
    pub size_factor: f64,
}

/// The emission of one light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Emission {
    /// L per channel in nits, f64 (±inf only past f64's range or for infinite inputs).
    pub rgb: [f64; 3],
    /// log2 |L| per channel, finite far past f64's range.
    pub log2: [f64; 3],
    /// The size factor as f64 (1 when normalize is off or ignored).
    pub size_factor: f64,
    /// Which rule or numerical method produced the size factor.
    pub method: &'static str,
    /// The colour-temperature multiplier used (all 1 when disabled).
    pub blackbody: [f64; 3],
    pub channels: [Channel; 3],
    pub factors: FactorLog2,
    /// Mesh lights: what the area computation assumed.
    pub mesh: Option<MeshArea>,
}

/// Computes a light's emission. Fails only on broken mesh topology.
pub fn compute_emission(inputs: &EmissionInputs<'_>) -> Result<Emission, MeshError> {
    let (size, method, mesh) = size_factor(inputs)?;
    // Off, the factor is 1 and its log2 0, without three calls to log2 (most lights).
    let (blackbody, blackbody_log2) = if inputs.enable_color_temperature {
        let rgb =
            blackbody::blackbody_rgb(inputs.color_temperature as f32, inputs.methods.blackbody);
        (rgb, rgb.map(f64::log2))
    } else {
        ([1.0; 3], [0.0; 3])
    };
    // Decided once: the log2s and the products below both copy a repeated channel.
    let repeated: [bool; 3] = std::array::from_fn(|c| repeats_channel(inputs, &blackbody, c));
    let mut color_log2 = [0.0; 3];
    for channel in 0..3 {
        color_log2[channel] = if repeated[channel] {
            color_log2[channel - 1]
        } else {
            inputs.color[channel].abs().log2()
        };
    }
    let factors = FactorLog2 {
        intensity: inputs.intensity.abs().log2(),
        exposure: inputs.exposure,
        color: color_log2,
        blackbody: blackbody_log2,
        size_factor: size.log2_abs(),
    };
    let mut rgb = [0.0; 3];
    let mut log2 = [0.0; 3];
    let mut channels = [Channel {
        range: Range::Normal,
        negative: FactorSet::default(),
    }; 3];
    // The first product of every channel, formed once.
    let intensity_exposure = if inputs.exposure == 0.0 {
        // 2^0 is one: the product is the intensity, bit for bit, with no exp2 and floor.
        Scaled::from_f64(inputs.intensity)
    } else {
        Scaled::from_f64(inputs.intensity) * Scaled::from_log2(inputs.exposure, 1.0)
    };
    for channel in 0..3 {
        if repeated[channel] {
            rgb[channel] = rgb[channel - 1];
            log2[channel] = log2[channel - 1];
            channels[channel] = channels[channel - 1];
            continue;
        }
        // A product or quotient by exactly one is its operand, bit for bit (see
        // `Scaled::is_one`): most lights have no colour temperature and no normalization,
        // and those factors are skipped rather than multiplied in.
        let mut value = intensity_exposure * Scaled::from_f64(inputs.color[channel]);
        if inputs.enable_color_temperature {
            value = value * Scaled::from_f64(blackbody[channel]);
        }
        if !size.is_one() {
            value = value / size;
        }
        rgb[channel] = value.to_f64();
        log2[channel] = value.log2_abs();
        let contributions = [
            (Factor::Intensity, factors.intensity),
            (Factor::Exposure, factors.exposure),
            (Factor::Color, factors.color[channel]),
            (Factor::ColorTemperature, factors.blackbody[channel]),
            (Factor::SizeFactor, -factors.size_factor),
        ];
        let mut negative = FactorSet::default();
        if inputs.intensity < 0.0 {
            negative.insert(Factor::Intensity);
        }
        if inputs.color[channel] < 0.0 {
            negative.insert(Factor::Color);
        }
        channels[channel] = Channel {
            range: classify(rgb[channel], log2[channel], &contributions),
            negative,
        };
    }
    Ok(Emission {
        rgb,
        log2,
        size_factor: size.to_f64(),
        method,
        blackbody,
        channels,
        factors,
        mesh,
    })
}

/// Whether channel `channel`'s colour and blackbody factors are those of the channel
/// before it, bit for bit: then its product is the same computation, and its results are
/// copied (a white light, as every light that authors no colour is, computes one channel).
fn repeats_channel(inputs: &EmissionInputs<'_>, blackbody: &[f64; 3], channel: usize) -> bool {
    let same = |values: &[f64; 3]| values[channel].to_bits() == values[channel - 1].to_bits();
    channel > 0 && same(&inputs.color) && same(blackbody)
}

/// Whether a non-zero f32 is denormal: below f32's smallest normal number, 2^-126. The
/// comparison stands in for `log2(|value|) < -126`, which it equals (glibc's log2 is
/// exact at powers of two) without a log2 per channel.
fn is_denormal(value: f32) -> bool {
    value.abs() < f32::MIN_POSITIVE
}

/// Places `value` (`to_f64` of the product whose `log2_abs` is `log2`) against f32's
/// limits and names the responsible factor, from each factor's signed log2 contribution
/// (the size factor's is negated).
fn classify(value: f64, log2: f64, contributions: &[(Factor, f64); 5]) -> Range {
    let first = |test: &dyn Fn(f64) -> bool| {
        contributions
            .iter()
            .find(|(_, log2)| test(*log2))
            .map(|(factor, _)| *factor)
    };
    if let Some(factor) = first(&|log2: f64| log2.is_nan()) {
        return Range::Nan { factor };
    }
    let infinite = first(&|log2: f64| log2 == f64::INFINITY);
    let vanishing = first(&|log2: f64| log2 == f64::NEG_INFINITY);
    match (infinite, vanishing) {
        (Some(infinite), Some(vanishing)) => {
            return Range::Indeterminate {
                infinite,
                vanishing,
            };
        }
        (Some(factor), None) => return Range::Overflow { factor },
        (None, Some(factor)) => return Range::Zero { factor },
        (None, None) => {}
    }
    let largest = || extreme(contributions, |a, b| a > b);
    let smallest = || extreme(contributions, |a, b| a < b);
    // Far from f32's range the f64 rounding below is not needed (nor possible).
    if log2 >= 200.0 {
        return Range::Overflow { factor: largest() };
    }
    if log2 <= -200.0 {
        return Range::Underflow { factor: smallest() };
    }
    let rounded = value as f32;
    if rounded.is_infinite() {
        Range::Overflow { factor: largest() }
    } else if rounded == 0.0 {
        Range::Underflow { factor: smallest() }
    } else if is_denormal(rounded) {
        Range::Denormal { factor: smallest() }
    } else {
        Range::Normal
    }
}

fn extreme(contributions: &[(Factor, f64); 5], better: fn(f64, f64) -> bool) -> Factor {
    let mut best = contributions[0];
    for candidate in &contributions[1..] {
        if better(candidate.1, best.1) {
            best = *candidate;
        }
    }
    best.0
}

/// The size factor, the name of the rule or method behind it, and mesh details.
fn size_factor(
    inputs: &EmissionInputs<'_>,
) -> Result<(Scaled, &'static str, Option<MeshArea>), MeshError> {
    if matches!(inputs.shape, LightShape::DomeFamily) {
        return Ok((
            Scaled::ONE,
            "1: dome and portal lights ignore normalize",
            None,
        ));
    }
    if !inputs.normalize {
        return Ok((Scaled::ONE, "1: normalize is off", None));
    }
    let linear = DMat3::from_mat4(inputs.world);
    let methods = inputs.methods;
    Ok(match inputs.shape {
        LightShape::Rect { width, height } => (
            area::rect_area(width, height, linear),
            "exact: |w X x h Y|",
            None,
        ),
        LightShape::Disk { radius } => (
            area::disk_area(radius, linear),
            "exact: pi r^2 |X x Y|",
            None,
        ),
        LightShape::Sphere { radius } => (
            area::sphere_area(radius, linear, methods.ellipsoid),
            methods.ellipsoid.name(),
            None,
        ),
        LightShape::Cylinder { length, radius } => (
            area::cylinder_lateral_area(length, radius, linear, methods.perimeter),
            methods.perimeter.name(),
            None,
        ),
        LightShape::Mesh(mesh) => {
            let measured = area::mesh_area(mesh, linear)?;
            (
                measured.area,
                "sum of faces: vector area if planar, else fan",
                Some(measured),
            )
        }
        LightShape::Distant { angle_degrees } => (
            Scaled::from_f64(area::distant_size_factor(angle_degrees)),
            "schema: pi sin^2(theta), (2 - sin^2(theta)) pi past 90 degrees",
            None,
        ),
        LightShape::DomeFamily | LightShape::Unsized => {
            (Scaled::ONE, "1: no calculable size", None)
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The comparison says what the log2 it replaced said, at f32's smallest normal
    /// number, on either side of it, and across every binade, either sign.
    #[test]
    fn denormal_is_what_log2_below_minus_126_was() {
        let mut values = vec![
            f32::MIN_POSITIVE,
            f32::MIN_POSITIVE.next_up(),
            f32::MIN_POSITIVE.next_down(),
            f32::from_bits(1),
            f32::MAX,
        ];
        for exponent in 0..255u32 {
            for mantissa in [0, 1, 0x40_0000, 0x7f_ffff] {
                values.push(f32::from_bits(exponent << 23 | mantissa));
            }
        }
        for value in values.into_iter().filter(|v| *v != 0.0) {
            for signed in [value, -value] {
                let by_log2 = f64::from(signed.abs()).log2() < -126.0;
                assert_eq!(is_denormal(signed), by_log2, "{signed:e}");
            }
        }
    }

    #[test]
    fn defaults_give_one_nit() {
        let emission = compute_emission(&EmissionInputs::new(LightShape::Sphere { radius: 0.5 }))
            .expect("no mesh");
        assert_eq!(emission.rgb, [1.0; 3]);
        assert_eq!(emission.log2, [0.0; 3]);
        assert!(
            emission
                .channels
                .iter()
                .all(|c| c.range == Range::Normal && c.negative.is_empty())
        );
    }

    /// A channel whose inputs repeat the channel before it gets the results of computing
    /// it: each channel of a grey light is that channel of a light whose other channels
    /// differ, for colours that are large, tiny, negative, zero and non-finite, with and
    /// without a colour temperature (whose factors differ by channel).
    #[test]
    fn repeated_channels_are_computed_alike() {
        let greys = [1.0, 0.25, -3.0, 0.0, 1e-30, 1e30, f64::INFINITY, f64::NAN];
        for temperature in [None, Some(3000.0), Some(6500.0)] {
            let emission = |color: [f64; 3]| {
                let mut inputs = EmissionInputs::new(LightShape::Sphere { radius: 0.5 });
                inputs.intensity = 7.0;
                inputs.color = color;
                if let Some(kelvin) = temperature {
                    inputs.enable_color_temperature = true;
                    inputs.color_temperature = kelvin;
                }
                compute_emission(&inputs).expect("no mesh")
            };
            for grey in greys {
                let repeated = emission([grey; 3]);
                for channel in 0..3 {
                    let mut mixed = [0.5, 2.0, 0.125];
                    mixed[channel] = grey;
                    let alone = emission(mixed);
                    let bits = |values: [f64; 3]| values[channel].to_bits();
                    let context = format!("grey {grey}, channel {channel}, {temperature:?}");
                    assert_eq!(bits(repeated.rgb), bits(alone.rgb), "{context}");
                    assert_eq!(bits(repeated.log2), bits(alone.log2), "{context}");
                    let color_log2 = |e: &Emission| e.factors.color;
                    assert_eq!(
                        bits(color_log2(&repeated)),
                        bits(color_log2(&alone)),
                        "{context}"
                    );
                    assert_eq!(
                        repeated.channels[channel], alone.channels[channel],
                        "{context}"
                    );
                }
            }
        }
    }

    #[test]
    fn dome_ignores_normalize() {
        let mut inputs = EmissionInputs::new(LightShape::DomeFamily);
        inputs.normalize = true;
        inputs.world = DMat4::from_scale(glam::DVec3::splat(0.0));
        let emission = compute_emission(&inputs).expect("no mesh");
        assert_eq!(emission.size_factor, 1.0);
        assert_eq!(emission.rgb, [1.0; 3]);
    }

    #[test]
    fn factor_set_round_trips() {
        let mut set = FactorSet::default();
        set.insert(Factor::Color);
        set.insert(Factor::Intensity);
        assert_eq!(
            set.iter().collect::<Vec<_>>(),
            [Factor::Intensity, Factor::Color]
        );
        assert!(!set.contains(Factor::SizeFactor));
    }
}
