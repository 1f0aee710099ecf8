//! Every rule, listed once. One rule per file; its doc is `rules/<id>.md`.

use crate::lint::Rule;

pub mod ambiguous_collection;
pub mod angle_scale_sign;
pub mod angle_scale_without_ies;
pub mod api_not_applied;
pub mod api_on_wrong_prim_type;
pub mod attribute_type_mismatch;
pub mod color_temperature_disabled;
pub mod color_temperature_out_of_range;
pub(crate) mod common;
pub mod composition_cycle;
pub mod deprecated_schema;
pub mod emission_out_of_range;
pub mod empty_light_link;
pub mod expression_ignored;
pub mod ies_file_invalid;
pub mod ignored_translation;
pub mod invalid_path_expression;
pub mod invalid_token;
pub mod invalid_variant_selection;
pub mod legacy_input_name;
pub mod light_encapsulation;
pub mod light_filter_target;
pub mod material_sync_default_surprise;
pub mod material_sync_ignored;
pub mod material_sync_without_material;
pub mod negative_emission;
pub mod non_finite_emission;
pub mod non_finite_value;
pub mod non_uniform_light_scale;
pub mod normalize_degenerate_size;
pub mod portal_outside_dome;
pub mod redundant_fallback;
pub mod runaway_composition;
pub(crate) mod schema_support;
pub mod shadow_link_without_shadows;
pub mod shadow_settings_inconsistent;
pub mod shaping_ineffective;
pub mod shaping_out_of_range;
pub mod syntax_error;
pub mod unknown_api_schema;
pub mod unknown_light_input;
pub mod unknown_light_type;
pub mod unresolved_asset;
pub mod unresolved_collection_target;
pub mod unresolved_prim_target;
pub mod unused_suppression;
pub mod variability_mismatch;
pub mod zero_emission;

/// The registry: every rule luxlint has, in documentation order.
pub fn all() -> &'static [&'static dyn Rule] {
    &[
        &syntax_error::SyntaxError,
        &unresolved_asset::UnresolvedAsset,
        &unresolved_prim_target::UnresolvedPrimTarget,
        &composition_cycle::CompositionCycle,
        &runaway_composition::RunawayComposition,
        &invalid_variant_selection::InvalidVariantSelection,
        &angle_scale_without_ies::AngleScaleWithoutIes,
        &angle_scale_sign::AngleScaleSign,
        &ies_file_invalid::IesFileInvalid,
        &shaping_out_of_range::ShapingOutOfRange,
        &shaping_ineffective::ShapingIneffective,
        &unknown_light_type::UnknownLightType,
        &unknown_api_schema::UnknownApiSchema,
        &attribute_type_mismatch::AttributeTypeMismatch,
        &variability_mismatch::VariabilityMismatch,
        &invalid_token::InvalidToken,
        &unknown_light_input::UnknownLightInput,
        &legacy_input_name::LegacyInputName,
        &invalid_path_expression::InvalidPathExpression,
        &unresolved_collection_target::UnresolvedCollectionTarget,
        &empty_light_link::EmptyLightLink,
        &expression_ignored::ExpressionIgnored,
        &ambiguous_collection::AmbiguousCollection,
        &shadow_link_without_shadows::ShadowLinkWithoutShadows,
        &unused_suppression::UnusedSuppression,
        &api_not_applied::ApiNotApplied,
        &api_on_wrong_prim_type::ApiOnWrongPrimType,
        &light_encapsulation::LightEncapsulation,
        &deprecated_schema::DeprecatedSchema,
        &portal_outside_dome::PortalOutsideDome,
        &light_filter_target::LightFilterTarget,
        &redundant_fallback::RedundantFallback,
        &material_sync_without_material::MaterialSyncWithoutMaterial,
        &material_sync_default_surprise::MaterialSyncDefaultSurprise,
        &material_sync_ignored::MaterialSyncIgnored,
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
