//! Collection membership (`UsdCollectionAPI`) on the composed stage, as
//! usd-core 26.11 computes it (the test oracle is
//! `tools/collections_oracle.py`; nothing here calls usd-core).
//!
//! A collection `collection:NAME` on a prim is in one of two modes:
//!
//! - *relationship mode*: `includes` / `excludes` targets and `includeRoot`
//!   build a rule map (path -> expansion rule or exclude), merged with the
//!   maps of included collections (`collection:OTHER` targets, later targets
//!   stronger, excludes last);
//! - *expression mode*: `membershipExpression`, made absolute at the
//!   collection's prim, `%_` composed over weaker opinions and `%path:name`
//!   references resolved to other collections' expressions.
//!
//! With `mode = automatic` (the fallback, and any unknown token) usd-core
//! 26.11 chooses relationship mode exactly when the merged rule map is not
//! empty. `includeRoot` counts only when the expansion rule is not
//! `explicitOnly`. Although the schema documentation describes an implicit
//! inclusion of `</>` for excludes outside every include, usd-core 26.11 does
//! not add one: such a collection includes nothing (see
//! `docs/collections.md`).
//!
//! Attribute values resolve as usd-core's `Get()` at the default time does
//! for these attributes: the strongest default opinion of the expected type
//! (time samples are not consulted, a value of another type is passed over,
//! a block means "no value" and hides the schema fallback), else the prim
//! definition's fallback (`includeRoot` is true for `lightLink`,
//! `shadowLink` and `filterLink`).
//!
//! Membership is computed lazily: [`CollectionFacts`] builds a collection's
//! [`MembershipQuery`] the first time it is asked for and keeps it. No
//! floating point is involved anywhere here.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::hash::BuildHasherDefault;
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

use crate::compose::{LayerId, Prim, Stage};
use crate::facts::path_expression::{ObjectFacts, PathExpression, SearchObject, Specifier};
use crate::schema::{PrimDefinition, SchemaKind, SchemaRegistry, split_schema_instance};
use crate::usda::model::{PropertySpec, SlotRef, Specifier as SpecSpecifier};
use crate::usda::names::NameHasher;
use crate::value::Value;

/// The multiple-apply schema that defines collections.
pub const COLLECTION_API: &str = "CollectionAPI";

/// `collection:NAME:expansionRule`.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum ExpansionRule {
    ExplicitOnly,
    ExpandPrims,
    ExpandPrimsAndProperties,
    /// A token the schema does not allow; usd-core keeps it in the rule map
    /// (a prim under it counts as included) but expands nothing for it.
    Unknown(String),
}

impl ExpansionRule {
    /// The rule a token names.
    pub fn from_token(token: &str) -> ExpansionRule {
        match token {
            "explicitOnly" => ExpansionRule::ExplicitOnly,
            "expandPrims" => ExpansionRule::ExpandPrims,
            "expandPrimsAndProperties" => ExpansionRule::ExpandPrimsAndProperties,
            other => ExpansionRule::Unknown(other.to_owned()),
        }
    }

    /// The token.
    pub fn as_str(&self) -> &str {
        match self {
            ExpansionRule::ExplicitOnly => "explicitOnly",
            ExpansionRule::ExpandPrims => "expandPrims",
            ExpansionRule::ExpandPrimsAndProperties => "expandPrimsAndProperties",
            ExpansionRule::Unknown(token) => token,
        }
    }
}

/// `collection:NAME:mode`; unknown tokens mean `automatic`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Mode {
    Automatic,
    Relationship,
    Expression,
}

/// One entry of a relationship-mode rule map.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PathRule {
    Include(ExpansionRule),
    Exclude,
}

/// Which of its two ways a collection's membership is decided.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MembershipMode {
    Relationship,
    Expression,
}

/// Something `UsdCollectionAPI::Validate` rejects.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ValidationProblem {
    /// `expansionRule` holds a token the schema does not allow.
    InvalidExpansionRule(String),
    /// Included collections (directly or transitively) include this one.
    IncludeCycle,
    /// `membershipExpression` references (directly or transitively) refer
    /// back to this collection.
    ReferenceCycle,
    /// Among the rootmost rules there are both includes and excludes.
    AmbiguousRules,
}

impl std::fmt::Display for ValidationProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ValidationProblem::InvalidExpansionRule(token) => {
                write!(f, "invalid expansionRule value '{token}'")
            }
            ValidationProblem::IncludeCycle => {
                f.write_str("the included collections include this collection again")
            }
            ValidationProblem::ReferenceCycle => {
                f.write_str("the membershipExpression references lead back to this collection")
            }
            ValidationProblem::AmbiguousRules => f.write_str(
                "both includes and excludes among the rootmost rules: the intent is ambiguous",
            ),
        }
    }
}

/// A collection's authored settings, resolved as `Get()` at the default time.
#[derive(Clone, Debug)]
pub struct CollectionSettings {
    /// The resolved rule (`expandPrims` when nothing usable is authored).
    pub expansion_rule: ExpansionRule,
    pub include_root: bool,
    /// Whether `include_root` came from the prim definition's fallback.
    pub include_root_is_fallback: bool,
    pub mode: Mode,
    /// Composed `includes` targets (stage paths), in order.
    pub includes: Vec<String>,
    /// Composed `excludes` targets.
    pub excludes: Vec<String>,
    /// The composed `membershipExpression` opinion (`%_` already composed
    /// over weaker opinions), not yet anchored; `None` when none is usable.
    pub expression: Option<PathExpression>,
}

