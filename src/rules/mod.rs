//! Every rule, listed once. One rule per file; its doc is `rules/<id>.md`.

use crate::lint::Rule;

pub mod color_temperature_disabled;
pub mod color_temperature_out_of_range;
pub mod composition_cycle;
pub mod emission_out_of_range;
pub mod ignored_translation;
pub mod invalid_variant_selection;
pub mod negative_emission;
pub mod non_finite_emission;
pub mod non_finite_value;
pub mod non_uniform_light_scale;
pub mod normalize_degenerate_size;
pub mod shadow_settings_inconsistent;
pub mod syntax_error;
pub mod unresolved_asset;
pub mod unresolved_prim_target;
pub mod unused_suppression;
pub mod zero_emission;

/// The registry: every rule luxlint has, in documentation order.
pub fn all() -> &'static [&'static dyn Rule] {
    &[
        &syntax_error::SyntaxError,
        &unresolved_asset::UnresolvedAsset,
        &unresolved_prim_target::UnresolvedPrimTarget,
        &composition_cycle::CompositionCycle,
        &invalid_variant_selection::InvalidVariantSelection,
        &unused_suppression::UnusedSuppression,
        &non_finite_value::NonFiniteValue,
        &non_finite_emission::NonFiniteEmission,
        &negative_emission::NegativeEmission,
        &zero_emission::ZeroEmission,
        &normalize_degenerate_size::NormalizeDegenerateSize,
        &color_temperature_out_of_range::ColorTemperatureOutOfRange,
        &color_temperature_disabled::ColorTemperatureDisabled,
        &emission_out_of_range::EmissionOutOfRange,
        &non_uniform_light_scale::NonUniformLightScale,
        &ignored_translation::IgnoredTranslation,
        &shadow_settings_inconsistent::ShadowSettingsInconsistent,
    ]
}

/// The rule with this id.
pub fn by_id(id: &str) -> Option<&'static dyn Rule> {
    all().iter().copied().find(|r| r.meta().id == id)
}

/// The doc of a rule (`luxlint explain`).
pub fn doc(id: &str) -> Option<&'static str> {
    by_id(id).map(|r| r.meta().doc)
}
