//! Facts several light rules share: which prims are in the rendered scene, UsdShade
//! connectability, material bindings, materialSyncMode, and where an entry of a list
//! (an `apiSchemas` item, a relationship target) was authored.

use crate::compose::{LayerId, Prim};
use crate::facts::ies_profiles::{IES_FILE, IesFile, ies_file};
use crate::facts::light_emission::{Input, Source, Time, fallback_input, input_at, sample_times};
use crate::lint::{Context, Light};
use crate::source::Span;
use crate::usda::model::{AuthoredValue, FieldValue, ListOpKind, PropertyKind, PropertySpec};
use crate::value::Value;

/// The values a spec authors: its default and its samples, as read (a large array
/// not yet parsed is [`AuthoredValue::Deferred`]).
pub fn authored_slots(spec: &PropertySpec) -> impl Iterator<Item = &AuthoredValue> {
    let default = match &spec.kind {
        PropertyKind::Attribute { default, .. } => default.as_ref(),
        PropertyKind::Relationship { .. } => None,
    };
    let samples = spec.time_samples().map_or(&[][..], |s| &s.value[..]);
    default
        .into_iter()
        .chain(samples.iter().map(|s| &s.value.value))
}

/// Whether the prim is a light filter (`UsdPrim::IsA<UsdLuxLightFilter>`: its type after
/// `fallbackPrimTypes`, as in every type test below).
pub fn is_light_filter(ctx: &Context, id: usize) -> bool {
    ctx.is_a(id, "LightFilter")
}

/// A light whose type is one of UsdLux's own light types (RectLight, DomeLight...):
/// its emission is intrinsic, no material is read.
pub fn is_intrinsic_light(ctx: &Context, id: usize) -> bool {
    ctx.is_a(id, "BoundableLightBase") || ctx.is_a(id, "NonboundableLightBase")
}

/// A light that emits from geometry (a Mesh, Volume or other Gprim with LightAPI,
/// MeshLightAPI or VolumeLightAPI): the lights light:materialSyncMode is about. An
/// Xform with MeshLightAPI has no surface, so no material to sync with.
pub fn is_geometry_light(ctx: &Context, id: usize) -> bool {
    ctx.has_applied(id, "LightAPI") && ctx.is_a(id, "Gprim")
}

/// How `UsdShadeConnectableAPI` sees a prim: connectable or not, and if so whether it
/// is a container (NodeGraph, Material, lights, light filters) or not (Shader).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Connectable {
    No,
    Container,
    NonContainer,
}

/// usd-core 26.11's behavior lookup, restated from experiments with its Python API:
/// the prim type's behavior (Shader: not a container; NodeGraph and its Material,
/// LightFilter: containers) unless an authored `LightAPI` entry overrides it (a
/// container); a type without one falls back to the applied schemas, where only
/// LightAPI (also built into MeshLightAPI, VolumeLightAPI and the light types)
/// provides one. So a Shader with MeshLightAPI stays a non-container Shader.
pub fn connectable(ctx: &Context, id: usize) -> Connectable {
    let prim = ctx.prim(id);
    let is_a = |base: &str| ctx.is_a(id, base);
    let type_behavior = if is_a("Shader") {
        Some(Connectable::NonContainer)
    } else if is_a("NodeGraph") || is_a("LightFilter") {
        Some(Connectable::Container)
    } else {
        None
    };
    let authored_light_api = prim.api_schemas.contains(&"LightAPI");
    match type_behavior {
        Some(_) if authored_light_api => Connectable::Container,
        Some(behavior) => behavior,
        None if ctx.has_applied(id, "LightAPI") => Connectable::Container,
        None => Connectable::No,
    }
}

/// Where the strongest opinion that lists `entry` in the prim's `apiSchemas` wrote it:
/// the quoted entry inside its list statement. The reader gives token-list items the
/// list's position only, so the entry is located inside the statement's span (the
/// whole statement when it cannot be).
pub fn api_schema_entry_site(ctx: &Context, id: usize, entry: &str) -> Option<(LayerId, Span)> {
    ctx.prim(id).opinions.iter().find_map(|opinion| {
        let field = opinion.spec.fields.get("apiSchemas")?;
        let FieldValue::Tokens(op) = &field.value else {
            return None;
        };
        let edit = op
            .edits
            .iter()
            .filter(|e| e.kind != ListOpKind::Delete)
            .find(|e| e.items.iter().any(|item| item.value == entry))?;
        let text = layer_text(ctx, opinion.layer).get(edit.span.range())?;
        // The first `"entry"`, else the first `'entry'`, found without building either.
        let quoted = |quote: char| {
            text.match_indices(quote).map(|(at, _)| at).find(|&at| {
                let rest = &text[at + 1..];
                rest.starts_with(entry) && rest[entry.len()..].starts_with(quote)
            })
        };
        let span = quoted('"')
            .or_else(|| quoted('\''))
            .map_or(edit.span, |at| {
                let start = edit.span.start as usize + at;
                Span::new(start, start + entry.len() + 2)
            });
        Some((opinion.layer, span))
    })
}