/// What `UsdCollectionAPI::ComputeMembershipQuery` returns.
#[derive(Clone, Debug)]
pub struct MembershipQuery {
    /// Relationship-mode rules: path -> rule (excludes too).
    pub rules: BTreeMap<String, PathRule>,
    /// Every collection path included directly or transitively.
    pub included_collections: BTreeSet<String>,
    /// Which way membership is decided.
    pub mode: MembershipMode,
    /// The collection's own expansion rule.
    pub expansion_rule: ExpansionRule,
    /// The complete (absolute, reference-free) expression, for expression
    /// mode; the empty expression matches nothing.
    pub expression: PathExpression,
    /// Cycles met while building the query.
    pub include_cycle: bool,
    pub reference_cycle: bool,
    /// Whether the membership is non-empty, once asked: the answer depends on the query
    /// and the stage alone, and the lights sharing their schemas' fallback query (most
    /// lights) would each walk the stage again for it.
    includes_anything: OnceLock<bool>,
}

impl MembershipQuery {
    fn has_excludes(&self) -> bool {
        self.rules.values().any(|rule| *rule == PathRule::Exclude)
    }
}

/// A collection's instance name with its query.
type NamedQuery = (String, Arc<MembershipQuery>);

/// A collection's identity: prim id and instance name.
type CollectionKey = (usize, String);

/// A cache keyed by prim ids and names, hashed with the reader's fast name hash: every
/// light asks for its collections several times (SipHash was 1% of a light-heavy check),
/// and the keys are the stage's own, so there is no flooding to defend against.
type Cache<K, V> = Mutex<HashMap<K, V, BuildHasherDefault<NameHasher>>>;

/// Collection facts over one composed stage. Cheap to create; queries are
/// built on first use and cached.
pub struct CollectionFacts<'s, 'a> {
    stage: &'s Stage<'a>,
    objects: StageObjects<'s, 'a>,
    traversal: OnceLock<Vec<usize>>,
    roots: OnceLock<Vec<usize>>,
    property_names: Cache<usize, Arc<Vec<String>>>,
    queries: Cache<CollectionKey, Arc<MembershipQuery>>,
    /// Settings of authored collections: a query and the rules that judge the settings
    /// both read them, and resolving the targets and the expression is most of a query.
    settings: Cache<CollectionKey, Arc<CollectionSettings>>,
    /// Queries of collections no opinion authors anything for, by prim
    /// definition (the address of its applied-schema list) and instance name:
    /// they depend on the schema fallbacks alone, so every light with the same
    /// schemas shares one.
    unauthored_queries: Cache<usize, Vec<NamedQuery>>,
    expressions: Cache<CollectionKey, Arc<ResolvedExpression>>,
}

/// A collection's complete expression and whether resolving it met a cycle.
#[derive(Clone, Debug)]
struct ResolvedExpression {
    expression: PathExpression,
    cycle: bool,
}

impl<'s, 'a> CollectionFacts<'s, 'a> {
    /// Facts for `stage`, computing a prim's applied schemas only when asked.
    pub fn for_stage(stage: &'s Stage<'a>) -> Self {
        Self::with_definitions(stage, &[])
    }

