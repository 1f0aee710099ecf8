//! The emission of a light on the composed stage: [`EmissionInputs`] read from the
//! stage at the default time and at every authored time sample that feeds it, with
//! the opinion (layer and span) behind each input so rules can point at it.
//!
//! # Value resolution
//!
//! As usd-core's `UsdAttribute::Get(time)`: opinions are visited strongest first and
//! the first spec with time samples (for a numeric time) or a default wins, so a
//! stronger default hides weaker samples. Between two samples, reals, vectors and
//! equally long arrays of them interpolate linearly (usd-core's default); bools,
//! tokens, ints and a blocked upper sample hold the lower sample; before the first
//! and after the last sample the end sample holds. A block, or nothing authored,
//! gives the schema's fallback from the registry (`DistantLight`'s intensity is
//! 50000, not LightAPI's 1). Layer offsets map sample times to stage time.
//!
//! # Which times
//!
//! [`evaluation_times`] is the union of the stage times of the samples of every
//! input: LightAPI's emission inputs, the shape's size attributes, a mesh light's
//! `points` and topology, and the xformOps of the light and its ancestors. At those
//! exact times every input sampled there needs no interpolation; the others are
//! interpolated as above.
//!
//! # Float widths
//!
//! Authored values keep their width ([`crate::value::Precision`]): f32 inputs reach
//! [`EmissionInputs`] widened exactly to f64. An interpolated value is rounded back
//! to the attribute's width the way Gf's lerp does it (a scalar once, each vector
//! component after each product and after the sum), so it is the value a renderer
//! reading usd-core would get. Transforms are f64 (see [`crate::facts::xform`]).
//!
//! # Cost
//!
//! Nothing is cached: each call reads the stage again. A mesh light's arrays are
//! read (and large ones parsed from the layer text) only at times when
//! `inputs:normalize` is on; otherwise the area is never needed.

use glam::DMat4;
use std::borrow::Cow;

use crate::compose::{LayerId, OpinionSpecs, Prim, ResolvedProperty, Stage};
use crate::facts::emission::{
    Emission, EmissionInputs, Factor, LightShape, MeshError, MeshGeometry, compute_emission,
};
use crate::facts::xform::{LocalTransform, world_transform};
use crate::schema::{PrimDefinition, PropertyDef, SchemaRegistry};
use crate::source::Span;
use crate::usda::model::{LayerOffset, PropertySpec, SlotRef, TimeSample};
use crate::value::Value;

/// When a value is read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Time {
    /// `Usd.TimeCode.Default()`: defaults only, samples are not consulted.
    Default,
    /// A stage time.
    At(f64),
}

impl Time {
    /// The stage time, None for the default time.
    pub fn stage_time(self) -> Option<f64> {
        match self {
            Time::Default => None,
            Time::At(t) => Some(t),
        }
    }

    /// " at time 12" for messages, empty for the default time.
    pub fn describe(self) -> String {
        match self {
            Time::Default => String::new(),
            Time::At(t) => format!(" at time {t}"),
        }
    }
}

/// The authored opinion a value came from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Source {
    pub layer: LayerId,
    /// The value's text: the default, or the sample (the one at or before the time
    /// asked when the value is interpolated or held).
    pub span: Span,
    /// The property's name in that layer.
    pub name_span: Span,
    /// The sample's stage time; None for a default value.
    pub sample_time: Option<f64>,
    /// Whether the value was interpolated between this sample and the next.
    pub interpolated: bool,
}

/// An authored value and where it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct Authored {
    pub value: Value,
    pub source: Source,
}

/// The value `UsdAttribute::Get(time)` returns before fallbacks: None when nothing is
/// authored (or it is a relationship) and when the winning opinion is a block.
pub fn value_at(stage: &Stage<'_>, prim: &Prim<'_>, name: &str, time: Time) -> Option<Authored> {
    found_at(stage, prim, name, time).map(Found::into_owned)
}

/// [`value_at`]'s value, borrowed from its layer where it holds it: transforms read
/// every op's value and keep none.
pub fn value_in_place<'a>(
    stage: &Stage<'a>,
    prim: &Prim<'a>,
    name: &str,
    time: Time,
) -> Option<Cow<'a, Value>> {
    found_at(stage, prim, name, time).map(|found| found.value)
}

/// [`value_at`], with the value borrowed from its layer where it holds it.
pub fn found_at<'a>(
    stage: &Stage<'a>,
    prim: &Prim<'a>,
    name: &str,
    time: Time,
) -> Option<Found<'a>> {
    value_of(stage, prim, stage.property(prim, name).as_ref(), time)
}

/// An authored value read in place from its layer (owned only when parsed or
/// interpolated), and where it came from: the emission reads convert every value they
/// read, and a copy of each was made to be dropped.
pub struct Found<'v> {
    pub value: Cow<'v, Value>,
    pub source: Source,
}

impl Found<'_> {
    fn into_owned(self) -> Authored {
        Authored {
            value: self.value.into_owned(),
            source: self.source,
        }
    }
}

/// [`value_at`] for an attribute already resolved (None: nothing authored), borrowed.
fn value_of<'a>(
    stage: &Stage<'a>,
    prim: &Prim<'a>,
    property: Option<&ResolvedProperty<'a>>,
    time: Time,
) -> Option<Found<'a>> {
    let Time::At(t) = time else {
        return default_of(stage, prim, property?);
    };
    let specs = AttributeSpecs { prim, property };
    let spec = specs.iter().find(|s| s.answers_numeric_times())?;
    if let Some(samples) = spec.samples {
        return Samples {
            stage,
            spec: &spec,
            samples,
        }
        .at(t);
    }
    unblocked(spec.found(stage, spec.spec.default()?, None)?)
}

/// [`value_of`] at the default time: the strongest attribute spec with a default, read
/// without gathering its samples (most reads are at the default time).
fn default_of<'a>(
    stage: &Stage<'a>,
    prim: &Prim<'a>,
    property: &ResolvedProperty<'a>,
) -> Option<Found<'a>> {
    for &(opinion, spec) in property.specs.iter() {
        // A relationship ends the walk, as it ends `AttributeSpecs::iter`.
        let type_name = spec.attribute_type()?;
        let Some(slot) = spec.default() else {
            continue;
        };
        let layer = prim.opinions[opinion].layer;
        let value = stage.borrowed_slot_value(layer, slot, type_name)?;
        let source = source_of(layer, spec, slot, None);
        return unblocked(Found { value, source });
    }
    None
}

/// The value found, None when it is a block.
fn unblocked(found: Found<'_>) -> Option<Found<'_>> {
    // A match, not `!=`: comparing whole values was a call per read.
    (!matches!(*found.value, Value::Blocked)).then_some(found)
}

/// Every value an attribute can give: its strongest default (`Get(Default)`) first,
/// then each sample of the spec that answers at numeric times (none when a stronger
/// default hides them), in stage time order. Blocks are kept as [`Value::Blocked`].
pub fn authored_values(stage: &Stage<'_>, prim: &Prim<'_>, name: &str) -> Vec<Authored> {
    let property = stage.property(prim, name);
    let specs = AttributeSpecs {
        prim,
        property: property.as_ref(),
    };
    if specs.property.is_none() {
        return Vec::new();
    }
    // Sized for the default: most attributes have no samples, and growing an empty
    // vector by one reserved four values (rules ask for several inputs of every light).
    let mut out = Vec::with_capacity(1);
    if let Some(spec) = specs.iter().find(|s| s.spec.has_default()) {
        let slot = spec.spec.default().map(|slot| (slot, None));
        out.extend(slot.and_then(|(slot, time)| spec.authored(stage, slot, time)));
    }
    if let Some(spec) = specs.iter().find(|s| s.answers_numeric_times())
        && let Some(samples) = spec.samples
    {
        let mut sampled: Vec<Authored> = samples
            .iter()
            .filter_map(|s| {
                spec.authored(stage, s.value.slot(), Some(stage_time(spec.offset, s.time)))
            })
            .collect();
        sampled.sort_by(|a, b| {
            let time = |x: &Authored| x.source.sample_time.unwrap_or(f64::NAN);
            time(a).total_cmp(&time(b))
        });
        out.extend(sampled);
    }
    out
}

/// One attribute spec of a prim, with the opinion it belongs to.
#[derive(Clone, Copy)]
struct AttributeSpec<'a> {
    layer: LayerId,
    offset: LayerOffset,
    spec: &'a PropertySpec,
    type_name: &'a str,
    /// Non-empty samples only.
    samples: Option<&'a [TimeSample]>,
}

