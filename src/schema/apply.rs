//! Whether an API schema may be applied to a prim (`UsdPrim::CanApplyAPI`).
//!
//! Composition does not ask this: usd-core applies whatever `apiSchemas`
//! names, wherever. A linter asks it to flag `VisibilityAPI` on a `Material`
//! or `CollectionAPI:includes`.

use super::{INSTANCE_NAME_PLACEHOLDER, SchemaKind, SchemaRegistry, split_schema_instance};

/// Why an API schema cannot be applied to a prim.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CannotApply {
    /// No schema has this name (names are case-sensitive).
    UnknownSchema,
    /// The schema exists but is typed or a non-applied API schema.
    NotAnAppliedApiSchema(SchemaKind),
    /// A multiple-apply schema named without an instance name.
    MissingInstanceName,
    /// A single-apply schema named with an instance name.
    UnexpectedInstanceName,
    /// The instance name is not a namespaced identifier, is not in the
    /// schema's allowed list, or its last element is the base name of one of
    /// the schema's properties (`CollectionAPI:includes`).
    DisallowedInstanceName,
    /// The schema's `canOnlyApplyTo` list does not include the prim's type.
    WrongPrimType { allowed: Vec<String> },
}

impl std::fmt::Display for CannotApply {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CannotApply::UnknownSchema => write!(f, "no such API schema"),
            CannotApply::NotAnAppliedApiSchema(kind) => {
                write!(f, "not an applied API schema ({kind:?})")
            }
            CannotApply::MissingInstanceName => {
                write!(f, "a multiple-apply API schema needs an instance name")
            }
            CannotApply::UnexpectedInstanceName => {
                write!(f, "a single-apply API schema takes no instance name")
            }
            CannotApply::DisallowedInstanceName => write!(f, "instance name not allowed"),
            CannotApply::WrongPrimType { allowed } => {
                write!(f, "can only be applied to {}", allowed.join(", "))
            }
        }
    }
}

/// Everything after the first `__INSTANCE_NAME__` element of a template
/// property name, or the whole name without one, as
/// `UsdSchemaRegistry::GetMultipleApplyNameTemplateBaseName` computes it.
fn template_base_name(name: &str) -> &str {
    let mut offset = 0;
    for element in name.split(':') {
        offset += element.len() + 1;
        if element == INSTANCE_NAME_PLACEHOLDER {
            return name.get(offset..).unwrap_or("");
        }
    }
    name
}

/// An Sdf identifier: a letter or `_`, then letters, digits or `_`. Sdf uses
/// Unicode XID_Start / XID_Continue; non-ASCII characters are approximated
/// here with `char::is_alphabetic` / `is_alphanumeric`.
fn is_identifier(element: &str) -> bool {
    let mut chars = element.chars();
    chars
        .next()
        .is_some_and(|first| first == '_' || first.is_alphabetic())
        && chars.all(|c| c == '_' || c.is_alphanumeric())
}

impl SchemaRegistry {
    /// `UsdPrim::CanApplyAPI` for applying `api_schema` (`ShadowAPI`,
    /// `CollectionAPI:foo`) to a prim of type `prim_type_name` whose applied
    /// schemas are `applied`.
    ///
    /// A `canOnlyApplyTo` entry that names a typed schema is met when the
    /// prim's type is or derives from it (only concrete types count, as for
    /// [`SchemaRegistry::prim_is_a`]). usd-core 26.11 also accepts entries
    /// naming an API schema the prim has applied; no shipped schema uses that,
    /// so that branch (met when `applied` names the schema, any instance) is
    /// not cross-checked against usd-core.
    pub fn can_apply<S: AsRef<str>>(
        &self,
        prim_type_name: &str,
        applied: &[S],
        api_schema: &str,
    ) -> Result<(), CannotApply> {
        let (schema_name, instance) = split_schema_instance(api_schema);
        let info = self.schema(schema_name).ok_or(CannotApply::UnknownSchema)?;
        match info.kind {
            SchemaKind::SingleApplyApi if !instance.is_empty() => {
                return Err(CannotApply::UnexpectedInstanceName);
            }
            SchemaKind::MultipleApplyApi if instance.is_empty() => {
                return Err(CannotApply::MissingInstanceName);
            }
            SchemaKind::MultipleApplyApi
                if !self.is_allowed_instance_name(schema_name, instance) =>
            {
                return Err(CannotApply::DisallowedInstanceName);
            }
            SchemaKind::SingleApplyApi | SchemaKind::MultipleApplyApi => {}
            kind => return Err(CannotApply::NotAnAppliedApiSchema(kind)),
        }
        let allowed = info
            .instance_can_only_apply_to
            .get(instance)
            .unwrap_or(&info.can_only_apply_to);
        if allowed.is_empty() {
            return Ok(());
        }
        let met = allowed.iter().any(|target| match self.schema(target) {
            Some(target_info) if target_info.kind.is_applied_api() => applied
                .iter()
                .any(|name| split_schema_instance(name.as_ref()).0 == target),
            Some(_) => self.prim_is_a(prim_type_name, target),
            None => false,
        });
        if met {
            Ok(())
        } else {
            Err(CannotApply::WrongPrimType {
                allowed: allowed.clone(),
            })
        }
    }

    /// `UsdSchemaRegistry::IsAllowedAPISchemaInstanceName`.
    pub fn is_allowed_instance_name(&self, api_schema: &str, instance: &str) -> bool {
        let Some(info) = self
            .schema(api_schema)
            .filter(|info| info.kind == SchemaKind::MultipleApplyApi)
        else {
            return false;
        };
        if instance.is_empty() {
            return false;
        }
        if !info.allowed_instance_names.is_empty()
            && !info
                .allowed_instance_names
                .iter()
                .any(|name| name == instance)
        {
            return false;
        }
        if !instance.split(':').all(is_identifier) {
            return false;
        }
        let base_name = instance.rsplit(':').next().unwrap_or(instance);
        let Some(definition) = self.schema_definition(api_schema) else {
            return false;
        };
        !definition
            .property_names()
            .any(|name| template_base_name(name) == base_name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn template_base_names_follow_the_first_placeholder() {
        assert_eq!(
            template_base_name("collection:__INSTANCE_NAME__:includeRoot"),
            "includeRoot"
        );
        assert_eq!(template_base_name("collection:__INSTANCE_NAME__"), "");
        assert_eq!(template_base_name("__INSTANCE_NAME__:x:y"), "x:y");
        assert_eq!(template_base_name("a:b"), "a:b");
        assert_eq!(
            template_base_name("a:__INSTANCE_NAME__:b:__INSTANCE_NAME__:c"),
            "b:__INSTANCE_NAME__:c"
        );
        assert_eq!(
            template_base_name("x__INSTANCE_NAME__y:z"),
            "x__INSTANCE_NAME__y:z"
        );
        assert_eq!(template_base_name(""), "");
    }

    #[test]
    fn identifiers() {
        assert!(is_identifier("a") && is_identifier("_a1") && is_identifier("lumière"));
        assert!(!is_identifier("") && !is_identifier("1a") && !is_identifier("a-b"));
    }
}