    /// Facts for `stage` whose prims' definitions, in prim order, are known already
    /// (the lint context has them): the rest are computed when asked.
    pub fn with_definitions(
        stage: &'s Stage<'a>,
        definitions: &[Arc<PrimDefinition<'static>>],
    ) -> Self {
        let definitions_by_prim = (0..stage.prims.len())
            .map(|id| {
                definitions
                    .get(id)
                    .map_or_else(OnceLock::new, |d| Arc::clone(d).into())
            })
            .collect();
        let registry = SchemaRegistry::get();
        CollectionFacts {
            stage,
            objects: StageObjects {
                stage,
                registry,
                definitions: definitions_by_prim,
                last_prim: AtomicUsize::new(0),
                type_answers: Mutex::new(Vec::new()),
            },
            traversal: OnceLock::new(),
            roots: OnceLock::new(),
            property_names: Mutex::default(),
            queries: Mutex::default(),
            settings: Mutex::default(),
            unauthored_queries: Mutex::default(),
            expressions: Mutex::default(),
        }
    }

    /// Empties the caches of queries, expressions and property names: the memory goes,
    /// and a later ask computes the same answer again. For when the rules that ask are done.
    pub fn forget_cached(&self) {
        *lock(&self.property_names) = HashMap::default();
        *lock(&self.queries) = HashMap::default();
        *lock(&self.settings) = HashMap::default();
        *lock(&self.unauthored_queries) = HashMap::default();
        *lock(&self.expressions) = HashMap::default();
    }

    /// What the path expression predicates read about this stage.
    pub fn objects(&self) -> &StageObjects<'s, 'a> {
        &self.objects
    }

    /// The instance names of the collections applied to a prim, in applied
    /// order (`UsdCollectionAPI::GetAllCollections`).
    pub fn collection_names(&self, prim: usize) -> Vec<&str> {
        self.objects
            .applied(prim)
            .iter()
            .filter_map(|schema| collection_instance(schema))
            .collect()
    }

    /// Whether the collection `name` is applied to the prim (one of
    /// [`Self::collection_names`], without gathering them).
    pub fn has_collection(&self, prim: usize, name: &str) -> bool {
        self.objects
            .applied(prim)
            .iter()
            .any(|schema| collection_instance(schema) == Some(name))
    }

    /// The collection's settings, resolved on the composed stage (cached where an
    /// opinion authors the collection); an unknown prim id gives the settings of a
    /// collection nothing authors.
    pub fn settings(&self, prim: usize, name: &str) -> Arc<CollectionSettings> {
        if !self.authors_collection(prim, name) {
            return Arc::new(self.resolve_settings(prim, name));
        }
        cached(&self.settings, (prim, name.to_owned()), || {
            self.resolve_settings(prim, name)
        })
    }

    fn resolve_settings(&self, prim: usize, name: &str) -> CollectionSettings {
        let Some(p) = self.stage.prims.get(prim) else {
            return CollectionSettings {
                expansion_rule: ExpansionRule::ExpandPrims,
                include_root: false,
                include_root_is_fallback: true,
                mode: Mode::Automatic,
                includes: Vec::new(),
                excludes: Vec::new(),
                expression: None,
            };
        };
        // Names are built from one prefix: formatting each was a third of the cost.
        let prefix = ["collection:", name, ":"].concat();
        let attribute = |base: &str| [prefix.as_str(), base].concat();
        // Most collections author two or three of their properties: the others are not
        // looked up in every opinion, one name at a time.
        let authored = AuthoredBases::of(p, name);
        let definition = self.objects.definition(prim);
        let fallback = |attribute: &str| {
            definition
                .property(attribute)
                .and_then(|def| def.fallback())
                .cloned()
        };
        let token = |base: &str| {
            let attribute = attribute(base);
            let resolved = if authored.has(base) {
                self.resolve(p, &attribute, is_token)
            } else {
                Resolved::Unauthored
            };
            match resolved {
                Resolved::Value(Value::Token(token)) => Some(token),
                Resolved::Value(_) | Resolved::Blocked => None,
                Resolved::Unauthored => match fallback(&attribute) {
                    Some(Value::Token(token)) => Some(token),
                    _ => None,
                },
            }
        };
        let expansion_rule = token("expansionRule")
            .filter(|token| !token.is_empty())
            .map_or(ExpansionRule::ExpandPrims, |token| {
                ExpansionRule::from_token(&token)
            });
        let mode = match token("mode").as_deref() {
            Some("relationship") => Mode::Relationship,
            Some("expression") => Mode::Expression,
            _ => Mode::Automatic,
        };
        let include_root_attribute = attribute("includeRoot");
        let include_root = if authored.has("includeRoot") {
            self.resolve(p, &include_root_attribute, is_bool)
        } else {
            Resolved::Unauthored
        };
        let (include_root, include_root_is_fallback) = match include_root {
            Resolved::Value(Value::Bool(value)) => (value, false),
            Resolved::Value(_) | Resolved::Blocked => (false, false),
            Resolved::Unauthored => match fallback(&include_root_attribute) {
                Some(Value::Bool(value)) => (value, true),
                _ => (false, true),
            },
        };
        let targets = |base: &str| {
            authored
                .has(base)
                .then(|| self.stage.property(p, &attribute(base)))
                .flatten()
                .map(|property| self.stage.targets(p, &property))
                .unwrap_or_default()
        };
        let expression = authored
            .has("membershipExpression")
            .then(|| self.composed_expression(p, &attribute("membershipExpression")))
            .flatten();
        CollectionSettings {
            expansion_rule,
            include_root,
            include_root_is_fallback,
            mode,
            includes: targets("includes"),
            excludes: targets("excludes"),
            expression,
        }
    }

    /// `UsdCollectionAPI::ComputeMembershipQuery`, cached.
    pub fn query(&self, prim: usize, name: &str) -> Arc<MembershipQuery> {
        let Some(p) = self.stage.prims.get(prim) else {
            return Arc::new(self.compute_query(prim, name));
        };
        let applied = self.objects.applied(prim);
        if !authors_collection(p, name) && !applied.is_empty() {
            // The applied list lives in the prim's definition, which prims with the same
            // schemas share: its address identifies the definition the fallbacks come from.
            let definition = applied.as_ptr() as usize;
            if let Some(query) = lock(&self.unauthored_queries)
                .get(&definition)
                .and_then(|queries| queries.iter().find(|(n, _)| n == name))
                .map(|(_, query)| Arc::clone(query))
            {
                return query;
            }
            let query = Arc::new(self.compute_query(prim, name));
            lock(&self.unauthored_queries)
                .entry(definition)
                .or_default()
                .push((name.to_owned(), Arc::clone(&query)));
            return query;
        }
        cached(&self.queries, (prim, name.to_owned()), || {
            self.compute_query(prim, name)
        })
    }

    fn compute_query(&self, prim: usize, name: &str) -> MembershipQuery {
        let settings = self.settings(prim, name);
        let prim_path = self.stage.prims.get(prim).map_or("/", |p| p.path.as_str());
        let own_path = collection_path(prim_path, name);
        let mut chain = vec![own_path];
        let mut rules = BTreeMap::new();
        let mut included_collections = BTreeSet::new();
        let mut include_cycle = false;
        self.gather_rules(
            &settings,
            &mut chain,
            &mut rules,
            &mut included_collections,
            &mut include_cycle,
        );
        let mode = match settings.mode {
            Mode::Relationship => MembershipMode::Relationship,
            Mode::Expression => MembershipMode::Expression,
            Mode::Automatic if rules.is_empty() => MembershipMode::Expression,
            Mode::Automatic => MembershipMode::Relationship,
        };
        let resolved = self.resolved_expression(prim, name, &mut Vec::new(), &|_| {
            settings.expression.clone()
        });
        MembershipQuery {
            rules,
            included_collections,
            mode,
            expansion_rule: settings.expansion_rule.clone(),
            expression: resolved.expression.clone(),
            include_cycle,
            reference_cycle: resolved.cycle,
            includes_anything: OnceLock::new(),
        }
    }

    /// `_ComputeMembershipQueryImpl`: adds the collection's rules to `rules`,
    /// recursing into included collections (each read whatever its mode).
    fn gather_rules(
        &self,
        settings: &CollectionSettings,
        chain: &mut Vec<String>,
        rules: &mut BTreeMap<String, PathRule>,
        included_collections: &mut BTreeSet<String>,
        cycle: &mut bool,
    ) {
        let mut includes = settings.includes.clone();
        if settings.include_root && settings.expansion_rule != ExpansionRule::ExplicitOnly {
            includes.push("/".to_owned());
        }
        for target in includes {
            let Some((owner, other)) = split_collection_path(&target) else {
                rules.insert(target, PathRule::Include(settings.expansion_rule.clone()));
                continue;
            };
            if chain.contains(&target) {
                *cycle = true;
                continue;
            }
            let Some(owner_id) = self.stage.prim_id(owner) else {
                continue;
            };
            let other_settings = self.settings(owner_id, other);
            chain.push(target.clone());
            let mut other_rules = BTreeMap::new();
            let mut other_collections = BTreeSet::new();
            self.gather_rules(
                &other_settings,
                chain,
                &mut other_rules,
                &mut other_collections,
                cycle,
            );
            chain.pop();
            rules.extend(other_rules);
            included_collections.insert(target);
            included_collections.extend(other_collections);
        }
        for target in &settings.excludes {
            rules.insert(target.clone(), PathRule::Exclude);
        }
    }

    /// The collection's expression made absolute at its prim with its
    /// references resolved (recursively; a cycle resolves to nothing).
    /// `composed` gives the collection's composed expression, when the caller has it at
    /// hand (it parses the opinions).
    fn resolved_expression(
        &self,
        prim: usize,
        name: &str,
        chain: &mut Vec<CollectionKey>,
        composed: &dyn Fn(&Prim<'a>) -> Option<PathExpression>,
    ) -> Arc<ResolvedExpression> {
        let key = (prim, name.to_owned());
        if let Some(resolved) = lock(&self.expressions).get(&key) {
            return Arc::clone(resolved);
        }
        let Some(p) = self.stage.prims.get(prim) else {
            return Arc::new(ResolvedExpression {
                expression: PathExpression::nothing(),
                cycle: false,
            });
        };
        // Without an expression there is nothing to resolve, or to cache.
        let Some(composed) = composed(p) else {
            return Arc::new(ResolvedExpression {
                expression: PathExpression::nothing(),
                cycle: false,
            });
        };
        let absolute = composed.make_absolute(&p.path);
        chain.push(key.clone());
        let mut cycle = false;
        let expression = absolute.resolve_references(None, &mut |path, other| {
            let owner = if path.is_empty() {
                p.path.as_str()
            } else {
                path
            };
            let owner_id = self.stage.prim_id(owner)?;
            let other_key = (owner_id, other.to_owned());
            if chain.contains(&other_key) {
                cycle = true;
                return None;
            }
            let resolved = self.resolved_expression(owner_id, other, chain, &|owner| {
                let attribute = format!("collection:{other}:membershipExpression");
                self.composed_expression(owner, &attribute)
            });
            cycle |= resolved.cycle;
            Some(resolved.expression.clone())
        });
        chain.pop();
        let resolved = Arc::new(ResolvedExpression { expression, cycle });
        // Results reached through a cycle depend on where the walk started.
        if !cycle {
            lock(&self.expressions).insert(key, Arc::clone(&resolved));
        }
        resolved
    }

    /// The `membershipExpression` value: opinions of type pathExpression,
    /// strongest first until a block, each composed over the weaker ones.
    fn composed_expression(&self, prim: &Prim<'a>, attribute: &str) -> Option<PathExpression> {
        let property = self.stage.property(prim, attribute)?;
        let mut opinions = Vec::new();
        for &(opinion, spec) in &property.specs {
            let (Some(slot), Some(type_name)) = (spec.default(), spec.type_name()) else {
                continue;
            };
            let layer = prim.opinions[opinion].layer;
            match self.stage.slot_value(layer, slot, type_name) {
                Some(Value::Blocked) => break,
                Some(Value::PathExpression(text)) => {
                    // The reader already rejected ill-formed values.
                    if let Ok(expression) = crate::facts::path_expression::parse(&text) {
                        opinions.push(expression);
                    }
                }
                _ => {}
            }
        }
        let mut composed: Option<PathExpression> = None;
        for expression in opinions.into_iter().rev() {
            composed = Some(match composed {
                Some(weaker) => expression.compose_over(&weaker),
                None => expression,
            });
        }
        composed
    }

    /// `UsdAttribute::Get` at the default time for a value accepted by
    /// `accept`: the strongest default of that kind, skipping other kinds.
    fn resolve(&self, prim: &Prim<'a>, attribute: &str, accept: fn(&Value) -> bool) -> Resolved {
        let Some(property) = self.stage.property(prim, attribute) else {
            return Resolved::Unauthored;
        };
        for &(opinion, spec) in &property.specs {
            let (Some(slot), Some(type_name)) = (spec.default(), spec.type_name()) else {
                continue;
            };
            let layer = prim.opinions[opinion].layer;
            match self.stage.slot_value(layer, slot, type_name) {
                Some(Value::Blocked) => return Resolved::Blocked,
                Some(value) if accept(&value) => return Resolved::Value(value),
                _ => {}
            }
        }
        Resolved::Unauthored
    }

    /// Whether any opinion of the prim authors a property of collection
    /// `name` (`collection:NAME:...`). Without one, the collection is what the
    /// prim definition's fallbacks make it, the same for every prim with the
    /// same schemas, and valid.
    pub fn authors_collection(&self, prim: usize, name: &str) -> bool {
        self.stage
            .prims
            .get(prim)
            .is_some_and(|p| authors_collection(p, name))
    }

    /// `UsdCollectionAPI::Validate`: every problem found (empty when valid).
    pub fn validate(&self, prim: usize, name: &str) -> Vec<ValidationProblem> {
        let mut problems = Vec::new();
        // Fallbacks are valid tokens and name no targets: nothing to find.
        if !self.authors_collection(prim, name) {
            return problems;
        }
        // The query is cached and carries the collection's own expansion rule.
        let query = self.query(prim, name);
        if let ExpansionRule::Unknown(token) = &query.expansion_rule {
            problems.push(ValidationProblem::InvalidExpansionRule(token.clone()));
        }
        if query.include_cycle {
            problems.push(ValidationProblem::IncludeCycle);
        }
        if query.reference_cycle {
            problems.push(ValidationProblem::ReferenceCycle);
        }
        if query.has_excludes() && rootmost_rules_mixed(&query.rules) {
            problems.push(ValidationProblem::AmbiguousRules);
        }
        problems
    }

    /// `UsdCollectionMembershipQuery::IsPathIncluded` for a prim or property
    /// path on this stage.
    pub fn is_path_included(&self, query: &MembershipQuery, path: &str) -> bool {
        match query.mode {
            MembershipMode::Relationship => rule_map_includes(&query.rules, path),
            MembershipMode::Expression => {
                self.object_exists(path)
                    && query
                        .expression
                        .link(&self.objects)
                        .is_ok_and(|matcher| matcher.matches(path, &self.objects))
            }
        }
    }

    /// `Usd.CollectionAPI.ComputeIncludedPaths(query, stage)` with the
    /// default prim predicate, sorted.
    pub fn included_paths(&self, prim: usize, name: &str) -> Vec<String> {
        let mut included: BTreeSet<String> = BTreeSet::new();
        // The visitor never breaks, so the whole set is collected.
        let _ = self.visit_included(prim, name, &mut |path| {
            included.insert(path);
            ControlFlow::Continue(())
        });
        included.into_iter().collect()
    }

    /// Whether [`CollectionFacts::included_paths`] is non-empty, without
    /// computing it: the walk stops at the first included object, so asking
    /// this of every light on a stage costs far less than expanding each
    /// `includeRoot` collection to the whole stage.
    pub fn includes_anything(&self, prim: usize, name: &str) -> bool {
        let query = self.query(prim, name);
        *query.includes_anything.get_or_init(|| {
            self.visit_query(&query, &mut |_| ControlFlow::Break(()))
                .is_break()
        })
    }

    /// Hands every included path to `emit` (possibly more than once) until
    /// `emit` breaks.
    fn visit_included(
        &self,
        prim: usize,
        name: &str,
        emit: &mut dyn FnMut(String) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        self.visit_query(&self.query(prim, name), emit)
    }

    /// [`Self::visit_included`] for a query at hand.
    fn visit_query(
        &self,
        query: &MembershipQuery,
        emit: &mut dyn FnMut(String) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        match query.mode {
            MembershipMode::Relationship => self.expand_rules(query, emit),
            MembershipMode::Expression => self.search_expression(query, emit),
        }
    }

    fn expand_rules(
        &self,
        query: &MembershipQuery,
        emit: &mut dyn FnMut(String) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let has_excludes = query.has_excludes();
        for (path, rule) in &query.rules {
            let PathRule::Include(rule) = rule else {
                continue;
            };
            let properties = match rule {
                ExpansionRule::ExplicitOnly => {
                    if path.contains('.') {
                        if self.property_exists(path) {
                            emit(path.clone())?;
                        }
                    } else if let Some(id) = self.stage.prim_id(path)
                        && passes_default_predicate(&self.stage.prims[id])
                    {
                        emit(path.clone())?;
                    }
                    continue;
                }
                ExpansionRule::ExpandPrims => false,
                ExpansionRule::ExpandPrimsAndProperties => true,
                ExpansionRule::Unknown(_) => continue,
            };
            if path.contains('.') {
                if self.property_exists(path) {
                    emit(path.clone())?;
                }
                continue;
            }
            let own_start;
            let starts: &[usize] = if path == "/" {
                self.root_prims()
            } else {
                own_start = self.stage.prim_id(path);
                own_start.as_slice()
            };
            for &start in starts {
                let through_proxies = self.stage.prims[start].instance_proxy;
                let mut flow = ControlFlow::Continue(());
                self.walk_range(start, through_proxies, &mut |id| {
                    if flow.is_break() {
                        return false;
                    }
                    let prim_path = &self.stage.prims[id].path;
                    if has_excludes && !rule_map_includes(&query.rules, prim_path) {
                        return false;
                    }
                    flow = emit(prim_path.to_string());
                    if properties && flow.is_continue() {
                        for name in self.property_names(id).iter() {
                            let property = format!("{prim_path}.{name}");
                            if query.rules.get(&property) != Some(&PathRule::Exclude) {
                                flow = emit(property);
                                if flow.is_break() {
                                    break;
                                }
                            }
                        }
                    }
                    flow.is_continue()
                });
                flow?;
            }
        }
        ControlFlow::Continue(())
    }

    fn search_expression(
        &self,
        query: &MembershipQuery,
        emit: &mut dyn FnMut(String) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let with_properties = match query.expansion_rule {
            ExpansionRule::ExplicitOnly | ExpansionRule::ExpandPrims => false,
            ExpansionRule::ExpandPrimsAndProperties => true,
            ExpansionRule::Unknown(_) => return ControlFlow::Continue(()),
        };
        if query.expression.is_empty() {
            return ControlFlow::Continue(());
        }
        let Ok(matcher) = query.expression.link(&self.objects) else {
            return ControlFlow::Continue(());
        };
        let traversal = self.default_traversal();
        // Property names are looked up only when properties are searched.
        let names: Vec<Arc<Vec<String>>> = if with_properties {
            traversal
                .iter()
                .map(|&id| self.property_names(id))
                .collect()
        } else {
            Vec::new()
        };
        let objects: Vec<SearchObject<'_>> = traversal
            .iter()
            .enumerate()
            .map(|(index, &id)| SearchObject {
                path: &self.stage.prims[id].path,
                property_names: names.get(index).map_or(&[], |names| names.as_slice()),
            })
            .collect();
        matcher.visit_included(&objects, with_properties, &self.objects, emit)
    }

    /// `Usd.PrimRange(prim, default predicate)`: the prim and its
    /// descendants that pass, in pre-order; a failing prim's subtree is
    /// skipped, and so is one for which `visit` returns false. Instance
    /// proxies are visited only when the range starts at one.
    fn walk_range(
        &self,
        start: usize,
        through_proxies: bool,
        visit: &mut dyn FnMut(usize) -> bool,
    ) {
        let mut stack = vec![start];
        while let Some(id) = stack.pop() {
            let prim = &self.stage.prims[id];
            if !passes_default_predicate(prim) || (prim.instance_proxy && !through_proxies) {
                continue;
            }
            if !visit(id) {
                continue;
            }
            stack.extend(prim.children.iter().rev());
        }
    }

    fn root_prims(&self) -> &[usize] {
        self.roots.get_or_init(|| {
            self.stage
                .prims
                .iter()
                .enumerate()
                .filter(|(_, prim)| prim.parent.is_none())
                .map(|(id, _)| id)
                .collect()
        })
    }

    /// `stage.Traverse()`: prims passing the default predicate, in order.
    pub fn default_traversal(&self) -> &[usize] {
        self.traversal.get_or_init(|| {
            let mut order = Vec::new();
            for &root in self.root_prims() {
                self.walk_range(root, false, &mut |id| {
                    order.push(id);
                    true
                });
            }
            order
        })
    }

    /// `UsdPrim::GetPropertyNames`: authored and schema-defined, sorted.
    pub fn property_names(&self, prim: usize) -> Arc<Vec<String>> {
        if let Some(names) = lock(&self.property_names).get(&prim) {
            return Arc::clone(names);
        }
        let Some(p) = self.stage.prims.get(prim) else {
            return Arc::new(Vec::new());
        };
        let definition = self.objects.definition(prim);
        let mut names: BTreeSet<String> = definition.property_names().map(str::to_owned).collect();
        names.extend(self.stage.property_names(p).map(str::to_owned));
        let names = Arc::new(names.into_iter().collect::<Vec<_>>());
        lock(&self.property_names).insert(prim, Arc::clone(&names));
        names
    }

    fn property_exists(&self, path: &str) -> bool {
        let Some((prim, name)) = path.split_once('.') else {
            return false;
        };
        self.stage
            .prim_id(prim)
            .is_some_and(|id| self.property_names(id).iter().any(|n| n == name))
    }

    fn object_exists(&self, path: &str) -> bool {
        if path.contains('.') {
            self.property_exists(path)
        } else {
            self.stage.prim_id(path).is_some()
        }
    }
}

/// `collection:NAME:BASE`, or `collection:NAME` for an empty base. Concatenated, not
/// formatted: rules build these names for every collection of every light.
pub fn collection_property(name: &str, base: &str) -> String {
    if base.is_empty() {
        ["collection:", name].concat()
    } else {
        ["collection:", name, ":", base].concat()
    }
}

/// The instance name and base of a collection property name
/// (`collection:lightLink:includes` gives `("lightLink", "includes")`).
pub fn split_collection_property(name: &str) -> Option<(&str, &str)> {
    let rest = name.strip_prefix("collection:")?;
    let (instance, base) = rest.split_once(':').unwrap_or((rest, ""));
    (!instance.is_empty()).then_some((instance, base))
}

/// The strongest authored spec of a prim's property, with its layer.
pub fn strongest_spec<'a>(
    stage: &Stage<'a>,
    prim: &Prim<'a>,
    name: &str,
) -> Option<(LayerId, &'a PropertySpec)> {
    let property = stage.property(prim, name)?;
    let (opinion, spec) = property.specs[0];
    Some((prim.opinions[opinion].layer, spec))
}

/// The strongest authored default value of a prim's attribute: its layer,
/// slot and value (`Value::Blocked` for a block).
pub fn strongest_default<'a>(
    stage: &Stage<'a>,
    prim: &Prim<'a>,
    name: &str,
) -> Option<(LayerId, SlotRef<'a>, Option<Value>)> {
    let property = stage.property(prim, name)?;
    property.specs.iter().find_map(|&(opinion, spec)| {
        let (Some(slot), Some(type_name)) = (spec.default(), spec.type_name()) else {
            return None;
        };
        let layer = prim.opinions[opinion].layer;
        Some((layer, slot, stage.slot_value(layer, slot, type_name)))
    })
}