/// The composed targets of relationship `name` with, for each, where the strongest
/// opinion that lists it wrote it (falling back to the property name).
pub fn targets_with_sites(ctx: &Context, id: usize, name: &str) -> Vec<(String, LayerId, Span)> {
    targets_with_sites_where(ctx, id, name, |_| true)
}

/// [`targets_with_sites`] of the targets `wanted` accepts: a site is found by reading
/// the opinions' target paths again, and most targets are not reported.
pub fn targets_with_sites_where(
    ctx: &Context,
    id: usize,
    name: &str,
    mut wanted: impl FnMut(&str) -> bool,
) -> Vec<(String, LayerId, Span)> {
    let prim = ctx.prim(id);
    let Some(property) = ctx.stage.property(prim, name) else {
        return Vec::new();
    };
    let targets = ctx.stage.targets(prim, &property);
    targets
        .into_iter()
        .filter(|target| wanted(target))
        .filter_map(|target| {
            let site = property.specs.iter().find_map(|&(opinion, spec)| {
                let site = &prim.opinions[opinion];
                let map = &prim.maps[site.map as usize];
                let text = &ctx.stage.layers.get(site.layer).text;
                spec.target_paths(text)
                    .find(|(path, _)| map.map(path).as_deref() == Some(target.as_str()))
                    .map(|(_, span)| (site.layer, span))
            });
            let (layer, span) = site.or_else(|| {
                let (opinion, spec) = property.specs.first()?;
                Some((prim.opinions[*opinion].layer, spec.name_span()))
            })?;
            Some((target, layer, span))
        })
        .collect()
}

/// What a prim's material binding resolves to, as `ComputeBoundMaterial` would.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Binding {
    /// A Material is bound (its path).
    Material(String),
    /// No material is bound, or the winning binding names no Material.
    Nothing,
    /// A collection-based binding is authored on the prim or an ancestor: luxlint does
    /// not resolve collection membership for bindings, so it cannot tell.
    Unknown,
}

/// The material bound to a prim for the `full` (render) or `preview` purpose, each
/// falling back to the all-purpose `material:binding`, resolved as usd-core 26.11
/// does for direct bindings: walking from the prim to the root, the nearest binding
/// wins unless an ancestor's is `bindMaterialAs = "strongerThanDescendants"` (the
/// topmost such one wins); a binding counts only when its relationship has exactly
/// one target; the winner must be an existing prim whose type is a Material, else
/// nothing is bound (a nearer broken binding hides an ancestor's good one).
/// MaterialBindingAPI need not be applied (usd-core only warns).
pub fn bound_material(ctx: &Context, id: usize) -> Binding {
    let mut unknown = false;
    let found = direct_bindings(ctx, id, &mut unknown)
        .into_iter()
        .flatten()
        .find(|path| {
            ctx.stage
                .prim(path)
                .is_some_and(|p| ctx.registry.prim_is_a(p.schema_type, "Material"))
        });
    match found {
        Some(path) => Binding::Material(path),
        None if unknown => Binding::Unknown,
        None => Binding::Nothing,
    }
}

/// The winning direct binding's target for the `full` purpose, then for `preview`
/// (each falling back to the all-purpose binding, which one walk looks up once per
/// prim for both); flags collection bindings.
fn direct_bindings(ctx: &Context, id: usize, unknown: &mut bool) -> [Option<String>; 2] {
    let purposes = ["material:binding:full", "material:binding:preview"];
    let mut winners: [Option<String>; 2] = [None, None];
    let mut current = Some(id);
    while let Some(prim_id) = current {
        let prim = ctx.prim(prim_id);
        *unknown |= ctx
            .stage
            .property_names(prim)
            .any(|n| n.starts_with("material:binding:collection:"));
        let mut all_purpose = None;
        for (purpose, winner) in purposes.into_iter().zip(&mut winners) {
            let binding = single_target(ctx, prim, purpose).or_else(|| {
                all_purpose
                    .get_or_insert_with(|| single_target(ctx, prim, "material:binding"))
                    .clone()
            });
            if let Some((target, stronger)) = binding
                && (winner.is_none() || stronger)
            {
                *winner = Some(target);
            }
        }
        current = prim.parent;
    }
    winners
}

/// A relationship with exactly one composed target, and whether it binds
/// `strongerThanDescendants`.
fn single_target(ctx: &Context, prim: &Prim, name: &str) -> Option<(String, bool)> {
    let property = ctx.stage.property(prim, name)?;
    if property.strongest().is_attribute() {
        return None;
    }
    let mut targets = ctx.stage.targets(prim, &property);
    if targets.len() != 1 {
        return None;
    }
    let stronger = property.specs.iter().find_map(|(_, spec)| {
        spec.fields()
            .value("bindMaterialAs")
            .and_then(Value::as_str)
            .map(|s| s == "strongerThanDescendants")
    });
    targets.pop().map(|t| (t, stronger.unwrap_or(false)))
}

