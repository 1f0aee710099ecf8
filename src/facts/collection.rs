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

use std::borrow::Cow;
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::hash::BuildHasherDefault;
use std::ops::{ControlFlow, Deref};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

use crate::compose::{LayerId, OpinionSpecs, Prim, ResolvedProperty, Stage};
use crate::facts::path_expression::{ObjectFacts, PathExpression, SearchObject, Specifier};
use crate::schema::{PrimDefinition, SchemaKind, SchemaRegistry, split_schema_instance};
use crate::usda::model::{PropertySpec, SlotRef, Specifier as SpecSpecifier};
use crate::usda::names::{NameHasher, same_short_text};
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
    /// The complete (absolute, reference-free) expression, for expression mode (the
    /// empty expression matches nothing), and whether resolving it met a cycle: shared
    /// with the cache of resolved expressions, not copied.
    resolved: Arc<ResolvedExpression>,
    /// Cycles met while building the query.
    pub include_cycle: bool,
    /// Whether the membership is non-empty, once asked: the answer depends on the query
    /// and the stage alone, and the lights sharing their schemas' fallback query (most
    /// lights) would each walk the stage again for it.
    includes_anything: OnceLock<bool>,
}

impl MembershipQuery {
    /// The complete expression (see `resolved`).
    fn expression(&self) -> &PathExpression {
        &self.resolved.expression
    }

    fn has_excludes(&self) -> bool {
        self.rules.values().any(|rule| *rule == PathRule::Exclude)
    }
}

/// A collection's identity: prim id and instance name.
type CollectionKey = (usize, String);

/// An answer of the facts: kept for as long as the facts last (a collection nothing
/// authors: its answers are small and every prim of its definition shares them, so they
/// are read in place, without touching a count both threads share), or shared with the
/// cache of an authored collection, which [`CollectionFacts::forget_cached`] may empty.
pub enum Answer<'f, T> {
    Kept(&'f T),
    Shared(Arc<T>),
}

impl<T> Deref for Answer<'_, T> {
    type Target = T;

    fn deref(&self) -> &T {
        match self {
            Answer::Kept(answer) => answer,
            Answer::Shared(answer) => answer,
        }
    }
}

/// The answers about a collection no opinion authors, on the prims of one definition:
/// each filled by the first thread that asks, while any other asking for it waits (the
/// linking rules walk the collections in the same order on both threads, and answers
/// computed outside any lock were computed twice, a third of them).
#[derive(Default)]
struct UnauthoredAnswers {
    settings: OnceLock<CollectionSettings>,
    query: OnceLock<MembershipQuery>,
}

/// A collection a definition applies, and its answers where nothing authors it.
struct AppliedCollection {
    name: Box<str>,
    unauthored: UnauthoredAnswers,
}

/// Collection facts over one composed stage. Cheap to create; queries are
/// built on first use and cached.
pub struct CollectionFacts<'s, 'a> {
    stage: &'s Stage<'a>,
    objects: StageObjects<'s, 'a>,
    traversal: OnceLock<Vec<usize>>,
    /// The default traversal's prims as an expression search reads them, without
    /// properties.
    search_prims: OnceLock<Vec<SearchObject<'s>>>,
    roots: OnceLock<Vec<usize>>,
    authored: OnceLock<CollectionProperties<'a>>,
    property_names: Mutex<HashMap<usize, Arc<Vec<String>>, BuildHasherDefault<NameHasher>>>,
    /// The collections each definition applies, by definition number (see
    /// [`NumberedDefinition`]), with the answers for where no opinion authors anything:
    /// those depend on the schema fallbacks alone, so every light with the same schemas
    /// shares them, found without a lock or a hash. An authored collection takes what it
    /// does not author from these settings too.
    applied_collections: Box<[Box<[AppliedCollection]>]>,
    /// The resolved expression of a collection without one, shared by every such query.
    nothing: Arc<ResolvedExpression>,
}

/// The collections a query's rules are being gathered from: the one asked about and the
/// included ones on the way to the current one. Including any of them again is a cycle.
struct IncludeChain<'q> {
    /// The collection asked about, as its prim path and instance name: compared in
    /// parts, its path is not built for every query.
    own: (&'q str, &'q str),
    /// The included collections' paths, outermost first.
    included: Vec<String>,
}

impl IncludeChain<'_> {
    /// Whether `target` (the path of collection `name` on prim `owner`) is on the chain.
    fn contains(&self, owner: &str, name: &str, target: &str) -> bool {
        self.own == (owner, name) || self.included.iter().any(|link| link == target)
    }
}

/// A collection's complete expression and whether resolving it met a cycle.
#[derive(Clone, Debug)]
struct ResolvedExpression {
    expression: PathExpression,
    cycle: bool,
}

impl<'s, 'a> CollectionFacts<'s, 'a> {
    /// Facts for `stage`, asking the schema registry for every prim's definition.
    pub fn for_stage(stage: &'s Stage<'a>) -> Self {
        Self::with_definitions(stage, &[])
    }