/// A resolved attribute opinion.
enum Resolved {
    Value(Value),
    Blocked,
    Unauthored,
}

fn is_token(value: &Value) -> bool {
    matches!(value, Value::Token(_))
}

fn is_bool(value: &Value) -> bool {
    matches!(value, Value::Bool(_))
}

/// `Usd.PrimDefaultPredicate`: active, loaded, defined and not abstract
/// (every payload is loaded here).
fn passes_default_predicate(prim: &Prim<'_>) -> bool {
    prim.active && prim.defined && !prim.is_abstract
}

/// `/World.collection:NAME` for a collection on `/World`.
pub fn collection_path(prim_path: &str, name: &str) -> String {
    [prim_path, ".collection:", name].concat()
}

/// `UsdCollectionAPI::IsCollectionAPIPath`: a property path whose name is
/// exactly `collection:NAME`; gives the prim path and NAME.
pub fn split_collection_path(path: &str) -> Option<(&str, &str)> {
    let (prim, property) = path.split_once('.')?;
    let name = property.strip_prefix("collection:")?;
    (!name.is_empty() && !name.contains(':')).then_some((prim, name))
}

/// The parent of a prim or property path; `None` for `/`.
fn parent_path(path: &str) -> Option<&str> {
    if path == "/" {
        return None;
    }
    if let Some((prim, _)) = path.split_once('.') {
        return Some(prim);
    }
    match path.rfind('/') {
        Some(0) => Some("/"),
        Some(at) => Some(&path[..at]),
        None => None,
    }
}

