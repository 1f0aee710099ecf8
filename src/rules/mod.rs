//! Every rule, listed once. One rule per file; its doc is `rules/<id>.md`.

use crate::lint::Rule;

pub mod ambiguous_collection;
pub mod composition_cycle;
pub mod empty_light_link;
pub mod expression_ignored;
pub mod invalid_path_expression;
pub mod invalid_variant_selection;
pub mod shadow_link_without_shadows;
pub mod syntax_error;
pub mod unresolved_asset;
pub mod unresolved_collection_target;
pub mod unresolved_prim_target;
pub mod unused_suppression;

/// The registry: every rule luxlint has, in documentation order.
pub fn all() -> &'static [&'static dyn Rule] {
    &[
        &syntax_error::SyntaxError,
        &unresolved_asset::UnresolvedAsset,
        &unresolved_prim_target::UnresolvedPrimTarget,
        &composition_cycle::CompositionCycle,
        &invalid_variant_selection::InvalidVariantSelection,
        &invalid_path_expression::InvalidPathExpression,
        &unresolved_collection_target::UnresolvedCollectionTarget,
        &empty_light_link::EmptyLightLink,
        &expression_ignored::ExpressionIgnored,
        &ambiguous_collection::AmbiguousCollection,
        &shadow_link_without_shadows::ShadowLinkWithoutShadows,
        &unused_suppression::UnusedSuppression,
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