/// One value of `light:materialSyncMode` that applies to the prim: the resolved
/// default (or the schema fallback when none is authored) and each authored time
/// sample, with where it was authored (None for the fallback).
#[derive(Clone, Debug)]
pub struct SyncMode {
    pub mode: String,
    pub site: Option<(LayerId, Span)>,
}

/// The attribute name the material-sync rules read.
pub const MATERIAL_SYNC_MODE: &str = "light:materialSyncMode";

/// Every materialSyncMode the light can take: see [`SyncMode`].
pub fn material_sync_modes(ctx: &Context, light: &Light) -> Vec<SyncMode> {
    let id = light.id;
    let prim = ctx.prim(id);
    let stage = ctx.stage;
    // Most lights take one mode, the fallback, and author none: no lookup then.
    let mut modes = Vec::with_capacity(1);
    let property = light
        .may_author(MATERIAL_SYNC_MODE)
        .then(|| stage.property(prim, MATERIAL_SYNC_MODE))
        .flatten();
    let default = property.as_ref().and_then(|p| stage.default_value(prim, p));
    match default {
        Some(resolved) => {
            if let Some(Value::Token(mode)) = &resolved.value {
                modes.push(SyncMode {
                    mode: mode.to_string(),
                    site: Some((prim.opinions[resolved.opinion].layer, resolved.slot.span)),
                });
            }
        }
        None => {
            let definition = ctx.definition(id);
            let fallback = definition
                .property(MATERIAL_SYNC_MODE)
                .and_then(|d| d.fallback())
                .and_then(Value::as_str);
            if let Some(mode) = fallback {
                modes.push(SyncMode {
                    mode: mode.to_string(),
                    site: None,
                });
            }
        }
    }
    if let Some(property) = &property {
        let samples = property
            .specs
            .iter()
            .find_map(|&(opinion, spec)| Some((opinion, spec.time_samples()?)));
        if let Some((opinion, samples)) = samples {
            let layer = prim.opinions[opinion].layer;
            for sample in &samples.value {
                if let Some(Value::Token(mode)) =
                    stage.slot_value(layer, sample.value.slot(), "token")
                {
                    modes.push(SyncMode {
                        mode: mode.into(),
                        site: Some((layer, sample.value.span)),
                    });
                }
            }
        }
    }
    modes
}

/// Whether any opinion authors a value (default or time samples) for `name`.
pub fn has_authored_value(ctx: &Context, id: usize, name: &str) -> bool {
    let prim = ctx.prim(id);
    ctx.stage.property(prim, name).is_some_and(|p| {
        p.specs.iter().any(|(_, spec)| {
            matches!(
                &spec.kind,
                PropertyKind::Attribute {
                    default: Some(_),
                    ..
                }
            ) || spec.time_samples().is_some()
        })
    })
}

/// [`input_at`] of one of the light's inputs: its fallback, without a lookup, when the
/// light does not author it.
pub fn light_input_at<T>(
    ctx: &Context,
    light: &Light,
    name: &str,
    time: Time,
    convert: fn(&Value) -> Option<T>,
) -> Option<Input<T>> {
    let definition = ctx.definition(light.id);
    if !light.may_author(name) {
        return fallback_input(definition, name, convert);
    }
    input_at(ctx.stage, definition, light.id, name, time, convert)
}

/// [`sample_times`] of one of the light's attributes, without a lookup when the light
/// does not author it.
pub fn light_sample_times(ctx: &Context, light: &Light, name: &str) -> Vec<f64> {
    if !light.may_author(name) {
        return Vec::new();
    }
    sample_times(ctx.stage, ctx.prim(light.id), name)
}

/// [`ies_file`] of a light, without a lookup when it authors no IES file (most lights).
pub fn light_ies_file(ctx: &Context, light: &Light) -> Option<IesFile> {
    if !light.may_author(IES_FILE) {
        return None;
    }
    ies_file(ctx.stage, light.id)
}

/// The layer text a span points into.
pub fn layer_text<'a>(ctx: &'a Context, layer: LayerId) -> &'a str {
    &ctx.stage.layers.get(layer).text
}

/// The spans one rule has reported for one light: its evaluations at several times often
/// blame the same opinion, which is reported once.
#[derive(Default)]
pub(crate) struct ReportedSpans(Vec<Span>);

impl ReportedSpans {
    /// Where a finding about the value from `source` points (that opinion, else the prim's
    /// header), the first time; None once reported there, or with nowhere to point.
    pub(crate) fn first_site(
        &mut self,
        ctx: &Context,
        id: usize,
        source: Option<Source>,
    ) -> Option<(LayerId, Span)> {
        let (layer, span) = source
            .map(|s| (s.layer, s.span))
            .or_else(|| ctx.prim_site(id))?;
        if self.0.contains(&span) {
            return None;
        }
        self.0.push(span);
        Some((layer, span))
    }
}