/// `_IsPathIncludedByRuleMap`: the nearest rule at or above the path
/// decides; an `explicitOnly` rule counts only for its own path, and a
/// property under a prim rule needs `expandPrimsAndProperties`.
fn rule_map_includes(rules: &BTreeMap<String, PathRule>, path: &str) -> bool {
    let is_property = path.contains('.');
    let mut current = Some(path);
    while let Some(at) = current {
        if let Some(rule) = rules.get(at) {
            let own = at == path;
            match rule {
                PathRule::Exclude => return false,
                PathRule::Include(ExpansionRule::ExplicitOnly) if own => return true,
                PathRule::Include(ExpansionRule::ExplicitOnly) => {}
                PathRule::Include(_) if !is_property || own || at.contains('.') => return true,
                PathRule::Include(ExpansionRule::ExpandPrimsAndProperties) => return true,
                PathRule::Include(_) => {}
            }
        }
        current = parent_path(at);
    }
    false
}

/// A cache's lock; a panic elsewhere leaves the cache usable (entries are
/// only ever inserted whole).
/// The answer cached under `key`, else computed (outside the lock: it may ask for other
/// collections' answers) and cached.
/// The instance name of an applied `CollectionAPI:NAME` entry (`split_schema_instance`
/// with the schema compared in place: every light asks for its collections many times).
fn collection_instance(schema: &str) -> Option<&str> {
    schema
        .strip_prefix(COLLECTION_API)?
        .strip_prefix(':')
        .filter(|instance| !instance.is_empty())
}