impl AttributeSpec<'_> {
    /// Whether `Get(time)` at a numeric time stops at this spec.
    fn answers_numeric_times(&self) -> bool {
        self.samples.is_some() || self.spec.has_default()
    }

    fn authored(
        &self,
        stage: &Stage<'_>,
        slot: SlotRef<'_>,
        sample_time: Option<f64>,
    ) -> Option<Authored> {
        let value = stage.slot_value(self.layer, slot, self.type_name)?;
        let source = self.source(slot, sample_time);
        Some(Authored { value, source })
    }

    /// [`Self::authored`], borrowed from the slot when it holds its value.
    fn found<'v>(
        &self,
        stage: &Stage<'_>,
        slot: SlotRef<'v>,
        sample_time: Option<f64>,
    ) -> Option<Found<'v>> {
        let value = stage.borrowed_slot_value(self.layer, slot, self.type_name)?;
        let source = self.source(slot, sample_time);
        Some(Found { value, source })
    }

    /// Where a value read from `slot` of this spec comes from.
    fn source(&self, slot: SlotRef<'_>, sample_time: Option<f64>) -> Source {
        source_of(self.layer, self.spec, slot, sample_time)
    }
}

/// Where a value read from `slot` of `spec`, an attribute spec of layer `layer`, comes from.
fn source_of(
    layer: LayerId,
    spec: &PropertySpec,
    slot: SlotRef<'_>,
    sample_time: Option<f64>,
) -> Source {
    Source {
        layer,
        span: slot.span,
        name_span: spec.name_span(),
        sample_time,
        interpolated: false,
    }
}

/// The attribute specs of one property, strongest first (none if it is a relationship).
/// Gathered lazily: emission reads ask for ten attributes of every light at every
/// time, and a vector per ask was a fifth of the allocations of a check.
struct AttributeSpecs<'p, 'a> {
    prim: &'p Prim<'a>,
    property: Option<&'p ResolvedProperty<'a>>,
}

impl<'a> AttributeSpecs<'_, 'a> {
    fn iter(&self) -> impl Iterator<Item = AttributeSpec<'a>> + '_ {
        let specs = self.property.map_or(&[][..], |p| &p.specs[..]);
        specs.iter().map_while(|&(opinion, spec)| {
            Some(AttributeSpec {
                layer: self.prim.opinions[opinion].layer,
                offset: self.prim.opinions[opinion].offset,
                spec,
                type_name: spec.attribute_type()?,
                samples: spec
                    .time_samples()
                    .map(|s| s.value.as_slice())
                    .filter(|s| !s.is_empty()),
            })
        })
    }
}

/// The stage times of the samples that answer `Get(time)` at numeric times: those of
/// the strongest spec with samples or a default (none if that is a default).
pub fn sample_times(stage: &Stage<'_>, prim: &Prim<'_>, name: &str) -> Vec<f64> {
    // Most attributes have no samples at all: answer those without gathering specs.
    if !has_time_samples(prim, name) {
        return Vec::new();
    }
    let mut times = Vec::new();
    extend_sample_times(&mut times, prim, stage.property(prim, name).as_ref());
    times
}

/// Whether some opinion of the prim authors a time sample of attribute `name`: with none,
/// `Get(time)` reads at every time what it reads at the default time.
fn has_time_samples(prim: &Prim<'_>, name: &str) -> bool {
    prim.opinions
        .iter()
        .any(|opinion| (opinion.spec.property(name)).is_some_and(PropertySpec::has_time_samples))
}

/// Appends [`sample_times`] of an attribute already resolved (None: nothing authored).
fn extend_sample_times(
    times: &mut Vec<f64>,
    prim: &Prim<'_>,
    property: Option<&ResolvedProperty<'_>>,
) {
    let specs = AttributeSpecs { prim, property };
    if let Some(spec) = specs.iter().find(|s| s.answers_numeric_times()) {
        let samples = spec.samples.unwrap_or_default().iter();
        times.extend(samples.map(|s| stage_time(spec.offset, s.time)));
    }
}

/// Spec time to stage time.
fn stage_time(offset: LayerOffset, time: f64) -> f64 {
    time * offset.scale + offset.offset
}

/// One spec's time samples, read in stage time.
struct Samples<'s, 'a> {
    stage: &'s Stage<'a>,
    spec: &'s AttributeSpec<'a>,
    samples: &'a [TimeSample],
}

impl<'a> Samples<'_, 'a> {
    /// The sample at stage position `i` (stage order reverses under a negative scale).
    fn in_stage_order(&self, i: usize) -> &'a TimeSample {
        if self.spec.offset.scale < 0.0 {
            &self.samples[self.samples.len() - 1 - i]
        } else {
            &self.samples[i]
        }
    }

    fn time(&self, i: usize) -> f64 {
        stage_time(self.spec.offset, self.in_stage_order(i).time)
    }

    /// The value at stage time `t` (comparing in stage time, so a time taken from
    /// [`sample_times`] hits its sample exactly).
    fn at(&self, t: f64) -> Option<Found<'a>> {
        // The number of samples at or before t (binary search over stage order).
        let (mut low, mut high) = (0, self.samples.len());
        while low < high {
            let middle = (low + high) / 2;
            if self.time(middle) <= t {
                low = middle + 1;
            } else {
                high = middle;
            }
        }
        let lower_index = low.saturating_sub(1);
        let lower_time = self.time(lower_index);
        let mut lower = self.spec.found(
            self.stage,
            self.in_stage_order(lower_index).value.slot(),
            Some(lower_time),
        )?;
        if matches!(*lower.value, Value::Blocked) {
            return None;
        }
        if low > 0 && low < self.samples.len() && lower_time < t {
            let upper_time = self.time(low);
            let upper = self.in_stage_order(low).value.slot();
            let upper_value = self
                .stage
                .slot_value(self.spec.layer, upper, self.spec.type_name);
            let alpha = (t - lower_time) / (upper_time - lower_time);
            if let Some(value) = upper_value.and_then(|u| lerp(&lower.value, &u, alpha)) {
                lower.value = Cow::Owned(value);
                lower.source.interpolated = true;
            }
        }
        Some(lower)
    }
}

/// Gf's lerp `(1 - alpha) a + alpha b` in the value's width; None where usd-core holds
/// the lower sample instead (non-real types, blocks, arrays of different lengths).
fn lerp(lower: &Value, upper: &Value, alpha: f64) -> Option<Value> {
    match (lower, upper) {
        // A scalar is promoted to double and rounded once.
        (Value::Real(a, precision), Value::Real(b, _)) => Some(Value::Real(
            precision.round((1.0 - alpha) * a + alpha * b),
            *precision,
        )),
        // Gf vectors scale in place (rounding each product), then add.
        (a, b) if a.vector_components().is_some() => {
            let ((a, precision), (b, _)) = (a.vector_components()?, b.vector_components()?);
            if a.len() != b.len() {
                return None;
            }
            let round = |v: f64| precision.round(v);
            let mixed: Vec<f64> = a
                .iter()
                .zip(b.iter())
                .map(|(a, b)| round(round((1.0 - alpha) * a) + round(alpha * b)))
                .collect();
            Value::vector(mixed, precision)
        }
        (Value::Array(a), Value::Array(b)) if a.len() == b.len() => a
            .iter()
            .zip(b.iter())
            .map(|(a, b)| lerp(a, b, alpha))
            .collect::<Option<Vec<_>>>()
            .map(|v| Value::Array(v.into())),
        _ => None,
    }
}

/// One input's value, and the opinion it came from (None: the schema's fallback).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Input<T> {
    pub value: T,
    pub source: Option<Source>,
}

/// A mesh light's geometry as authored.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshInputs {
    pub points: Input<Vec<[f64; 3]>>,
    pub face_vertex_counts: Input<Vec<i64>>,
    pub face_vertex_indices: Input<Vec<i64>>,
}

/// The size attributes of a light, by schema family.
#[derive(Clone, Debug, PartialEq)]
pub enum ShapeInputs {
    Rect {
        width: Input<f64>,
        height: Input<f64>,
    },
    Disk {
        radius: Input<f64>,
    },
    Sphere {
        radius: Input<f64>,
    },
    Cylinder {
        length: Input<f64>,
        radius: Input<f64>,
    },
    Distant {
        angle: Input<f64>,
    },
    /// A Mesh with MeshLightAPI; the geometry is read only when normalize is on.
    Mesh(Option<MeshInputs>),
    /// DomeLight, DomeLight_1, PortalLight: normalize is ignored.
    DomeFamily,
    /// No calculable size (PluginLight, GeometryLight, VolumeLightAPI, LightAPI on a
    /// prim that is not a Mesh light): the size factor is 1.
    Unsized,
}

/// Everything the emission of one light depends on, at one time.
#[derive(Clone, Debug, PartialEq)]
pub struct LightInputs {
    pub time: Time,
    pub intensity: Input<f64>,
    pub exposure: Input<f64>,
    pub color: Input<[f64; 3]>,
    pub enable_color_temperature: Input<bool>,
    pub color_temperature: Input<f64>,
    pub normalize: Input<bool>,
    pub shape: ShapeInputs,
    /// Local to world, glam column-vector layout (`world * p`), which is the memory
    /// order of Gf's row-vector matrix: no conversion is needed.
    pub world: DMat4,
}