    /// Facts for `stage` whose prims' definitions, in prim order, are known already
    /// (the lint context has them): the rest are asked of the schema registry.
    pub fn with_definitions(
        stage: &'s Stage<'a>,
        definitions: &[Arc<PrimDefinition<'static>>],
    ) -> Self {
        let registry = SchemaRegistry::get();
        // Prims share a few definitions, and neighbours mostly the same one: each distinct
        // definition (by address) is numbered, with a place for its collections' answers.
        let mut numbers: HashMap<usize, u32, BuildHasherDefault<NameHasher>> = HashMap::default();
        let mut applied_collections: Vec<Box<[AppliedCollection]>> = Vec::new();
        let mut last: Option<(usize, u32)> = None;
        let numbered = stage
            .prims
            .iter()
            .enumerate()
            .map(|(id, prim)| {
                let definition = definitions.get(id).map_or_else(
                    || registry.definition(prim.schema_type, &prim.api_schemas),
                    Arc::clone,
                );
                let address = Arc::as_ptr(&definition) as usize;
                let number = match last {
                    Some((seen, number)) if seen == address => number,
                    _ => *numbers.entry(address).or_insert_with(|| {
                        let applied = definition.applied_schemas().iter();
                        let collections = applied.filter_map(|schema| collection_instance(schema));
                        applied_collections.push(
                            collections
                                .map(|name| AppliedCollection {
                                    name: name.into(),
                                    unauthored: UnauthoredAnswers::default(),
                                })
                                .collect(),
                        );
                        (applied_collections.len() - 1) as u32
                    }),
                };
                last = Some((address, number));
                NumberedDefinition { definition, number }
            })
            .collect();
        CollectionFacts {
            stage,
            objects: StageObjects {
                stage,
                registry,
                definitions: numbered,
                last_prim: AtomicUsize::new(0),
                type_answers: Mutex::new(Vec::new()),
            },
            traversal: OnceLock::new(),
            search_prims: OnceLock::new(),
            roots: OnceLock::new(),
            authored: OnceLock::new(),
            property_names: Mutex::default(),
            applied_collections: applied_collections.into(),
            nothing: Arc::new(ResolvedExpression {
                expression: PathExpression::nothing(),
                cycle: false,
            }),
        }
    }

    /// Empties the caches of authored collections' answers and of property names: the
    /// memory goes, and a later ask computes the same answer again. For when the rules
    /// that ask are done. (The answers of collections nothing authors stay: a few per
    /// definition.)
    pub fn forget_cached(&self) {
        *lock(&self.property_names) = HashMap::default();
        if let Some(authored) = self.authored.get() {
            authored.answers.iter().for_each(AuthoredAnswers::forget);
        }
    }

    /// What the path expression predicates read about this stage.
    pub fn objects(&self) -> &StageObjects<'s, 'a> {
        &self.objects
    }

    /// The instance names of the collections applied to a prim, in applied
    /// order (`UsdCollectionAPI::GetAllCollections`).
    pub fn collection_names(&self, prim: usize) -> impl Iterator<Item = &str> {
        self.objects
            .applied(prim)
            .iter()
            .filter_map(|schema| collection_instance(schema))
    }

    /// Whether the collection `name` is applied to the prim (one of
    /// [`Self::collection_names`], without gathering them).
    pub fn has_collection(&self, prim: usize, name: &str) -> bool {
        prim < self.stage.prims.len() && self.unauthored_answers(prim, name).is_some()
    }

    /// The answers about collection `name` on prim `prim` (which exists) for where no
    /// opinion authors it: None when the prim's definition does not apply it. Every linking
    /// rule asks of every light: its definition's two or three collections are told apart
    /// by length before any text is compared.
    fn unauthored_answers(&self, prim: usize, name: &str) -> Option<&UnauthoredAnswers> {
        let numbered = &self.objects.definitions[prim];
        self.applied_collections[numbered.number as usize]
            .iter()
            .find(|collection| same_short_text(collection.name.as_bytes(), name.as_bytes()))
            .map(|collection| &collection.unauthored)
    }

    /// The collection's settings, resolved on the composed stage (kept beside the
    /// collection's first authored property, or by definition where no opinion authors
    /// the collection; an instance name holding `:` is resolved on every ask); an unknown
    /// prim id gives the settings of a collection nothing authors.
    pub fn settings(&self, prim: usize, name: &str) -> Answer<'_, CollectionSettings> {
        self.settings_as(prim, name, self.authoring_of(prim, name))
    }