fn cached<T>(
    cache: &Cache<CollectionKey, Arc<T>>,
    key: CollectionKey,
    compute: impl FnOnce() -> T,
) -> Arc<T> {
    if let Some(answer) = lock(cache).get(&key) {
        return Arc::clone(answer);
    }
    let answer = Arc::new(compute());
    lock(cache).insert(key, Arc::clone(&answer));
    answer
}

fn lock<T>(mutex: &Mutex<T>) -> MutexGuard<'_, T> {
    mutex
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Which of a collection's own properties (`collection:NAME:BASE`) some opinion of a
/// prim authors, found in one pass over its properties.
struct AuthoredBases(u8);

impl AuthoredBases {
    /// The bases settings read, one bit each.
    const BASES: [&'static str; 6] = [
        "expansionRule",
        "mode",
        "includeRoot",
        "includes",
        "excludes",
        "membershipExpression",
    ];

    fn of(prim: &Prim, name: &str) -> Self {
        let mut bits = 0u8;
        for opinion in &prim.opinions {
            for property in opinion.spec.properties.iter() {
                let base = property
                    .name()
                    .strip_prefix("collection:")
                    .and_then(|rest| rest.strip_prefix(name))
                    .and_then(|rest| rest.strip_prefix(':'));
                if let Some(at) = base.and_then(|b| Self::BASES.iter().position(|k| *k == b)) {
                    bits |= 1 << at;
                }
            }
        }
        AuthoredBases(bits)
    }