impl LightInputs {
    /// The inputs as the emission numerics take them (default methods).
    pub fn emission_inputs(&self) -> EmissionInputs<'_> {
        let shape = match &self.shape {
            ShapeInputs::Rect { width, height } => LightShape::Rect {
                width: width.value,
                height: height.value,
            },
            ShapeInputs::Disk { radius } => LightShape::Disk {
                radius: radius.value,
            },
            ShapeInputs::Sphere { radius } => LightShape::Sphere {
                radius: radius.value,
            },
            ShapeInputs::Cylinder { length, radius } => LightShape::Cylinder {
                length: length.value,
                radius: radius.value,
            },
            ShapeInputs::Distant { angle } => LightShape::Distant {
                angle_degrees: angle.value,
            },
            ShapeInputs::Mesh(mesh) => LightShape::Mesh(match mesh {
                Some(mesh) => MeshGeometry {
                    points: &mesh.points.value,
                    face_vertex_counts: &mesh.face_vertex_counts.value,
                    face_vertex_indices: &mesh.face_vertex_indices.value,
                },
                // Normalize is off: the size factor is 1 without looking.
                None => MeshGeometry {
                    points: &[],
                    face_vertex_counts: &[],
                    face_vertex_indices: &[],
                },
            }),
            ShapeInputs::DomeFamily => LightShape::DomeFamily,
            ShapeInputs::Unsized => LightShape::Unsized,
        };
        let mut inputs = EmissionInputs::new(shape);
        inputs.intensity = self.intensity.value;
        inputs.exposure = self.exposure.value;
        inputs.color = self.color.value;
        inputs.enable_color_temperature = self.enable_color_temperature.value;
        inputs.color_temperature = self.color_temperature.value;
        inputs.normalize = self.normalize.value;
        inputs.world = self.world;
        inputs
    }

    /// The emission at this time; fails only on broken mesh topology.
    pub fn emission(&self) -> Result<Emission, MeshError> {
        compute_emission(&self.emission_inputs())
    }

    /// The opinion behind one factor of the product: for the size factor, the
    /// `inputs:normalize` that makes it count.
    pub fn factor_source(&self, factor: Factor) -> Option<Source> {
        match factor {
            Factor::Intensity => self.intensity.source,
            Factor::Exposure => self.exposure.source,
            Factor::Color => self.color.source,
            Factor::ColorTemperature => self.color_temperature.source,
            Factor::SizeFactor => self.normalize.source,
        }
    }

    /// Whether an input that enters the product at this time is inf or nan (the
    /// colour temperature only when enabled, sizes only when normalize is on).
    pub fn has_non_finite_input(&self) -> bool {
        // Asked of every evaluation of every light: tested in place, nothing gathered.
        let non_finite = |v: &f64| !v.is_finite();
        let sizes_count = self.normalize.value;
        [self.intensity.value, self.exposure.value]
            .iter()
            .chain(&self.color.value)
            .any(non_finite)
            || (self.enable_color_temperature.value && non_finite(&self.color_temperature.value))
            || (sizes_count
                && self
                    .size_inputs()
                    .iter()
                    .any(|(_, input)| non_finite(&input.value)))
            || match &self.shape {
                ShapeInputs::Mesh(Some(mesh)) if sizes_count => {
                    mesh.points.value.iter().flatten().any(non_finite)
                }
                _ => false,
            }
    }

    /// The real-valued size attributes of the shape (name, input), for diagnostics.
    pub fn size_inputs(&self) -> Vec<(&'static str, &Input<f64>)> {
        match &self.shape {
            ShapeInputs::Rect { width, height } => {
                vec![("inputs:width", width), ("inputs:height", height)]
            }
            ShapeInputs::Disk { radius } | ShapeInputs::Sphere { radius } => {
                vec![("inputs:radius", radius)]
            }
            ShapeInputs::Cylinder { length, radius } => {
                vec![("inputs:length", length), ("inputs:radius", radius)]
            }
            ShapeInputs::Distant { angle } => vec![("inputs:angle", angle)],
            ShapeInputs::Mesh(_) | ShapeInputs::DomeFamily | ShapeInputs::Unsized => Vec::new(),
        }
    }
}

/// The schema family of a light, which decides its size attributes. A type derives from
/// one light schema at most, so a light's type derives from DistantLight exactly when its
/// family is `Distant`, and from DomeLight, DomeLight_1 or PortalLight only when it is
/// `Dome`: per-light rules test the family (computed once per light) before type names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Family {
    Rect,
    Disk,
    Sphere,
    Cylinder,
    Distant,
    Mesh,
    Dome,
    Unsized,
}

impl Family {
    /// The family of a light whose prim definition is `definition`, from its type
    /// (derived types follow their base, as the schema asks of renderer-specific lights;
    /// an unknown type its `fallbackPrimTypes` entry, as the definition has it) and
    /// MeshLightAPI on a Mesh.
    pub fn of(definition: &PrimDefinition<'_>) -> Family {
        let is = |base| definition.is_a(base);
        if is("Mesh") {
            return if definition.has_applied("MeshLightAPI") {
                Family::Mesh
            } else {
                Family::Unsized
            };
        }
        if is("RectLight") {
            Family::Rect
        } else if is("DiskLight") {
            Family::Disk
        } else if is("SphereLight") {
            Family::Sphere
        } else if is("CylinderLight") {
            Family::Cylinder
        } else if is("DistantLight") {
            Family::Distant
        } else if is("DomeLight") || is("DomeLight_1") || is("PortalLight") {
            Family::Dome
        } else {
            Family::Unsized
        }
    }

    /// The attributes holding the shape's size.
    pub fn size_attributes(self) -> &'static [&'static str] {
        match self {
            Family::Rect => &["inputs:width", "inputs:height"],
            Family::Disk | Family::Sphere => &["inputs:radius"],
            Family::Cylinder => &["inputs:length", "inputs:radius"],
            Family::Distant => &["inputs:angle"],
            Family::Mesh => &MESH_ATTRIBUTES,
            Family::Dome | Family::Unsized => &[],
        }
    }
}

/// LightAPI's inputs that enter the emission product.
pub const EMISSION_ATTRIBUTES: [&str; 6] = [
    "inputs:intensity",
    "inputs:exposure",
    "inputs:color",
    "inputs:enableColorTemperature",
    "inputs:colorTemperature",
    "inputs:normalize",
];

const MESH_ATTRIBUTES: [&str; 3] = ["points", "faceVertexCounts", "faceVertexIndices"];

/// One input of prim `id` at `time`: the authored value if `convert` accepts it, else
/// the fallback of `definition`, the prim's definition (None when neither converts).
pub fn input_at<T>(
    stage: &Stage<'_>,
    definition: &PrimDefinition<'_>,
    id: usize,
    name: &str,
    time: Time,
    convert: fn(&Value) -> Option<T>,
) -> Option<Input<T>> {
    let prim = &stage.prims[id];
    let reader = Reader {
        stage,
        prim,
        definition,
        time,
    };
    reader.input(name, convert)
}

/// A number for a message: four significant digits, exponent form outside
/// 0.001..1e6, `inf` / `nan` as such.
pub fn format_number(value: f64) -> String {
    use std::fmt::Write;
    if value.is_nan() {
        return "nan".to_string();
    }
    if value.is_infinite() || value == 0.0 {
        return format!("{value}");
    }
    // Written into one buffer and trimmed in place: messages format numbers by the
    // thousand, and format! grew a string from nothing, then trimming copied it.
    let mut text = String::with_capacity(24);
    let magnitude = value.abs();
    if (1e-3..1e6).contains(&magnitude) {
        let decimals = (3 - magnitude.log10().floor() as i32).max(0) as usize;
        if fixed_without_ties(value, decimals, &mut text) {
            return text;
        }
        let _ = write!(text, "{value:.decimals$}");
        let kept = trimmed_len(&text);
        text.truncate(kept);
    } else {
        let _ = write!(text, "{value:.3e}");
        if let Some(e) = text.find('e') {
            let kept = trimmed_len(&text[..e]);
            text.replace_range(kept..e, "");
        }
    }
    text
}

/// `{value:.decimals$}` without trailing zeros, written into `text` when the rounding
/// needs no exact arithmetic (false, nothing written, when it does). Rust's exact
/// formatting cost 1,000 instructions a number, and messages format them by the
/// thousand. `|value| * 10^decimals` is computed within half an ulp of the exact
/// product (10^decimals is exact, the product is below 10^7 so an ulp is below 2^-29),
/// so unless its fraction is that close to a half, its nearest integer is the correctly
/// rounded digits.
fn fixed_without_ties(value: f64, decimals: usize, text: &mut String) -> bool {
    const SCALES: [f64; 8] = [1.0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7];
    let Some(&scale) = SCALES.get(decimals) else {
        return false;
    };
    let scaled = value.abs() * scale;
    if scaled >= 1e7 || ((scaled - scaled.trunc()) - 0.5).abs() <= 1e-9 {
        return false;
    }
    let digits = scaled.round() as u64;
    let unit = 10u64.pow(decimals as u32);
    if value < 0.0 {
        text.push('-');
    }
    push_decimal(text, digits / unit, 1);
    let (mut fraction, mut width) = (digits % unit, decimals);
    if fraction != 0 {
        while fraction % 10 == 0 {
            fraction /= 10;
            width -= 1;
        }
        text.push('.');
        push_decimal(text, fraction, width);
    }
    true
}