    /// [`Self::settings`], where the prim's authoring of the collection is known.
    fn settings_as(
        &self,
        prim: usize,
        name: &str,
        authoring: Option<Authoring<'_>>,
    ) -> Answer<'_, CollectionSettings> {
        let Some(authoring) = authoring else {
            return Answer::Shared(Arc::new(CollectionSettings {
                expansion_rule: ExpansionRule::ExpandPrims,
                include_root: false,
                include_root_is_fallback: true,
                mode: Mode::Automatic,
                includes: Vec::new(),
                excludes: Vec::new(),
                expression: None,
            }));
        };
        let resolve = || {
            let fallbacks = self.fallback_settings(prim, name);
            self.resolve_settings(&self.stage.prims[prim], name, &fallbacks)
        };
        match authoring {
            Authoring::Nothing => self.fallback_settings(prim, name),
            Authoring::Cached(answers) => Answer::Shared(filled(&answers.settings, resolve)),
            Authoring::Uncached => Answer::Shared(Arc::new(resolve())),
        }
    }

    /// The settings of collection `name` on prim `prim` (which exists) where nothing is
    /// authored, kept by definition.
    fn fallback_settings(&self, prim: usize, name: &str) -> Answer<'_, CollectionSettings> {
        match self.unauthored_answers(prim, name) {
            Some(answers) => Answer::Kept(
                answers
                    .settings
                    .get_or_init(|| self.schema_settings(prim, name)),
            ),
            None => Answer::Shared(Arc::new(self.schema_settings(prim, name))),
        }
    }

    /// The settings of collection `name` on prim `prim` where nothing is authored: the
    /// prim definition's fallbacks.
    fn schema_settings(&self, prim: usize, name: &str) -> CollectionSettings {
        let definition = self.objects.definition(prim);
        let fallback = |base: &str| {
            definition
                .property(&collection_property(name, base))
                .and_then(|def| def.fallback())
        };
        let token = |base: &str| match fallback(base) {
            Some(Value::Token(token)) => Some(token.as_str()),
            _ => None,
        };
        let (include_root, include_root_is_fallback) = match fallback("includeRoot") {
            Some(Value::Bool(value)) => (*value, true),
            _ => (false, true),
        };
        CollectionSettings {
            expansion_rule: expansion_rule(token("expansionRule")),
            include_root,
            include_root_is_fallback,
            mode: mode(token("mode")),
            includes: Vec::new(),
            excludes: Vec::new(),
            expression: None,
        }
    }

    /// The settings of a collection some opinion of `p` authors; what no opinion gives a
    /// value of its type comes from `fallbacks`.
    fn resolve_settings(
        &self,
        p: &Prim<'a>,
        name: &str,
        fallbacks: &CollectionSettings,
    ) -> CollectionSettings {
        let own = OwnProperties::of(p, name);
        let token = |base: &str| {
            own.get(base)
                .map(|property| self.resolve(p, property, is_token))
        };
        let expansion_rule = match token("expansionRule") {
            Some(Resolved::Value(Value::Token(token))) => expansion_rule(Some(&token)),
            Some(Resolved::Value(_) | Resolved::Blocked) => expansion_rule(None),
            Some(Resolved::Unauthored) | None => fallbacks.expansion_rule.clone(),
        };
        let mode = match token("mode") {
            Some(Resolved::Value(Value::Token(token))) => self::mode(Some(&token)),
            Some(Resolved::Value(_) | Resolved::Blocked) => Mode::Automatic,
            Some(Resolved::Unauthored) | None => fallbacks.mode,
        };
        let include_root = own
            .get("includeRoot")
            .map(|property| self.resolve(p, property, is_bool));
        let (include_root, include_root_is_fallback) = match include_root {
            Some(Resolved::Value(Value::Bool(value))) => (value, false),
            Some(Resolved::Value(_) | Resolved::Blocked) => (false, false),
            Some(Resolved::Unauthored) | None => {
                (fallbacks.include_root, fallbacks.include_root_is_fallback)
            }
        };
        let targets = |base: &str| {
            own.get(base)
                .map(|property| self.stage.targets(p, property))
                .unwrap_or_default()
        };
        let expression = own
            .get("membershipExpression")
            .and_then(|property| self.composed_expression_of(p, property));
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

    /// `UsdCollectionAPI::ComputeMembershipQuery`, kept as [`Self::settings`] are.
    pub fn query(&self, prim: usize, name: &str) -> Answer<'_, MembershipQuery> {
        self.query_as(prim, name, self.authoring_of(prim, name))
    }

    /// [`Self::query`], where the prim's authoring of the collection is known.
    fn query_as(
        &self,
        prim: usize,
        name: &str,
        authoring: Option<Authoring<'_>>,
    ) -> Answer<'_, MembershipQuery> {
        let compute = || self.compute_query(prim, name, authoring);
        match authoring {
            Some(Authoring::Nothing) => match self.unauthored_answers(prim, name) {
                Some(answers) => Answer::Kept(answers.query.get_or_init(compute)),
                None => Answer::Shared(Arc::new(compute())),
            },
            Some(Authoring::Cached(answers)) => Answer::Shared(filled(&answers.query, compute)),
            None | Some(Authoring::Uncached) => Answer::Shared(Arc::new(compute())),
        }
    }

    fn compute_query(
        &self,
        prim: usize,
        name: &str,
        authoring: Option<Authoring<'_>>,
    ) -> MembershipQuery {
        let settings = self.settings_as(prim, name, authoring);
        let prim_path = self.stage.prims.get(prim).map_or("/", |p| p.path.as_str());
        let mut chain = IncludeChain {
            own: (prim_path, name),
            included: Vec::new(),
        };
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
        // Without an expression of its own there is nothing to resolve.
        let resolved = match &settings.expression {
            None => Arc::clone(&self.nothing),
            Some(own) => {
                self.resolved_expression_as(prim, name, authoring, &mut Vec::new(), &|_| {
                    Some(Cow::Borrowed(own))
                })
            }
        };
        MembershipQuery {
            rules,
            included_collections,
            mode,
            expansion_rule: settings.expansion_rule.clone(),
            resolved,
            include_cycle,
            includes_anything: OnceLock::new(),
        }
    }

    /// `_ComputeMembershipQueryImpl`: adds the collection's rules to `rules`,
    /// recursing into included collections (each read whatever its mode).
    fn gather_rules(
        &self,
        settings: &CollectionSettings,
        chain: &mut IncludeChain<'_>,
        rules: &mut BTreeMap<String, PathRule>,
        included_collections: &mut BTreeSet<String>,
        cycle: &mut bool,
    ) {
        let root = settings.include_root && settings.expansion_rule != ExpansionRule::ExplicitOnly;
        let includes = settings.includes.iter().map(String::as_str);
        for target in includes.chain(root.then_some("/")) {
            let Some((owner, other)) = split_collection_path(target) else {
                rules.insert(
                    target.to_owned(),
                    PathRule::Include(settings.expansion_rule.clone()),
                );
                continue;
            };
            if chain.contains(owner, other, target) {
                *cycle = true;
                continue;
            }
            let Some(owner_id) = self.stage.prim_id(owner) else {
                continue;
            };
            let other_settings = self.settings(owner_id, other);
            chain.included.push(target.to_owned());
            let mut other_rules = BTreeMap::new();
            let mut other_collections = BTreeSet::new();
            self.gather_rules(
                &other_settings,
                chain,
                &mut other_rules,
                &mut other_collections,
                cycle,
            );
            chain.included.pop();
            rules.extend(other_rules);
            included_collections.insert(target.to_owned());
            included_collections.extend(other_collections);
        }
        for target in &settings.excludes {
            rules.insert(target.clone(), PathRule::Exclude);
        }
    }

    /// The collection's expression made absolute at its prim with its
    /// references resolved (recursively; a cycle resolves to nothing).
    /// `composed` gives the collection's composed expression: borrowed when the caller has
    /// it at hand, else parsed from the opinions.
    fn resolved_expression<'e>(
        &self,
        prim: usize,
        name: &str,
        chain: &mut Vec<CollectionKey>,
        composed: &dyn Fn(&Prim<'a>) -> Option<Cow<'e, PathExpression>>,
    ) -> Arc<ResolvedExpression> {
        self.resolved_expression_as(prim, name, self.authoring_of(prim, name), chain, composed)
    }

    /// [`Self::resolved_expression`], where the prim's authoring of the collection is known.
    fn resolved_expression_as<'e>(
        &self,
        prim: usize,
        name: &str,
        authoring: Option<Authoring<'_>>,
        chain: &mut Vec<CollectionKey>,
        composed: &dyn Fn(&Prim<'a>) -> Option<Cow<'e, PathExpression>>,
    ) -> Arc<ResolvedExpression> {
        let (Some(p), Some(authoring)) = (self.stage.prims.get(prim), authoring) else {
            return Arc::clone(&self.nothing);
        };
        // A collection nothing authors has no expression; one named oddly is not cached.
        let answers = match authoring {
            Authoring::Nothing => return Arc::clone(&self.nothing),
            Authoring::Cached(answers) => Some(answers),
            Authoring::Uncached => None,
        };
        if let Some(resolved) = answers.and_then(|answers| lock(&answers.expression).clone()) {
            return resolved;
        }
        // Without an expression there is nothing to resolve, or to cache.
        let Some(composed) = composed(p) else {
            return Arc::clone(&self.nothing);
        };
        let absolute = composed.absolute(&p.path);
        chain.push((prim, name.to_owned()));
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
                self.composed_expression(owner, &attribute).map(Cow::Owned)
            });
            cycle |= resolved.cycle;
            Some(resolved.expression.clone())
        });
        chain.pop();
        let resolved = Arc::new(ResolvedExpression { expression, cycle });
        // Results reached through a cycle depend on where the walk started.
        match answers {
            Some(answers) if !cycle => {
                Arc::clone(lock(&answers.expression).get_or_insert(resolved))
            }
            _ => resolved,
        }
    }

    /// The `membershipExpression` value: opinions of type pathExpression,
    /// strongest first until a block, each composed over the weaker ones.
    fn composed_expression(&self, prim: &Prim<'a>, attribute: &str) -> Option<PathExpression> {
        self.composed_expression_of(prim, &self.stage.property(prim, attribute)?)
    }

    /// [`Self::composed_expression`] of the property at hand.
    fn composed_expression_of(
        &self,
        prim: &Prim<'a>,
        property: &ResolvedProperty<'a>,
    ) -> Option<PathExpression> {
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
    fn resolve(
        &self,
        prim: &Prim<'a>,
        property: &ResolvedProperty<'a>,
        accept: fn(&Value) -> bool,
    ) -> Resolved {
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
        prim < self.stage.prims.len() && !matches!(self.authoring(prim, name), Authoring::Nothing)
    }

    /// Whether any opinion of prim `prim` (which exists) authors collection `name`, and
    /// where its answers are kept. Every rule asks it of every collection of every light:
    /// the stage's collection properties are found once, and an authored collection's
    /// answers sit at its first property's position among them (no hash, no name copied).
    fn authoring(&self, prim: usize, name: &str) -> Authoring<'_> {
        let authored = self.authored();
        let start = authored.starts[prim] as usize;
        // Every name here starts `collection:`; the byte after the instance name tells most
        // properties apart (`lightLink` from `shadowLink`) before the name is compared.
        let (from, to) = ("collection:".len(), "collection:".len() + name.len());
        let Some(at) = authored.of_prim(prim).iter().position(|property| {
            let property = property.as_bytes();
            property.get(to) == Some(&b':') && same_short_text(&property[from..to], name.as_bytes())
        }) else {
            return Authoring::Nothing;
        };
        // `collection:a:b:c` is the first property of both `a` and `a:b`: the position
        // tells instances apart only when their names hold no `:` (nearly always).
        if name.bytes().any(|byte| byte == b':') {
            return Authoring::Uncached;
        }
        Authoring::Cached(&authored.answers[start + at])
    }

    /// [`Self::authoring`], None for a prim id the stage does not have.
    fn authoring_of(&self, prim: usize, name: &str) -> Option<Authoring<'_>> {
        (prim < self.stage.prims.len()).then(|| self.authoring(prim, name))
    }

    /// The names of the prim's authored collection properties (`collection:...`), in
    /// `Stage::property_names` order: what the linking rules look for among all of a
    /// prim's properties, found once for the stage.
    pub fn collection_properties(&self, prim: usize) -> impl Iterator<Item = &'a str> + '_ {
        self.authored().of_prim(prim).iter().copied()
    }

    /// The ids of the prims some opinion of which authors a collection property, in
    /// order: the only prims with a collection [`Self::authors_collection`] is true for.
    pub fn prims_authoring_collections(&self) -> impl Iterator<Item = usize> + '_ {
        let starts = &self.authored().starts;
        (0..self.stage.prims.len()).filter(|&id| starts[id] < starts[id + 1])
    }

    fn authored(&self) -> &CollectionProperties<'a> {
        self.authored
            .get_or_init(|| CollectionProperties::of(self.stage))
    }

    /// `UsdCollectionAPI::Validate`: every problem found (empty when valid).
    pub fn validate(&self, prim: usize, name: &str) -> Vec<ValidationProblem> {
        let mut problems = Vec::new();
        // Fallbacks are valid tokens and name no targets: nothing to find.
        let authoring = self.authoring_of(prim, name);
        if matches!(authoring, None | Some(Authoring::Nothing)) {
            return problems;
        }
        // The query is cached and carries the collection's own expansion rule.
        let query = self.query_as(prim, name, authoring);
        if let ExpansionRule::Unknown(token) = &query.expansion_rule {
            problems.push(ValidationProblem::InvalidExpansionRule(token.clone()));
        }
        if query.include_cycle {
            problems.push(ValidationProblem::IncludeCycle);
        }
        if query.resolved.cycle {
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
                        .expression()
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
            included.insert(path.to_owned());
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
        emit: &mut dyn FnMut(&str) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        self.visit_query(&self.query(prim, name), emit)
    }

    /// [`Self::visit_included`] for a query at hand.
    fn visit_query(
        &self,
        query: &MembershipQuery,
        emit: &mut dyn FnMut(&str) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        match query.mode {
            MembershipMode::Relationship => self.expand_rules(query, emit),
            MembershipMode::Expression => self.search_expression(query, emit),
        }
    }

    fn expand_rules(
        &self,
        query: &MembershipQuery,
        emit: &mut dyn FnMut(&str) -> ControlFlow<()>,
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
                            emit(path)?;
                        }
                    } else if let Some(id) = self.stage.prim_id(path)
                        && passes_default_predicate(&self.stage.prims[id])
                    {
                        emit(path)?;
                    }
                    continue;
                }
                ExpansionRule::ExpandPrims => false,
                ExpansionRule::ExpandPrimsAndProperties => true,
                ExpansionRule::Unknown(_) => continue,
            };
            if path.contains('.') {
                if self.property_exists(path) {
                    emit(path)?;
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
                    flow = emit(prim_path);
                    if properties && flow.is_continue() {
                        for name in self.property_names(id).iter() {
                            let property = format!("{prim_path}.{name}");
                            if query.rules.get(&property) != Some(&PathRule::Exclude) {
                                flow = emit(&property);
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
        emit: &mut dyn FnMut(&str) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let with_properties = match query.expansion_rule {
            ExpansionRule::ExplicitOnly | ExpansionRule::ExpandPrims => false,
            ExpansionRule::ExpandPrimsAndProperties => true,
            ExpansionRule::Unknown(_) => return ControlFlow::Continue(()),
        };
        if query.expression().is_empty() {
            return ControlFlow::Continue(());
        }
        let Ok(matcher) = query.expression().link(&self.objects) else {
            return ControlFlow::Continue(());
        };
        if !with_properties {
            // The prims alone are the same for every search: listed once, not for every
            // expression-mode collection asked about.
            let prims = self.search_prims.get_or_init(|| {
                self.default_traversal()
                    .iter()
                    .map(|&id| SearchObject {
                        path: &self.stage.prims[id].path,
                        property_names: &[],
                    })
                    .collect()
            });
            return matcher.visit_included(prims, false, &self.objects, emit);
        }
        let traversal = self.default_traversal();
        let names: Vec<Arc<Vec<String>>> = traversal
            .iter()
            .map(|&id| self.property_names(id))
            .collect();
        let objects: Vec<SearchObject<'_>> = traversal
            .iter()
            .zip(&names)
            .map(|(&id, names)| SearchObject {
                path: &self.stage.prims[id].path,
                property_names: names,
            })
            .collect();
        matcher.visit_included(&objects, true, &self.objects, emit)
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
/// (`collection:lightLink:includes` gives `("lightLink", "includes")`), cut at the first
/// `:` found byte by byte (as [`split_property_path`] is): the linking rules split every
/// collection property of the stage.
pub fn split_collection_property(name: &str) -> Option<(&str, &str)> {
    let rest = name.strip_prefix("collection:")?;
    let (instance, base) = match rest.bytes().position(|byte| byte == b':') {
        Some(at) => (&rest[..at], &rest[at + 1..]),
        None => (rest, ""),
    };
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

/// `UsdCollectionAPI::IsCollectionAPIPath`: a property path whose name is
/// exactly `collection:NAME`; gives the prim path and NAME.
pub fn split_collection_path(path: &str) -> Option<(&str, &str)> {
    let (prim, property) = split_property_path(path)?;
    Some((prim, collection_name(property)?))
}

/// NAME of a property named exactly `collection:NAME`.
pub fn collection_name(property: &str) -> Option<&str> {
    let name = property.strip_prefix("collection:")?;
    (!name.is_empty() && !name.as_bytes().contains(&b':')).then_some(name)
}

/// The prim path and the property name of a property path (`/A.x` gives `("/A", "x")`),
/// cut at the first `.`, found byte by byte: a char search cost more than the few bytes
/// of a prim path it reads, for every target of every collection.
pub fn split_property_path(path: &str) -> Option<(&str, &str)> {
    let at = path.bytes().position(|byte| byte == b'.')?;
    Some((&path[..at], &path[at + 1..]))
}

/// The parent of a prim or property path; `None` for `/`.
fn parent_path(path: &str) -> Option<&str> {
    if path == "/" {
        return None;
    }
    if let Some((prim, _)) = split_property_path(path) {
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

/// The instance name of an applied `CollectionAPI:NAME` entry (`split_schema_instance`
/// with the schema compared in place: every light asks for its collections many times).
fn collection_instance(schema: &str) -> Option<&str> {
    schema
        .strip_prefix(COLLECTION_API)?
        .strip_prefix(':')
        .filter(|instance| !instance.is_empty())
}

/// The answer in `cell`, else computed (while another thread asking for it waits: the
/// computation asks other cells, never this one, nor one whose computation asks this
/// one) and kept.
fn filled<T>(cell: &Mutex<Option<Arc<T>>>, compute: impl FnOnce() -> T) -> Arc<T> {
    let mut answer = lock(cell);
    Arc::clone(answer.get_or_insert_with(|| Arc::new(compute())))
}

/// A cache's lock; a panic elsewhere leaves the cache usable (a slot is only ever filled
/// whole).
fn lock<T>(mutex: &Mutex<T>) -> MutexGuard<'_, T> {
    mutex
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// The resolved expansion rule of a token (`expandPrims` when none is usable).
fn expansion_rule(token: Option<&str>) -> ExpansionRule {
    token
        .filter(|token| !token.is_empty())
        .map_or(ExpansionRule::ExpandPrims, ExpansionRule::from_token)
}

/// The mode a token names (`automatic` for none and for unknown tokens).
fn mode(token: Option<&str>) -> Mode {
    match token {
        Some("relationship") => Mode::Relationship,
        Some("expression") => Mode::Expression,
        _ => Mode::Automatic,
    }
}

/// A collection's own properties (`collection:NAME:BASE`) on a prim, across its
/// opinions (strongest first), found in one pass over the opinions' properties: most
/// collections author two or three, and the others are not looked up in every opinion
/// one name at a time, nor their names built.
struct OwnProperties<'a>([Option<ResolvedProperty<'a>>; 6]);

impl<'a> OwnProperties<'a> {
    /// The bases settings read.
    const BASES: [&'static str; 6] = [
        "expansionRule",
        "mode",
        "includeRoot",
        "includes",
        "excludes",
        "membershipExpression",
    ];

    fn of(prim: &Prim<'a>, name: &str) -> Self {
        let mut own: [Option<ResolvedProperty<'a>>; 6] = Default::default();
        // `collection:NAME:` ends at a fixed byte: a property without a `:` there (nearly
        // every property of a light) is passed over before any text is compared.
        let (from, to) = ("collection:".len(), "collection:".len() + name.len());
        for (index, opinion) in prim.opinions.iter().enumerate() {
            for property in opinion.spec.properties.iter() {
                let full = property.name();
                let bytes = full.as_bytes();
                if bytes.get(to) != Some(&b':')
                    || !full.starts_with("collection:")
                    || !same_short_text(&bytes[from..to], name.as_bytes())
                {
                    continue;
                }
                let base = &full[to + 1..];
                let Some(at) = Self::BASES.iter().position(|k| *k == base) else {
                    continue;
                };
                // A spec holds each name once: one entry per opinion, in opinion order.
                own[at] = Some(match own[at].take() {
                    None => ResolvedProperty {
                        specs: OpinionSpecs::One([(index, property)]),
                    },
                    Some(ResolvedProperty { specs }) => {
                        let mut all = specs.to_vec();
                        all.push((index, property));
                        ResolvedProperty {
                            specs: OpinionSpecs::Many(all),
                        }
                    }
                });
            }
        }
        OwnProperties(own)
    }

    /// The collection's property `collection:NAME:BASE`, where some opinion authors it.
    fn get(&self, base: &str) -> Option<&ResolvedProperty<'a>> {
        let at = Self::BASES.iter().position(|k| *k == base)?;
        self.0[at].as_ref()
    }
}

/// The names of every prim's authored collection properties (`collection:...`), in one
/// list (a prim's names are a range of it).
struct CollectionProperties<'a> {
    /// Where prim `id`'s names start in `names` (and prim `id + 1`'s end).
    starts: Vec<u32>,
    names: Vec<&'a str>,
    /// Beside each name, the answers of the collection whose first property it is (the
    /// others stay empty): one vector, read without a shared lock, freed in one pass.
    answers: Box<[AuthoredAnswers]>,
}

/// Whether a prim authors a collection, and where its answers are kept.
#[derive(Clone, Copy)]
enum Authoring<'f> {
    Nothing,
    Cached(&'f AuthoredAnswers),
    /// Authored under a name holding `:`, which has no place of its own.
    Uncached,
}

/// The answers about one authored collection, each filled by the first thread that asks
/// (another asking meanwhile waits for it) and emptied by [`CollectionFacts::forget_cached`].
#[derive(Default)]
struct AuthoredAnswers {
    /// Its settings: a query and the rules that judge the settings both read them, and
    /// resolving the targets and the expression is most of a query.
    settings: Mutex<Option<Arc<CollectionSettings>>>,
    query: Mutex<Option<Arc<MembershipQuery>>>,
    /// Its resolved expression, once one without a cycle is resolved.
    expression: Mutex<Option<Arc<ResolvedExpression>>>,
}

impl AuthoredAnswers {
    fn forget(&self) {
        *lock(&self.settings) = None;
        *lock(&self.query) = None;
        *lock(&self.expression) = None;
    }
}

impl<'a> CollectionProperties<'a> {
    fn of(stage: &Stage<'a>) -> Self {
        let mut starts = Vec::with_capacity(stage.prims.len() + 1);
        let mut names = Vec::new();
        for prim in &stage.prims {
            starts.push(names.len() as u32);
            names.extend(
                stage
                    .property_names(prim)
                    .filter(|name| name.starts_with("collection:")),
            );
        }
        starts.push(names.len() as u32);
        let answers = names.iter().map(|_| AuthoredAnswers::default()).collect();
        CollectionProperties {
            starts,
            names,
            answers,
        }
    }

    fn of_prim(&self, id: usize) -> &[&'a str] {
        &self.names[self.starts[id] as usize..self.starts[id + 1] as usize]
    }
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
    /// Each prim's shared definition (its applied schemas).
    definitions: Vec<NumberedDefinition>,
    /// The prim found last (a search hint).
    last_prim: AtomicUsize,
    /// (prim type, queried type, strict, answer) of `type_is_a`.
    type_answers: Mutex<Vec<(String, String, bool, bool)>>,
}

/// A prim's definition, and the number the facts give each distinct definition (in the
/// order the prims first have it), under which its unauthored collections' answers are kept.
struct NumberedDefinition {
    definition: Arc<PrimDefinition<'static>>,
    number: u32,
}

impl StageObjects<'_, '_> {
    /// `UsdPrim::GetAppliedSchemas` of a prim.
    fn applied(&self, id: usize) -> &[String] {
        self.definitions
            .get(id)
            .map_or(&[], |numbered| numbered.definition.applied_schemas())
    }

    /// The prim definition of prim `id`, which must exist.
    fn definition(&self, id: usize) -> &PrimDefinition<'static> {
        &self.definitions[id].definition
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
        prim.kind.is_some_and(|kind| self.kind_is_a(kind, "group")) && self.parent_is_group(prim)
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
            p.kind.is_some_and(|kind| self.kind_is_a(kind, "model")) && self.parent_is_group(p)
        })
    }

    fn is_group(&self, prim: &str) -> bool {
        prim == "/" || self.prim(prim).is_some_and(|(id, _)| self.is_group_id(id))
    }

    fn kind(&self, prim: &str) -> Option<String> {
        self.prim(prim).and_then(|(_, p)| p.kind.map(str::to_owned))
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
            .schema(p.type_name)
            .is_some_and(|info| info.kind == SchemaKind::ConcreteTyped);
        let answer = typed
            && self.registry.schema(type_name).is_some()
            && if strict {
                p.type_name == type_name
            } else {
                self.registry.is_a(p.type_name, type_name)
            };
        answers.push((p.type_name.to_owned(), type_name.to_owned(), strict, answer));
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

    /// Answers are kept per collection: two collections of one prim keep their
    /// own, and what an authored collection leaves unauthored comes from its schema's
    /// fallbacks (shared by the prims of one definition), whichever is asked first.
    #[test]
    fn collections_of_one_prim_keep_their_own_settings() {
        let scene = crate::test_scene::Scene::new(
            "own-settings",
            &[(
                "root.usda",
                "#usda 1.0\ndef \"W\" {\n def \"A\" {\n }\n def RectLight \"L\" {\n  uniform bool collection:lightLink:includeRoot = 0\n  rel collection:shadowLink:includes = </W/A>\n }\n}\n",
            )],
        );
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        let id = stage.prim_id("/W/L").expect("the light");
        for names in [["lightLink", "shadowLink"], ["shadowLink", "lightLink"]] {
            let facts = CollectionFacts::for_stage(&stage);
            for name in names {
                let settings = facts.settings(id, name);
                let rules: Vec<String> = facts.query(id, name).rules.keys().cloned().collect();
                if name == "lightLink" {
                    assert!(!settings.include_root && !settings.include_root_is_fallback);
                    assert!(settings.includes.is_empty() && rules.is_empty());
                } else {
                    // includeRoot's fallback is 1 for shadowLink.
                    assert!(settings.include_root && settings.include_root_is_fallback);
                    assert_eq!(settings.includes, ["/W/A"]);
                    assert_eq!(rules, ["/", "/W/A"]);
                }
            }
        }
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
        // The first `.` ends the prim path, whatever follows (a target path, UTF-8).
        assert_eq!(
            split_property_path("/Ä/B.r[/C.x]"),
            Some(("/Ä/B", "r[/C.x]"))
        );
        assert_eq!(split_property_path("/Ä/B"), None);
    }

    fn scene_stage(text: &str, test: impl FnOnce(&Stage)) {
        let scene = crate::test_scene::Scene::new("collection-facts", &[("root.usda", text)]);
        let (layers, root) = scene.load();
        test(&Stage::compose(&layers, root));
    }

    /// A collection that includes itself, directly or through another, meets a cycle and
    /// is not among its own included collections; the other one is.
    #[test]
    fn a_collection_including_itself_is_a_cycle_not_a_member() {
        scene_stage(
            "#usda 1.0\ndef \"W\" {\n def \"A\" {\n }\n def RectLight \"L\" (\n  prepend apiSchemas = [\"CollectionAPI:other\"]\n ) {\n  rel collection:lightLink:includes = [</W/L.collection:lightLink>, </W/L.collection:other>]\n  rel collection:other:includes = [</W/L.collection:lightLink>, </W/A>]\n }\n}\n",
            |stage| {
                let id = stage.prim_id("/W/L").expect("the light");
                let facts = CollectionFacts::for_stage(stage);
                let query = facts.query(id, "lightLink");
                assert!(query.include_cycle);
                let included: Vec<&str> = query
                    .included_collections
                    .iter()
                    .map(String::as_str)
                    .collect();
                assert_eq!(included, ["/W/L.collection:other"]);
                assert!(query.rules.contains_key("/W/A"));
            },
        );
    }

    /// One statement's targets are composed as its list op applies them over nothing:
    /// mapped, in authored order, whatever the statement's kind, and a delete over nothing
    /// leaves nothing.
    #[test]
    fn one_statement_targets_are_applied_over_nothing() {
        let scene = crate::test_scene::Scene::new(
            "one-statement-targets",
            &[(
                "root.usda",
                "#usda 1.0\ndef \"W\" {\n def RectLight \"L\" {\n  rel collection:lightLink:includes = [</W/B>, </W/A>]\n  prepend rel collection:shadowLink:includes = [</W/A>]\n  delete rel collection:lightLink:excludes = </W/A>\n }\n}\n",
            )],
        );
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        let id = stage.prim_id("/W/L").expect("the light");
        let facts = CollectionFacts::for_stage(&stage);
        let light = facts.settings(id, "lightLink");
        assert_eq!(light.includes, ["/W/B", "/W/A"]);
        assert!(light.excludes.is_empty());
        assert_eq!(facts.settings(id, "shadowLink").includes, ["/W/A"]);
    }

    /// `collection:a:b:includes` is the first property of both `a` and `a:b`: their
    /// settings are not taken for each other, in either order of asking.
    #[test]
    fn instances_sharing_a_first_property_keep_their_own_settings() {
        scene_stage(
            "#usda 1.0\ndef \"W\" {\n def RectLight \"L\" {\n  rel collection:a:b:includes = </W>\n }\n}\n",
            |stage| {
                let id = stage.prim_id("/W/L").expect("the light");
                for names in [["a", "a:b"], ["a:b", "a"]] {
                    let facts = CollectionFacts::for_stage(stage);
                    for name in names {
                        let expected: &[&str] = if name == "a:b" { &["/W"] } else { &[] };
                        assert_eq!(facts.settings(id, name).includes, expected, "{name}");
                    }
                }
            },
        );
    }

    /// A collection nothing authors is answered by its prim's definition: prims of one
    /// definition share the answer, and a prim of another (here, `CollectionAPI`'s own
    /// `includeRoot` fallback 0 against the lights' 1) keeps its own, in either order of
    /// asking.
    #[test]
    fn unauthored_collections_are_answered_by_definition() {
        scene_stage(
            "#usda 1.0\ndef \"W\" {\n def Xform \"A\" (\n  prepend apiSchemas = [\"CollectionAPI:lightLink\"]\n ) {\n }\n def RectLight \"L\" {\n }\n def RectLight \"M\" {\n }\n}\n",
            |stage| {
                let [a, l, m] =
                    ["/W/A", "/W/L", "/W/M"].map(|path| stage.prim_id(path).expect("a prim"));
                for order in [[a, l, m], [m, l, a]] {
                    let facts = CollectionFacts::for_stage(stage);
                    for id in order {
                        assert_eq!(facts.settings(id, "lightLink").include_root, id != a);
                    }
                    let query = facts.query(l, "lightLink");
                    assert!(std::ptr::eq(&*query, &*facts.query(m, "lightLink")));
                    assert!(!std::ptr::eq(&*query, &*facts.query(a, "lightLink")));
                    assert_eq!(query.rules.len(), 1);
                    assert!(facts.query(a, "lightLink").rules.is_empty());
                    // A collection the definition does not apply has answers too.
                    assert!(facts.query(a, "shadowLink").rules.is_empty());
                }
            },
        );
    }

    /// Forgetting empties the authored collections' answers: a later ask computes the
    /// same answer again.
    #[test]
    fn forgotten_answers_are_computed_again() {
        scene_stage(
            "#usda 1.0\ndef \"W\" {\n def RectLight \"L\" {\n  rel collection:lightLink:includes = </W>\n }\n}\n",
            |stage| {
                let id = stage.prim_id("/W/L").expect("the light");
                let facts = CollectionFacts::for_stage(stage);
                let (query, settings) = (
                    facts.query(id, "lightLink"),
                    facts.settings(id, "lightLink"),
                );
                assert!(std::ptr::eq(&*query, &*facts.query(id, "lightLink")));
                facts.forget_cached();
                let again = facts.query(id, "lightLink");
                assert!(!std::ptr::eq(&*query, &*again));
                assert!(!std::ptr::eq(&*settings, &*facts.settings(id, "lightLink")));
                assert_eq!(query.rules, again.rules);
            },
        );
    }

    /// Queries of collections without an expression share one empty expression, and a
    /// query with one shares it with the cache of resolved expressions.
    #[test]
    fn queries_share_their_resolved_expressions() {
        scene_stage(
            "#usda 1.0\ndef \"W\" {\n def RectLight \"L\" {\n  uniform pathExpression collection:lightLink:membershipExpression = \"/W\"\n }\n def RectLight \"M\" {\n  rel collection:lightLink:includes = </W>\n }\n}\n",
            |stage| {
                let facts = CollectionFacts::for_stage(stage);
                let [l, m] = ["/W/L", "/W/M"].map(|path| stage.prim_id(path).expect("a light"));
                let (with, without) = (facts.query(l, "lightLink"), facts.query(m, "lightLink"));
                assert!(Arc::ptr_eq(&without.resolved, &facts.nothing));
                assert!(Arc::ptr_eq(
                    &facts.query(m, "shadowLink").resolved,
                    &facts.nothing
                ));
                assert!(!with.expression().is_empty());
                let Authoring::Cached(answers) = facts.authoring(l, "lightLink") else {
                    panic!("an authored collection has its answers' place");
                };
                let cached = lock(&answers.expression).clone().expect("cached");
                assert!(Arc::ptr_eq(&with.resolved, &cached));
            },
        );
    }
}