    fn has(&self, base: &str) -> bool {
        Self::BASES
            .iter()
            .position(|k| *k == base)
            .is_some_and(|at| self.0 & (1 << at) != 0)
    }
}

/// See [`CollectionFacts::authors_collection`].
fn authors_collection(prim: &Prim, name: &str) -> bool {
    prim.opinions.iter().any(|opinion| {
        opinion.spec.properties.iter().any(|property| {
            property
                .name()
                .strip_prefix("collection:")
                .and_then(|rest| rest.strip_prefix(name))
                .is_some_and(|rest| rest.starts_with(':'))
        })
    })
}

/// The rootmost rules: those with no rule on an ancestor path.
pub fn rootmost_rules(rules: &BTreeMap<String, PathRule>) -> Vec<(&str, &PathRule)> {
    rules
        .iter()
        .filter(|(path, _)| {
            let mut ancestor = parent_path(path);
            while let Some(at) = ancestor {
                if rules.contains_key(at) {
                    return false;
                }
                ancestor = parent_path(at);
            }
            true
        })
        .map(|(path, rule)| (path.as_str(), rule))
        .collect()
}

/// Whether the rootmost rules are neither all excludes nor all includes
/// (`Validate`'s ambiguity test).
fn rootmost_rules_mixed(rules: &BTreeMap<String, PathRule>) -> bool {
    let rootmost = rootmost_rules(rules);
    rootmost.iter().any(|(_, rule)| **rule == PathRule::Exclude)
        && rootmost.iter().any(|(_, rule)| **rule != PathRule::Exclude)
}

/// What the collection predicate library reads about the composed stage.
pub struct StageObjects<'s, 'a> {
    stage: &'s Stage<'a>,
    registry: &'static SchemaRegistry,
    /// Each prim's shared definition (its applied schemas), looked up on first use.
    definitions: Vec<OnceLock<Arc<PrimDefinition<'static>>>>,
    /// The prim found last (a search hint).
    last_prim: AtomicUsize,
    /// (prim type, queried type, strict, answer) of `type_is_a`.
    type_answers: Mutex<Vec<(String, String, bool, bool)>>,
}

impl StageObjects<'_, '_> {
    /// `UsdPrim::GetAppliedSchemas` of a prim.
    fn applied(&self, id: usize) -> &[String] {
        self.definitions
            .get(id)
            .map_or(&[], |_| self.definition(id).applied_schemas())
    }

    /// The prim definition of prim `id`, which must exist.
    fn definition(&self, id: usize) -> &PrimDefinition<'static> {
        self.definitions[id].get_or_init(|| {
            let prim = &self.stage.prims[id];
            self.registry
                .definition(&prim.schema_type, &prim.api_schemas)
        })
    }

    /// The prim at `path`. Searches ask about prims in traversal order, so
    /// the prim after the last one found, or one of its ancestors, is tried
    /// before the path index.
    fn prim(&self, path: &str) -> Option<(usize, &Prim<'_>)> {
        let prims = &self.stage.prims;
        let last = self.last_prim.load(Ordering::Relaxed);
        let mut candidate = Some(last + 1).filter(|&next| next < prims.len());
        if prims.get(last).is_some_and(|p| p.path == path) {
            candidate = Some(last);
        }
        while let Some(id) = candidate {
            let prim = &prims[id];
            if prim.path == path {
                self.last_prim.store(id, Ordering::Relaxed);
                return Some((id, prim));
            }
            // Only an ancestor's path is a prefix of a descendant's.
            candidate = prim.parent.filter(|_| prim.path.len() > path.len());
        }
        let id = self.stage.prim_id(path)?;
        self.last_prim.store(id, Ordering::Relaxed);
        Some((id, &prims[id]))
    }

    /// Whether the prim's parent is a group (the pseudo-root is one).
    fn parent_is_group(&self, prim: &Prim<'_>) -> bool {
        match prim.parent {
            None => true,
            Some(parent) => self.is_group_id(parent),
        }
    }

    fn is_group_id(&self, id: usize) -> bool {
        let prim = &self.stage.prims[id];
        prim.kind
            .as_deref()
            .is_some_and(|kind| self.kind_is_a(kind, "group"))
            && self.parent_is_group(prim)
    }
}