/// `n` in decimal, zero-padded to at least `width` digits.
fn push_decimal(text: &mut String, mut n: u64, width: usize) {
    let mut digits = [b'0'; 20];
    let mut at = digits.len();
    while n > 0 || digits.len() - at < width {
        at -= 1;
        digits[at] = b'0' + (n % 10) as u8;
        n /= 10;
    }
    text.extend(digits[at..].iter().map(|&d| char::from(d)));
}

/// The length of a decimal without the trailing zeros of its fraction (and a point
/// left bare).
fn trimmed_len(digits: &str) -> usize {
    if digits.contains('.') {
        digits.trim_end_matches('0').trim_end_matches('.').len()
    } else {
        digits.len()
    }
}

/// Reads the inputs with their fallbacks from one prim definition at one time.
struct Reader<'s, 'a, 'r> {
    stage: &'s Stage<'a>,
    prim: &'s Prim<'a>,
    definition: &'s PrimDefinition<'r>,
    time: Time,
}

impl<'a> Reader<'_, 'a, '_> {
    /// The authored value if `convert` accepts it, else the fallback (if it converts).
    fn input<T>(&self, name: &str, convert: fn(&Value) -> Option<T>) -> Option<Input<T>> {
        let property = self.stage.property(self.prim, name);
        self.resolve(name, property.as_ref(), convert)
    }

    /// [`Self::input`] of an attribute already resolved (None: nothing authored).
    fn resolve<T>(
        &self,
        name: &str,
        property: Option<&ResolvedProperty<'a>>,
        convert: fn(&Value) -> Option<T>,
    ) -> Option<Input<T>> {
        self.resolve_with(property, convert, || self.definition.property(name))
    }

    /// [`Self::resolve`] with the input's definition, if any, from `defined`.
    fn resolve_with<'d, T>(
        &'d self,
        property: Option<&ResolvedProperty<'a>>,
        convert: fn(&Value) -> Option<T>,
        defined: impl FnOnce() -> Option<&'d PropertyDef<'d>>,
    ) -> Option<Input<T>> {
        if let Some(authored) = value_of(self.stage, self.prim, property, self.time)
            && let Some(value) = convert(&authored.value)
        {
            return Some(Input {
                value,
                source: Some(authored.source),
            });
        }
        fallback_of(defined()?, convert)
    }
}

/// The fallback `definition` gives input `name`, if `convert` accepts it: what an input
/// that nothing authors reads as.
pub fn fallback_input<T>(
    definition: &PrimDefinition<'_>,
    name: &str,
    convert: fn(&Value) -> Option<T>,
) -> Option<Input<T>> {
    fallback_of(definition.property(name)?, convert)
}

/// [`fallback_input`] of a property of the definition.
fn fallback_of<T>(
    property: &PropertyDef<'_>,
    convert: fn(&Value) -> Option<T>,
) -> Option<Input<T>> {
    Some(Input {
        value: convert(property.fallback()?)?,
        source: None,
    })
}

/// A [`Reader`] of a light whose [`InputSpecs`] are gathered.
struct LightReader<'s, 'a, 'r> {
    reader: Reader<'s, 'a, 'r>,
    specs: &'s InputSpecs<'a>,
    /// The positions of [`READ_NAMES`] in the definition's properties.
    defined: Cow<'s, [Option<u32>]>,
}

impl LightReader<'_, '_, '_> {
    fn input<T>(&self, read: Read, convert: fn(&Value) -> Option<T>) -> Option<Input<T>> {
        let definition = self.reader.definition;
        self.reader.resolve_with(self.specs.get(read), convert, || {
            Some(&definition.properties()[self.defined[read as usize]? as usize])
        })
    }

    /// A real input; with no authored value nor fallback, `otherwise`.
    fn real(&self, read: Read, otherwise: f64) -> Input<f64> {
        self.input(read, Value::as_f64).unwrap_or(Input {
            value: otherwise,
            source: None,
        })
    }

    fn size(&self, read: Read) -> Option<Input<f64>> {
        self.input(read, Value::as_f64)
    }
}

fn color3(value: &Value) -> Option<[f64; 3]> {
    match *value.as_vector()? {
        [r, g, b] => Some([r, g, b]),
        _ => None,
    }
}

fn points(value: &Value) -> Option<Vec<[f64; 3]>> {
    match value {
        Value::Array(items) => items.iter().map(color3).collect(),
        _ => None,
    }
}

fn ints(value: &Value) -> Option<Vec<i64>> {
    match value {
        Value::Array(items) => items
            .iter()
            .map(|v| match *v {
                Value::Int(i) => Some(i),
                Value::UInt(u) => i64::try_from(u).ok(),
                _ => None,
            })
            .collect(),
        _ => None,
    }
}

/// The emission inputs of light `id` at `time`. Missing fallbacks (a registry without
/// the schema) fall back to LightAPI's documented values, and a shape whose size
/// attributes have no fallback counts as unsized.
pub fn light_inputs(
    stage: &Stage<'_>,
    registry: &'static SchemaRegistry,
    id: usize,
    time: Time,
) -> LightInputs {
    let prim = &stage.prims[id];
    let definition = registry.definition(prim.schema_type, &prim.api_schemas);
    let light = LightSpecs {
        family: Family::of(&definition),
        inputs: &InputSpecs::of(prim),
        moving: match time {
            Time::Default => Vec::new(),
            Time::At(_) => moving_chain(stage, id),
        },
        sampled: 0,
        world: default_world(stage, id, &definition),
    };
    read_inputs(stage, registry, id, &definition, time, &light, None)
}

/// What every evaluation of one light reads alike: its family, its gathered input specs,
/// the [`moving_chain`] of its transform, which inputs have samples and its default-time
/// world transform.
struct LightSpecs<'s, 'a> {
    family: Family,
    /// Borrowed: moved in, the 14 resolved properties were a copy per light.
    inputs: &'s InputSpecs<'a>,
    moving: Vec<usize>,
    /// [`InputSpecs::sampled`]; read only when held inputs are given to [`read_inputs`]
    /// (a light evaluated at its numeric times).
    sampled: u16,
    /// [`default_world`]: every time's world when the moving chain is empty.
    world: Option<DMat4>,
}

/// The attributes [`read_inputs`] reads: LightAPI's emission inputs, every family's
/// size inputs and a mesh light's geometry; each name's position in [`READ_NAMES`].
#[derive(Clone, Copy)]
enum Read {
    Intensity,
    Exposure,
    Color,
    EnableColorTemperature,
    ColorTemperature,
    Normalize,
    Width,
    Height,
    Radius,
    Length,
    Angle,
    Points,
    FaceVertexCounts,
    FaceVertexIndices,
}

/// The names of [`Read`], in its order: the emission inputs, the size inputs, the mesh
/// geometry.
const READ_NAMES: [&str; 14] = {
    const SIZES: [&str; 5] = [
        "inputs:width",
        "inputs:height",
        "inputs:radius",
        "inputs:length",
        "inputs:angle",
    ];
    let mut names = [""; 14];
    let mut at = 0;
    while at < names.len() {
        names[at] = match at {
            0..6 => EMISSION_ATTRIBUTES[at],
            6..11 => SIZES[at - 6],
            _ => MESH_ATTRIBUTES[at - 11],
        };
        at += 1;
    }
    names
};

/// [`READ_NAMES`] at one address, for [`PrimDefinition::positions_of`] to find its
/// positions once per definition.
static READ_LIST: [&str; READ_NAMES.len()] = READ_NAMES;
// `InputSpecs::sampled` keeps a bit per read name.
const _: () = assert!(READ_NAMES.len() <= u16::BITS as usize);

/// The specs of a light's [`READ_NAMES`], gathered in one pass over its opinions'
/// properties: looked up name by name, at every time read, they were a third of the
/// reads' cost (a lookup scans a small prim's properties).
struct InputSpecs<'a>([Option<ResolvedProperty<'a>>; READ_NAMES.len()]);