impl ObjectFacts for StageObjects<'_, '_> {
    fn is_abstract(&self, prim: &str) -> bool {
        self.prim(prim).is_some_and(|(_, p)| p.is_abstract)
    }

    fn is_defined(&self, prim: &str) -> bool {
        prim == "/" || self.prim(prim).is_some_and(|(_, p)| p.defined)
    }

    fn is_model(&self, prim: &str) -> bool {
        if prim == "/" {
            return true;
        }
        self.prim(prim).is_some_and(|(_, p)| {
            p.kind
                .as_deref()
                .is_some_and(|kind| self.kind_is_a(kind, "model"))
                && self.parent_is_group(p)
        })
    }

    fn is_group(&self, prim: &str) -> bool {
        prim == "/" || self.prim(prim).is_some_and(|(id, _)| self.is_group_id(id))
    }

    fn kind(&self, prim: &str) -> Option<String> {
        self.prim(prim).and_then(|(_, p)| p.kind.clone())
    }

    fn specifier(&self, prim: &str) -> Specifier {
        match self.prim(prim).map(|(_, p)| p.specifier) {
            Some(SpecSpecifier::Over) => Specifier::Over,
            Some(SpecSpecifier::Class) => Specifier::Class,
            _ => Specifier::Def,
        }
    }

    fn type_is_a(&self, prim: &str, type_name: &str, strict: bool) -> bool {
        let Some((_, p)) = self.prim(prim) else {
            return false;
        };
        // A stage has few distinct type names: remember each answer.
        let mut answers = lock(&self.type_answers);
        if let Some((.., answer)) = answers.iter().find(|(prim_type, query, s, _)| {
            *s == strict && *prim_type == p.type_name && query == type_name
        }) {
            return *answer;
        }
        // Only a concrete typed schema gives a prim a schema type.
        let typed = self
            .registry
            .schema(&p.type_name)
            .is_some_and(|info| info.kind == SchemaKind::ConcreteTyped);
        let answer = typed
            && self.registry.schema(type_name).is_some()
            && if strict {
                p.type_name == type_name
            } else {
                self.registry.is_a(&p.type_name, type_name)
            };
        answers.push((p.type_name.clone(), type_name.to_owned(), strict, answer));
        answer
    }

    fn has_api(&self, prim: &str, api: &str, instance: Option<&str>) -> bool {
        let Some((id, _)) = self.prim(prim) else {
            return false;
        };
        let multiple = self
            .registry
            .schema(api)
            .is_some_and(|info| info.kind == SchemaKind::MultipleApplyApi);
        self.applied(id).iter().any(|schema| {
            let (name, applied_instance) = split_schema_instance(schema);
            name == api
                && match instance {
                    Some(instance) => multiple && applied_instance == instance,
                    None => true,
                }
        })
    }

    fn variant_selection(&self, prim: &str, set: &str) -> Option<String> {
        let (_, p) = self.prim(prim)?;
        p.opinions.iter().find_map(|opinion| {
            match &opinion.spec.fields.get("variantSelection")?.value {
                crate::usda::model::FieldValue::Map(entries) => entries
                    .iter()
                    .find(|(name, _)| name == set)
                    .map(|(_, selection)| selection.clone()),
                _ => None,
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rules(entries: &[(&str, PathRule)]) -> BTreeMap<String, PathRule> {
        entries
            .iter()
            .map(|(path, rule)| ((*path).to_owned(), rule.clone()))
            .collect()
    }

    #[test]
    fn rule_map_membership_follows_the_nearest_rule() {
        let map = rules(&[
            ("/W", PathRule::Include(ExpansionRule::ExpandPrims)),
            ("/W/B", PathRule::Exclude),
            ("/W/B/D", PathRule::Include(ExpansionRule::ExplicitOnly)),
            (
                "/P",
                PathRule::Include(ExpansionRule::ExpandPrimsAndProperties),
            ),
        ]);
        assert!(rule_map_includes(&map, "/W/A"));
        assert!(!rule_map_includes(&map, "/W/B"));
        assert!(rule_map_includes(&map, "/W/B/D"));
        assert!(!rule_map_includes(&map, "/W/B/D/E"));
        assert!(!rule_map_includes(&map, "/W/A.size"));
        assert!(rule_map_includes(&map, "/P/Q.size"));
        assert!(!rule_map_includes(&map, "/Other"));
        assert!(!rule_map_includes(&map, "/"));
    }

    #[test]
    fn mixed_rootmost_rules_are_ambiguous() {
        let map = rules(&[
            ("/W/B", PathRule::Exclude),
            ("/C", PathRule::Include(ExpansionRule::ExpandPrims)),
        ]);
        assert!(rootmost_rules_mixed(&map));
        let nested = rules(&[
            ("/W", PathRule::Include(ExpansionRule::ExpandPrims)),
            ("/W/B", PathRule::Exclude),
        ]);
        assert!(!rootmost_rules_mixed(&nested));
    }

    #[test]
    fn collection_paths_name_exactly_one_instance() {
        assert_eq!(
            split_collection_path("/L.collection:lightLink"),
            Some(("/L", "lightLink"))
        );
        assert_eq!(
            split_collection_path("/L.collection:lightLink:includes"),
            None
        );
        assert_eq!(split_collection_path("/L.collection:"), None);
        assert_eq!(split_collection_path("/L"), None);
        assert_eq!(parent_path("/A"), Some("/"));
        assert_eq!(parent_path("/A/B.x"), Some("/A/B"));
        assert_eq!(parent_path("/"), None);
    }
}