impl<'a> InputSpecs<'a> {
    fn of(prim: &Prim<'a>) -> Self {
        let mut found: [Option<ResolvedProperty<'a>>; READ_NAMES.len()] = Default::default();
        for (opinion, o) in prim.opinions.iter().enumerate() {
            // A spec holds each name once, so each opinion adds at most one spec a name,
            // in opinion order (strongest first), as `Stage::property` finds them.
            for spec in &o.spec.properties {
                let Some(at) = read_position(spec.name()) else {
                    continue;
                };
                let item = (opinion, spec);
                match &mut found[at] {
                    None => {
                        found[at] = Some(ResolvedProperty {
                            specs: OpinionSpecs::One([item]),
                        })
                    }
                    Some(property) => match &mut property.specs {
                        OpinionSpecs::One([first]) => {
                            property.specs = OpinionSpecs::Many(vec![*first, item]);
                        }
                        OpinionSpecs::Many(items) => items.push(item),
                    },
                }
            }
        }
        InputSpecs(found)
    }

    /// The resolved property, if authored.
    fn get(&self, read: Read) -> Option<&ResolvedProperty<'a>> {
        self.0[read as usize].as_ref()
    }

    /// One bit per [`Read`] position: set when some spec of the input authors a time
    /// sample. An input whose bit is clear reads at every time what it reads at the
    /// default time.
    fn sampled(&self) -> u16 {
        let has_samples = |property: &ResolvedProperty<'_>| {
            (property.specs.iter()).any(|(_, spec)| spec.has_time_samples())
        };
        (self.0.iter().enumerate())
            .filter(|(_, property)| property.as_ref().is_some_and(has_samples))
            .fold(0, |bits, (at, _)| bits | 1 << at)
    }
}

/// `field` of the default-time inputs `held` when given, else `fresh()`.
fn held_or<T: Clone>(
    held: Option<&LightInputs>,
    field: impl FnOnce(&LightInputs) -> &T,
    fresh: impl FnOnce() -> T,
) -> T {
    match held {
        Some(inputs) => field(inputs).clone(),
        None => fresh(),
    }
}

/// The position of `name` in [`READ_NAMES`]. One byte picks the candidates and one
/// comparison confirms: most authored names are not read, and comparing each with every
/// name of the list cost as much as the lookups it replaces.
fn read_position(name: &str) -> Option<usize> {
    let candidates: &[usize] = match name.as_bytes() {
        [b'i', b'n', b'p', b'u', b't', b's', b':', first, ..] => match first {
            b'i' => &[0],
            b'e' => &[1, 3],
            b'c' => &[2, 4],
            b'n' => &[5],
            b'w' => &[6],
            b'h' => &[7],
            b'r' => &[8],
            b'l' => &[9],
            b'a' => &[10],
            _ => &[],
        },
        [b'p', ..] => &[11],
        [b'f', ..] => &[12, 13],
        _ => &[],
    };
    candidates
        .iter()
        .copied()
        .find(|&at| READ_NAMES[at] == name)
}

/// [`light_inputs`] with the prim's definition already looked up, and its specs gathered
/// (its moving chain needed only at a numeric time). `at_default`, given at a numeric
/// time, are the default-time inputs: those no spec samples are taken from them, not read
/// again (a light whose intensity alone is animated reads only its intensity).
fn read_inputs<'a>(
    stage: &Stage<'a>,
    registry: &'static SchemaRegistry,
    id: usize,
    definition: &PrimDefinition<'_>,
    time: Time,
    light: &LightSpecs<'_, 'a>,
    at_default: Option<&LightInputs>,
) -> LightInputs {
    let family = light.family;
    let unsampled = |at: usize| light.sampled & (1 << at) == 0;
    let held = |read: Read| at_default.filter(|_| unsampled(read as usize));
    let prim = &stage.prims[id];
    let reader = LightReader {
        reader: Reader {
            stage,
            prim,
            definition,
            time,
        },
        specs: light.inputs,
        defined: definition.positions_of(&READ_LIST),
    };
    let neutral = EmissionInputs::new(LightShape::Unsized);
    let normalize = held_or(
        held(Read::Normalize),
        |d| &d.normalize,
        || {
            reader
                .input(Read::Normalize, Value::as_bool)
                .unwrap_or(Input {
                    value: neutral.normalize,
                    source: None,
                })
        },
    );
    // The shape is read from its size inputs (a mesh's from normalize and its geometry).
    let shape_held = at_default.filter(|_| {
        let mut size_reads = family
            .size_attributes()
            .iter()
            .map(|name| read_position(name));
        size_reads.all(|at| at.is_some_and(unsampled))
            && (family != Family::Mesh || unsampled(Read::Normalize as usize))
    });
    let shape = held_or(
        shape_held,
        |d| &d.shape,
        || {
            match family {
                Family::Rect => reader
                    .size(Read::Width)
                    .zip(reader.size(Read::Height))
                    .map(|(width, height)| ShapeInputs::Rect { width, height }),
                Family::Disk => reader
                    .size(Read::Radius)
                    .map(|radius| ShapeInputs::Disk { radius }),
                Family::Sphere => reader
                    .size(Read::Radius)
                    .map(|radius| ShapeInputs::Sphere { radius }),
                Family::Cylinder => reader
                    .size(Read::Length)
                    .zip(reader.size(Read::Radius))
                    .map(|(length, radius)| ShapeInputs::Cylinder { length, radius }),
                Family::Distant => reader
                    .size(Read::Angle)
                    .map(|angle| ShapeInputs::Distant { angle }),
                Family::Mesh => Some(ShapeInputs::Mesh(normalize.value.then(|| {
                    // Mesh has no fallback geometry: unauthored arrays are empty.
                    MeshInputs {
                        points: reader.input(Read::Points, points).unwrap_or_default(),
                        face_vertex_counts: reader
                            .input(Read::FaceVertexCounts, ints)
                            .unwrap_or_default(),
                        face_vertex_indices: reader
                            .input(Read::FaceVertexIndices, ints)
                            .unwrap_or_default(),
                    }
                }))),
                Family::Dome => Some(ShapeInputs::DomeFamily),
                Family::Unsized => Some(ShapeInputs::Unsized),
            }
            .unwrap_or(ShapeInputs::Unsized)
        },
    );
    LightInputs {
        time,
        intensity: held_or(
            held(Read::Intensity),
            |d| &d.intensity,
            || reader.real(Read::Intensity, neutral.intensity),
        ),
        exposure: held_or(
            held(Read::Exposure),
            |d| &d.exposure,
            || reader.real(Read::Exposure, neutral.exposure),
        ),
        color: held_or(
            held(Read::Color),
            |d| &d.color,
            || {
                reader.input(Read::Color, color3).unwrap_or(Input {
                    value: neutral.color,
                    source: None,
                })
            },
        ),
        enable_color_temperature: held_or(
            held(Read::EnableColorTemperature),
            |d| &d.enable_color_temperature,
            || {
                reader
                    .input(Read::EnableColorTemperature, Value::as_bool)
                    .unwrap_or(Input {
                        value: neutral.enable_color_temperature,
                        source: None,
                    })
            },
        ),
        color_temperature: held_or(
            held(Read::ColorTemperature),
            |d| &d.color_temperature,
            || reader.real(Read::ColorTemperature, neutral.color_temperature),
        ),
        normalize,
        shape,
        world: world_at(stage, registry, time, light),
    }
}

/// Computes the stage's shared transform facts that light `id`'s evaluations read (its
/// default-time world transform and its transform's sample times), whose definition is
/// `definition`. A group of lights asks for these before any of them is evaluated, so the
/// transform code and the emission code do not evict each other from the instruction
/// cache at every light. The sample times are cached in the stage and the ancestors'
/// worlds too; the light's own world is returned for [`evaluations_with_world`] (None:
/// the light is not Xformable).
pub fn prepare_transforms(
    stage: &Stage<'_>,
    id: usize,
    definition: &PrimDefinition<'_>,
) -> Option<DMat4> {
    stage.transform_sample_times(id);
    default_world(stage, id, definition)
}

/// Prim `id`'s default-time world transform (None: not Xformable), asked the one way
/// both the evaluations and their preparation ask.
#[inline(always)]
fn default_world(stage: &Stage<'_>, id: usize, definition: &PrimDefinition<'_>) -> Option<DMat4> {
    stage.world_transform_if(id, definition.is_a("Xformable"))
}

/// `ComputeLocalToWorldTransform(time)` of the light `light` describes; identity for a
/// prim that is not Xformable.
fn world_at(
    stage: &Stage<'_>,
    registry: &'static SchemaRegistry,
    time: Time,
    light: &LightSpecs<'_, '_>,
) -> DMat4 {
    let Some(default) = light.world else {
        return DMat4::IDENTITY;
    };
    match time {
        Time::Default => default,
        Time::At(_) => moving_world(stage, registry, time, &light.moving, default),
    }
}

/// Prim `id` and its ancestors up to the highest whose own transform authors a time
/// sample ([`authors_transform_samples`]), the prim first; empty when none does. Above
/// that prim every transform is the same at all times.
fn moving_chain(stage: &Stage<'_>, id: usize) -> Vec<usize> {
    let mut chain: Vec<usize> =
        std::iter::successors(Some(id), |&at| stage.prims[at].parent).collect();
    let top = chain
        .iter()
        .rposition(|&at| authors_transform_samples(stage, &stage.prims[at]));
    chain.truncate(top.map_or(0, |top| top + 1));
    chain
}

/// [`world_at`] at a numeric time of a prim whose [`moving_chain`] is `moving` and whose
/// default-time world is `default` (every time's when the chain is empty).
fn moving_world(
    stage: &Stage<'_>,
    registry: &'static SchemaRegistry,
    time: Time,
    moving: &[usize],
    default: DMat4,
) -> DMat4 {
    // Start from the cached default-time world above the moving chain, and evaluate at
    // `time` only the chain's prims.
    let Some(&top) = moving.last() else {
        return default;
    };
    let mut world =
        (stage.prims[top].parent).map_or(DMat4::IDENTITY, |parent| stage.local_to_world(parent));
    for &at in moving.iter().rev() {
        let prim = &stage.prims[at];
        let local = if registry.prim_is_a(prim.schema_type, "Xformable") {
            stage.local_transform(xform_op_order(stage, prim).0.as_ref(), |name: &str| {
                value_in_place(stage, prim, name, time)
            })
        } else {
            LocalTransform::IDENTITY
        };
        world = world_transform(&local, world);
    }
    world
}

/// The resolved `xformOpOrder`; [`OpOrder::entries`] borrows its names. It is read at
/// the default time for every time, as usd-core reads it (`UsdGeomXformable` gets the
/// uniform order at `UsdTimeCode::Default()`): time samples authored on it are ignored.
pub fn xform_op_order<'a>(stage: &Stage<'a>, prim: &Prim<'a>) -> OpOrder<'a> {
    OpOrder(value_in_place(stage, prim, "xformOpOrder", Time::Default))
}

/// A resolved `xformOpOrder` value, borrowed from its layer where it holds it. Its
/// entries are borrowed from it: a `String` per entry was an allocation per op of every
/// prim whose transform is read at a time.
pub struct OpOrder<'a>(Option<Cow<'a, Value>>);

impl OpOrder<'_> {
    /// The entries (none when unauthored or not a token array).
    pub fn entries(&self) -> Vec<&str> {
        match self.0.as_deref() {
            Some(Value::Array(items)) => items.iter().filter_map(Value::as_str).collect(),
            _ => Vec::new(),
        }
    }
}

/// Whether some spec of an attribute the prim's `xformOpOrder` names authors a time
/// sample. With none the prim's local transform is the same at every time: every time
/// reads the one order, and each op its default. A light whose intensity alone is
/// animated is not moved by it.
fn authors_transform_samples(stage: &Stage<'_>, prim: &Prim<'_>) -> bool {
    authors_time_samples(prim)
        && any_transform_attribute(stage, prim, |name| has_time_samples(prim, name))
}

/// Whether `test` holds for an attribute the prim's `xformOpOrder` names (in its order,
/// stopping at the first that passes).
fn any_transform_attribute(
    stage: &Stage<'_>,
    prim: &Prim<'_>,
    mut test: impl FnMut(&str) -> bool,
) -> bool {
    xform_op_order(stage, prim)
        .entries()
        .into_iter()
        .any(|entry| {
            test(
                entry
                    .strip_prefix(crate::facts::xform::INVERT_PREFIX)
                    .unwrap_or(entry),
            )
        })
}

/// Whether any spec of the prim authors a time sample: most prims author none, and then
/// no attribute of theirs has sample times to look up one name at a time.
fn authors_time_samples(prim: &Prim<'_>) -> bool {
    prim.opinions
        .iter()
        .any(|opinion| (opinion.spec.properties.iter()).any(PropertySpec::has_time_samples))
}

/// The union of the stage times of every sample that feeds light `id`'s emission (its
/// `family` decides the size attributes; `specs` are its gathered input specs), sorted,
/// without duplicates. The inputs' times come from the gathered specs: looked up name by
/// name, each scanned the light's properties again.
fn evaluation_times(
    stage: &Stage<'_>,
    id: usize,
    family: Family,
    specs: &InputSpecs<'_>,
) -> Vec<f64> {
    let prim = &stage.prims[id];
    let mut times = Vec::new();
    if authors_time_samples(prim) {
        for name in EMISSION_ATTRIBUTES.iter().chain(family.size_attributes()) {
            let read = read_position(name).and_then(|at| specs.0[at].as_ref());
            extend_sample_times(&mut times, prim, read);
        }
    }
    times.extend_from_slice(stage.transform_sample_times(id));
    times.retain(|t| t.is_finite());
    times.sort_by(f64::total_cmp);
    times.dedup();
    times
}

/// The stage times of the samples of a prim's own transform: those of the ops its
/// `xformOpOrder` names (the order's own samples are ignored, as usd-core's
/// `UsdGeomXformable::GetTimeSamples` ignores them), finite, sorted, without duplicates;
/// empty for a prim that is not Xformable.
pub fn own_transform_sample_times(
    stage: &Stage<'_>,
    registry: &'static SchemaRegistry,
    prim: &Prim<'_>,
) -> Vec<f64> {
    let mut times = Vec::new();
    if authors_time_samples(prim) && registry.prim_is_a(prim.schema_type, "Xformable") {
        // Every attribute is visited: the test never passes.
        any_transform_attribute(stage, prim, |name| {
            times.extend(sample_times(stage, prim, name));
            false
        });
    }
    times.retain(|t| t.is_finite());
    times.sort_by(f64::total_cmp);
    times.dedup();
    times
}

/// A light's inputs and emission at one time.
#[derive(Clone, Debug)]
pub struct Evaluation {
    pub inputs: LightInputs,
    pub emission: Result<Emission, MeshError>,
}

impl Evaluation {
    /// The numbers a diagnostic about this evaluation carries (`Diagnostic::data`):
    /// time, rgb, log2 per channel, size factor and method, each factor's log2, and
    /// the factor the diagnostic blames. Non-finite numbers as "inf" / "nan".
    pub fn data(&self, blamed: Option<Factor>) -> serde_json::Value {
        let number = crate::dump::number;
        let time = self.inputs.time.stage_time();
        let blamed = blamed.map(Factor::attribute);
        match &self.emission {
            Ok(emission) => serde_json::json!({
                "time": time,
                "factor": blamed,
                "rgb": emission.rgb.map(number),
                "log2": emission.log2.map(number),
                "sizeFactor": number(emission.size_factor),
                "method": emission.method,
                "factorsLog2": {
                    "intensity": number(emission.factors.intensity),
                    "exposure": number(emission.factors.exposure),
                    "color": emission.factors.color.map(number),
                    "colorTemperature": emission.factors.blackbody.map(number),
                    "sizeFactor": number(emission.factors.size_factor),
                },
            }),
            Err(error) => serde_json::json!({
                "time": time,
                "factor": blamed,
                "error": error.to_string(),
            }),
        }
    }
}

/// log2 of one factor's contribution to channel `channel` of the product (the size
/// factor's negated, since it divides).
pub fn contribution(emission: &Emission, factor: Factor, channel: usize) -> f64 {
    let factors = &emission.factors;
    match factor {
        Factor::Intensity => factors.intensity,
        Factor::Exposure => factors.exposure,
        Factor::Color => factors.color[channel],
        Factor::ColorTemperature => factors.blackbody[channel],
        Factor::SizeFactor => -factors.size_factor,
    }
}

/// A factor as messages name it: the attribute, or the size factor with its value.
pub fn describe_factor(factor: Factor, emission: &Emission) -> String {
    match factor {
        Factor::SizeFactor => format!(
            "the size factor {} (`inputs:normalize`)",
            format_number(emission.size_factor)
        ),
        other => format!("`{}`", other.attribute()),
    }
}

/// The attribute a diagnostic about `factor` names (`inputs:normalize` for the size).
pub fn factor_property(factor: Factor) -> &'static str {
    match factor {
        Factor::SizeFactor => "inputs:normalize",
        other => other.attribute(),
    }
}

/// The light's emission at `time`.
pub fn evaluate(
    stage: &Stage<'_>,
    registry: &'static SchemaRegistry,
    id: usize,
    time: Time,
) -> Evaluation {
    let inputs = light_inputs(stage, registry, id, time);
    let emission = inputs.emission();
    Evaluation { inputs, emission }
}

/// The light's emission at the default time, then at each of [`evaluation_times`];
/// `definition` is the light's prim definition and `family` its [`Family::of`].
pub fn evaluations(
    stage: &Stage<'_>,
    registry: &'static SchemaRegistry,
    id: usize,
    definition: &PrimDefinition<'_>,
    family: Family,
) -> Vec<Evaluation> {
    let world = default_world(stage, id, definition);
    evaluations_with_world(stage, registry, id, definition, family, world)
}

/// [`evaluations`] of a light whose default-time world transform [`prepare_transforms`]
/// gave (`world`; None when the light is not Xformable).
pub fn evaluations_with_world(
    stage: &Stage<'_>,
    registry: &'static SchemaRegistry,
    id: usize,
    definition: &PrimDefinition<'_>,
    family: Family,
    world: Option<DMat4>,
) -> Vec<Evaluation> {
    let prim = &stage.prims[id];
    let specs = InputSpecs::of(prim);
    let times = evaluation_times(stage, id, family, &specs);
    // Found once for all the times (most lights have none).
    let (moving, sampled) = if times.is_empty() {
        (Vec::new(), 0)
    } else {
        (moving_chain(stage, id), specs.sampled())
    };
    let light = LightSpecs {
        family,
        inputs: &specs,
        moving,
        sampled,
        world,
    };
    let evaluate = |time: Time, at_default: Option<&LightInputs>| {
        let inputs = read_inputs(stage, registry, id, definition, time, &light, at_default);
        let emission = inputs.emission();
        Evaluation { inputs, emission }
    };
    let mut evaluations = Vec::with_capacity(1 + times.len());
    evaluations.push(evaluate(Time::Default, None));
    for t in times {
        let evaluation = evaluate(Time::At(t), Some(&evaluations[0].inputs));
        evaluations.push(evaluation);
    }
    evaluations
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_scene::Scene;
    use crate::value::Precision;

    /// The gathered specs are those `Stage::property` finds, opinion by opinion, on a
    /// light whose opinions author different inputs (and names no input read shares).
    #[test]
    fn gathered_input_specs_are_the_looked_up_ones() {
        let scene = Scene::new(
            "input-specs",
            &[
                (
                    "lib.usda",
                    "#usda 1.0\ndef RectLight \"L\" {\n float inputs:width = 2\n float inputs:intensity = 3\n color3f inputs:color = (1, 0, 0)\n float inputs:i = 1\n}\n",
                ),
                (
                    "root.usda",
                    "#usda 1.0\ndef RectLight \"L\" (references = @./lib.usda@</L>) {\n float inputs:intensity = 5\n float inputs:height = 4\n float inputs:colorTemperatureX = 1\n}\n",
                ),
            ],
        );
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        let prim = &stage.prims[stage.prim_id("/L").unwrap()];
        assert_eq!(prim.opinions.len(), 2);
        let specs = InputSpecs::of(prim);
        let key = |property: Option<&ResolvedProperty<'_>>| -> Vec<(usize, *const PropertySpec)> {
            property.map_or(Vec::new(), |p| {
                p.specs.iter().map(|&(o, s)| (o, s as *const _)).collect()
            })
        };
        let mut authored = 0;
        for (at, name) in READ_NAMES.iter().enumerate() {
            assert_eq!(read_position(name), Some(at));
            let gathered = specs.0[at].as_ref();
            let looked_up = stage.property(prim, name);
            assert_eq!(key(gathered), key(looked_up.as_ref()), "{name}");
            authored += usize::from(gathered.is_some());
        }
        assert_eq!(authored, 4);
        assert_eq!(key(specs.0[Read::Intensity as usize].as_ref()).len(), 2);
        for other in [
            "inputs:i",
            "inputs:colorTemperatureX",
            "inputs:",
            "p",
            "",
            "xformOpOrder",
        ] {
            assert_eq!(read_position(other), None, "{other}");
        }
    }

    /// The evaluation times read from the gathered specs are the union of every input's
    /// [`sample_times`] looked up by name: a sublayer's offset maps its samples, a
    /// stronger default hides weaker samples, a stronger relationship hides a weaker
    /// attribute's, and an input of another family adds nothing.
    #[test]
    fn evaluation_times_from_gathered_specs_are_those_looked_up() {
        let scene = Scene::new(
            "evaluation-times",
            &[
                (
                    "anim.usda",
                    "#usda 1.0\ndef RectLight \"L\" {\n float inputs:intensity.timeSamples = { 0: 1, 10: 2 }\n float inputs:exposure.timeSamples = { 1: 0, 2: 1 }\n float inputs:width.timeSamples = { 5: 1 }\n float inputs:colorTemperature.timeSamples = { 4: 6500 }\n float inputs:radius.timeSamples = { 9: 1 }\n}\n",
                ),
                (
                    "root.usda",
                    "#usda 1.0\n(\n subLayers = [@./anim.usda@ (offset = 100; scale = 2)]\n)\nover \"L\" {\n float inputs:exposure = 0\n rel inputs:colorTemperature\n float inputs:height.timeSamples = { 7: 3 }\n}\n",
                ),
            ],
        );
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        let id = stage.prim_id("/L").unwrap();
        let prim = &stage.prims[id];
        let names = EMISSION_ATTRIBUTES
            .iter()
            .chain(Family::Rect.size_attributes());
        let mut looked_up: Vec<f64> = names
            .flat_map(|name| sample_times(&stage, prim, name))
            .collect();
        looked_up.sort_by(f64::total_cmp);
        looked_up.dedup();
        assert_eq!(looked_up, [7.0, 100.0, 110.0, 120.0]);
        let gathered = evaluation_times(&stage, id, Family::Rect, &InputSpecs::of(prim));
        assert_eq!(gathered, looked_up);
    }

    /// A light's world transform at a time, starting above its moving chain, is the one
    /// evaluated over its whole ancestor chain at that time: for a light whose intensity
    /// alone is animated (no chain), one under an animated parent, one whose inverted
    /// pivot alone is animated, one whose order alone has samples (ignored), and one that
    /// animates an attribute its order does not name.
    #[test]
    fn a_moving_chain_gives_the_whole_chains_world() {
        let light = |name: &str, body: &str| {
            format!(
                " def SphereLight \"{name}\" {{\n float inputs:intensity.timeSamples = {{ 1: 1, 3: 2 }}\n{body} }}\n"
            )
        };
        let spin = " float xformOp:rotateZ = 30\n";
        let layer = [
            "#usda 1.0\ndef Xform \"Still\" {\n double3 xformOp:translate = (1, 2, 3)\n uniform token[] xformOpOrder = [\"xformOp:translate\"]\n".to_string(),
            light("Intensity", &format!("{spin} uniform token[] xformOpOrder = [\"xformOp:rotateZ\"]\n")),
            light("Pivot", &format!("{spin} float3 xformOp:translate:pivot.timeSamples = {{ 2: (1, 0, 0), 4: (0, 5, 0) }}\n uniform token[] xformOpOrder = [\"xformOp:rotateZ\", \"!invert!xformOp:translate:pivot\"]\n")),
            light("Order", &format!("{spin} float xformOp:rotateX = 45\n uniform token[] xformOpOrder.timeSamples = {{ 2: [\"xformOp:rotateZ\"], 4: [\"xformOp:rotateX\"] }}\n")),
            light("Unnamed", &format!("{spin} double3 xformOp:translate.timeSamples = {{ 2: (9, 9, 9) }}\n uniform token[] xformOpOrder = [\"xformOp:rotateZ\"]\n")),
            "}\ndef Xform \"Moving\" {\n double3 xformOp:translate.timeSamples = { 1: (0, 0, 0), 5: (4, 0, 0) }\n uniform token[] xformOpOrder = [\"xformOp:translate\"]\n".to_string(),
            light("Child", &format!("{spin} uniform token[] xformOpOrder = [\"xformOp:rotateZ\"]\n")),
            "}\n".to_string(),
        ]
        .concat();
        let scene = Scene::new("moving-chain", &[("root.usda", &layer)]);
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        let registry = SchemaRegistry::get();
        let cases = [
            ("/Still/Intensity", 0),
            ("/Still/Pivot", 1),
            ("/Still/Order", 0),
            ("/Still/Unnamed", 0),
            ("/Moving/Child", 2),
        ];
        for (path, length) in cases {
            let id = stage.prim_id(path).unwrap();
            let moving = moving_chain(&stage, id);
            assert_eq!(moving.len(), length, "{path}");
            let whole: Vec<usize> =
                std::iter::successors(Some(id), |&at| stage.prims[at].parent).collect();
            for t in [0.0, 1.0, 2.0, 2.5, 3.0, 4.0, 6.0] {
                let time = Time::At(t);
                let default = stage.world_transform(id).unwrap();
                let from_moving = moving_world(&stage, registry, time, &moving, default);
                let from_whole = moving_world(&stage, registry, time, &whole, default);
                assert_eq!(from_moving, from_whole, "{path} at {t}");
                assert_eq!(light_inputs(&stage, registry, id, time).world, from_whole);
            }
        }
        // The animated parts do move the lights that have them.
        let world = |path: &str, t: f64| {
            let id = stage.prim_id(path).unwrap();
            light_inputs(&stage, registry, id, Time::At(t)).world
        };
        assert_ne!(world("/Still/Pivot", 2.0), world("/Still/Pivot", 4.0));
        // usd-core reads the order at the default time only: its samples move nothing.
        assert_eq!(world("/Still/Order", 2.0), world("/Still/Order", 4.0));
        assert_ne!(world("/Moving/Child", 1.0), world("/Moving/Child", 5.0));
        assert_eq!(world("/Still/Unnamed", 1.0), world("/Still/Unnamed", 3.0));
    }

    /// The evaluations at sample times, which take the inputs no spec samples from the
    /// default time's, read what each input read alone at that time gives: with an
    /// animated intensity, a sampled size, a weaker spec's samples under a stronger
    /// default, and a mesh light whose animated normalize turns its geometry on.
    #[test]
    fn held_inputs_are_those_read_at_their_time() {
        let scene = Scene::new(
            "held-inputs",
            &[
                (
                    "lib.usda",
                    "#usda 1.0\ndef RectLight \"R\" {\n float inputs:exposure.timeSamples = { 3: 1, 4: 2 }\n}\n",
                ),
                (
                    "root.usda",
                    "#usda 1.0\ndef RectLight \"R\" (references = @./lib.usda@</R>) {\n float inputs:intensity.timeSamples = { 1: 2, 2: 8 }\n float inputs:exposure = 0.5\n color3f inputs:color = (1, 0.5, 0.25)\n float inputs:width.timeSamples = { 1.5: 3, 2: 4 }\n float inputs:height = 2\n bool inputs:normalize = 1\n}\ndef Mesh \"M\" (prepend apiSchemas = [\"MeshLightAPI\"]) {\n bool inputs:normalize.timeSamples = { 1: 0, 2: 1 }\n float inputs:intensity = 3\n point3f[] points = [(0, 0, 0), (2, 0, 0), (0, 2, 0)]\n int[] faceVertexCounts = [3]\n int[] faceVertexIndices = [0, 1, 2]\n}\n",
                ),
            ],
        );
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        let registry = SchemaRegistry::get();
        for (path, times) in [("/R", 4), ("/M", 3)] {
            let id = stage.prim_id(path).unwrap();
            let prim = &stage.prims[id];
            let definition = registry.definition(prim.schema_type, &prim.api_schemas);
            let evaluated = evaluations(&stage, registry, id, &definition, Family::of(&definition));
            assert_eq!(evaluated.len(), times, "{path}");
            for evaluation in &evaluated {
                let time = evaluation.inputs.time;
                let alone = light_inputs(&stage, registry, id, time);
                assert_eq!(evaluation.inputs, alone, "{path} at {time:?}");
            }
        }
    }

    /// At the default time the strongest spec with a default answers: a stronger spec
    /// of samples alone is passed over, a block answers None, and a stronger
    /// relationship of the name hides every weaker attribute.
    #[test]
    fn the_default_is_the_strongest_specs_with_a_default() {
        let scene = Scene::new(
            "default-of",
            &[
                (
                    "lib.usda",
                    "#usda 1.0\ndef SphereLight \"L\" {\n float inputs:intensity = 2\n float inputs:exposure = 3\n float inputs:radius = 4\n float inputs:width = 5\n}\n",
                ),
                (
                    "root.usda",
                    "#usda 1.0\ndef SphereLight \"L\" (references = @./lib.usda@</L>) {\n float inputs:intensity.timeSamples = { 1: 7 }\n float inputs:exposure = None\n rel inputs:radius\n float inputs:width = 6\n}\n",
                ),
            ],
        );
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        let prim = &stage.prims[stage.prim_id("/L").unwrap()];
        let default = |name: &str| {
            value_at(&stage, prim, name, Time::Default).map(|a| (a.value.as_f64(), a.source.layer))
        };
        let (lib, root_layer) = (prim.opinions[1].layer, prim.opinions[0].layer);
        assert_eq!(default("inputs:intensity"), Some((Some(2.0), lib)));
        assert_eq!(default("inputs:exposure"), None);
        assert_eq!(default("inputs:radius"), None);
        assert_eq!(default("inputs:width"), Some((Some(6.0), root_layer)));
        assert_eq!(default("inputs:height"), None);
        let sampled = value_at(&stage, prim, "inputs:intensity", Time::At(1.0));
        assert_eq!(sampled.map(|a| a.value.as_f64()), Some(Some(7.0)));
    }

    /// A prim of a type this build does not know, defined as a SphereLight through
    /// `fallbackPrimTypes`, is a sphere light, as usd-core's `IsA` says: the family
    /// follows the definition the rules see, and the size factor is the sphere's.
    #[test]
    fn a_fallback_typed_light_has_its_fallback_family() {
        let light = |ty: &str, name: &str| {
            format!(
                "def {ty} \"{name}\" {{\n float inputs:radius = 2\n bool inputs:normalize = 1\n}}\n"
            )
        };
        let layer = format!(
            "#usda 1.0\n(\n fallbackPrimTypes = {{\n  token[] FancyLight = [\"SphereLight\"]\n }}\n)\n{}{}",
            light("FancyLight", "Fancy"),
            light("SphereLight", "Plain")
        );
        let scene = Scene::new("fallback-family", &[("root.usda", &layer)]);
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        let registry = SchemaRegistry::get();
        let size_factor = |path: &str| {
            let id = stage.prim_id(path).unwrap();
            let prim = &stage.prims[id];
            let definition = registry.definition(prim.schema_type, &prim.api_schemas);
            assert_eq!(Family::of(&definition), Family::Sphere, "{path}");
            let emission = evaluate(&stage, registry, id, Time::Default).emission;
            emission.unwrap().size_factor
        };
        let plain = size_factor("/Plain");
        assert!(plain > 1.0);
        assert_eq!(size_factor("/Fancy"), plain);
    }

    #[test]
    fn numbers_read_well_in_messages() {
        assert_eq!(format_number(30.0), "30");
        assert_eq!(format_number(0.5), "0.5");
        assert_eq!(format_number(std::f64::consts::PI * 1e12), "3.142e12");
        assert_eq!(format_number(1e30), "1e30");
        assert_eq!(format_number(-2.5e-9), "-2.5e-9");
        assert_eq!(format_number(123456.7), "123457");
        assert_eq!(format_number(0.0), "0");
        assert_eq!(format_number(f64::NEG_INFINITY), "-inf");
        assert_eq!(format_number(f64::NAN), "nan");
        assert_eq!(format_number(1.5e-7), "1.5e-7");
        assert_eq!(format_number(2e6), "2e6");
        assert_eq!(format_number(1000.0), "1000");
        assert_eq!(format_number(0.00125), "0.00125");
    }

    #[test]
    fn fixed_numbers_round_like_exact_formatting() {
        // The exact formatting the fast path stands in for.
        let exact = |value: f64| {
            let decimals = (3 - value.abs().log10().floor() as i32).max(0) as usize;
            let text = format!("{value:.decimals$}");
            text[..trimmed_len(&text)].to_string()
        };
        // Exact halves (ties to even), values a hair either side of a half, decades'
        // edges, and a spread of pseudo-random values over every decade of the range.
        let mut values = vec![
            1234.5, 1235.5, 0.0625, 0.03125, 2.5, 999.95, 0.0012345, 9999.5, 0.99996, 999_999.5,
            0.001, 0.00999999, 99.995, 1.0005,
        ];
        values.extend(
            [1234.5f64, 2.5, 0.0625]
                .iter()
                .flat_map(|&v| [v.next_up(), v.next_down(), v.next_up().next_up()]),
        );
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..200_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let unit = (state >> 11) as f64 / (1u64 << 53) as f64;
            values.push(10f64.powf(unit * 9.0 - 3.0));
        }
        for value in values.into_iter().filter(|v| (1e-3..1e6).contains(v)) {
            for signed in [value, -value] {
                assert_eq!(format_number(signed), exact(signed), "{signed:e}");
            }
        }
    }

    #[test]
    fn lerp_rounds_like_gf() {
        let a = Value::Real(1.0, Precision::Float);
        let b = Value::Real(2.0, Precision::Float);
        assert_eq!(
            lerp(&a, &b, 0.1),
            Some(Value::Real(1.100000023841858, Precision::Float))
        );
        let held = lerp(&Value::Bool(true), &Value::Bool(false), 0.5);
        assert_eq!(held, None);
        let short = Value::Array(vec![a.clone()].into());
        let long = Value::Array(vec![a.clone(), b.clone()].into());
        assert_eq!(lerp(&short, &long, 0.5), None);
        // Non-finite samples stay non-finite; inf against -inf is nan.
        let inf = Value::Real(f64::INFINITY, Precision::Float);
        let minus_inf = Value::Real(f64::NEG_INFINITY, Precision::Float);
        assert_eq!(lerp(&inf, &a, 0.5), Some(inf.clone()));
        assert!(matches!(lerp(&inf, &minus_inf, 0.5), Some(Value::Real(v, _)) if v.is_nan()));
        let nan = Value::Real(f64::NAN, Precision::Float);
        assert!(matches!(lerp(&nan, &a, 0.5), Some(Value::Real(v, _)) if v.is_nan()));
    }
}
