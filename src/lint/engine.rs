//! Running the rules over one stage: whole-stage rules each as one task, per-prim rules
//! in one walk over the traversed prims and per-light rules in one walk over the lights,
//! each walk cut into chunks that the threads share.

use std::cell::OnceCell;
use std::ops::Range;
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::compose::Prim;
use crate::facts::light_emission::{
    Authored, Evaluation, Family, authored_values, evaluations, evaluations_with_world,
    prepare_transforms,
};
use crate::lint::{Context, Diagnostic, Needs, Rule};
use crate::rules::common::authored_slots;
use crate::rules::schema_support::{AuthoredProperties, OpinionSpec, PropertySpecs};
use crate::schema::{PrimDefinition, PropertyDef};
use crate::usda::model::AuthoredValue;
use crate::value::Value;
use glam::DMat4;

/// One light as the per-light rules see it (its prim and definition are the context's,
/// by `id`). Facts about it are computed the first time a rule asks and dropped with the
/// light once every rule has seen it: the emissions of 10^5 lights held for the whole run
/// were a tenth of a check's peak memory.
pub struct Light<'c, 's, 'a> {
    pub id: usize,
    ctx: &'c Context<'s, 'a>,
    /// The group the engine checks this light with and the light's place in it (None:
    /// checked alone).
    group: Option<(&'c LightGroup<'c>, usize)>,
    family: OnceCell<Family>,
    emissions: OnceCell<Vec<Evaluation>>,
    names: OnceCell<NameSignature>,
}

/// The lights the per-light rules check together ([`LIGHTS_PER_GROUP`]), whose
/// emissions are computed phase by phase: every light's transforms first
/// ([`prepare_transforms`]), then each light's inputs and emission.
struct LightGroup<'g> {
    ids: &'g [usize],
    /// Each light's default-time world transform, by place in `ids`, once prepared.
    worlds: OnceCell<[Option<DMat4>; LIGHTS_PER_GROUP]>,
}

impl<'c, 's, 'a> Light<'c, 's, 'a> {
    fn new(
        ctx: &'c Context<'s, 'a>,
        id: usize,
        group: Option<(&'c LightGroup<'c>, usize)>,
    ) -> Self {
        Light {
            id,
            ctx,
            group,
            family: OnceCell::new(),
            emissions: OnceCell::new(),
            names: OnceCell::new(),
        }
    }

    /// Whether some opinion of the light may author a property `name` (false: none
    /// does). Per-light rules read inputs most lights never author (shaping, colour
    /// temperature, filters), and a lookup that finds nothing scans every opinion's
    /// properties; this answers most such lookups from one pass over the light's names.
    pub fn may_author(&self, name: &str) -> bool {
        self.names
            .get_or_init(|| NameSignature::of(self.ctx.prim(self.id)))
            .may_hold(name)
    }

    /// [`authored_values`] of the light's attribute `name`, with no lookup when the light
    /// does not author it.
    pub fn authored_values(&self, name: &str) -> Vec<Authored> {
        if !self.may_author(name) {
            return Vec::new();
        }
        authored_values(self.ctx.stage, self.ctx.prim(self.id), name)
    }

    /// [`Self::authored_values`] of `name` when some value the light's opinions author
    /// for it passes `may_report` (a large array not yet parsed always may), nothing
    /// otherwise. A rule that reports only some values (negative, out of range) finds
    /// none on nearly every light, and resolving them all to look copied each one.
    /// Exact: a resolved value is one of these slots' values, unchanged unless parsed.
    pub fn authored_values_if(
        &self,
        name: &str,
        may_report: impl Fn(&Value) -> bool,
    ) -> Vec<Authored> {
        if !self.may_author(name) {
            return Vec::new();
        }
        let prim = self.ctx.prim(self.id);
        let candidate = (prim.opinions.iter())
            .filter_map(|opinion| opinion.spec.property(name))
            .flat_map(authored_slots)
            .any(|slot| match slot {
                AuthoredValue::Value(value) => may_report(value),
                AuthoredValue::Deferred => true,
            });
        if !candidate {
            return Vec::new();
        }
        authored_values(self.ctx.stage, prim, name)
    }

    /// The schema family of the light ([`Family::of`]), which the emissions and the
    /// rules about its shape both need.
    pub fn family(&self) -> Family {
        *self
            .family
            .get_or_init(|| Family::of(self.ctx.definition(self.id)))
    }

    /// The emission at the default time, then at every sample time of its inputs
    /// ([`crate::facts::light_emission::evaluations`]).
    pub fn emissions(&self) -> &[Evaluation] {
        self.emissions.get_or_init(|| {
            let ctx = self.ctx;
            let definition = ctx.definition(self.id);
            let Some((group, at)) = self.group else {
                return evaluations(ctx.stage, ctx.registry, self.id, definition, self.family());
            };
            let worlds = group.worlds.get_or_init(|| {
                let mut worlds = [None; LIGHTS_PER_GROUP];
                for (world, &id) in worlds.iter_mut().zip(group.ids) {
                    *world = prepare_transforms(ctx.stage, id, ctx.definition(id));
                }
                worlds
            });
            debug_assert_eq!(group.ids[at], self.id);
            let world = worlds[at];
            evaluations_with_world(
                ctx.stage,
                ctx.registry,
                self.id,
                definition,
                self.family(),
                world,
            )
        })
    }
}

/// A one-bit-per-name summary of the property names of a prim's opinions: a name whose
/// bit is clear is not among them.
#[derive(Clone, Copy)]
struct NameSignature(u128);

impl NameSignature {
    fn of(prim: &Prim<'_>) -> Self {
        let names = prim.opinions.iter().flat_map(|o| &o.spec.properties);
        NameSignature(names.fold(0, |bits, p| bits | Self::bit(p.name())))
    }

    /// The name's bit, from its length and two of its bytes (names that share a prefix
    /// differ there): hashing every byte would cost more than the lookups it saves.
    fn bit(name: &str) -> u128 {
        let bytes = name.as_bytes();
        let (Some(&last), Some(&middle)) = (bytes.last(), bytes.get(bytes.len() / 2)) else {
            return 1;
        };
        let hash = (bytes.len() as u32).wrapping_mul(0x9e37_79b9)
            ^ u32::from(last).wrapping_mul(0x85eb_ca6b)
            ^ u32::from(middle).wrapping_mul(0xc2b2_ae35);
        1 << (hash >> 25)
    }

    fn may_hold(self, name: &str) -> bool {
        self.0 & Self::bit(name) != 0
    }
}

/// Lights per task: enough that a task's overhead is nothing, few enough that two
/// threads finish together.
const LIGHTS_PER_CHUNK: usize = 256;

/// Lights each per-light rule checks in turn before the next rule runs. Rule by rule, a
/// rule's code stays in the instruction cache for the group (light by light, the two
/// dozen rules and the emission maths evicted each other at every light), and the group's
/// lights stay in the data cache for every rule.
const LIGHTS_PER_GROUP: usize = 32;

/// One traversed prim as the per-prim rules see it ([`Needs::EachPrim`]): its authored
/// properties, each with the definition its schemas give that name, gathered once for
/// every such rule.
pub struct AuthoredPrim<'w, 'a> {
    pub id: usize,
    pub prim: &'w Prim<'a>,
    /// Whether LightAPI is applied ([`Context::is_light`]).
    pub is_light: bool,
    /// In [`AuthoredProperties::iter`] order.
    properties: &'w [AuthoredProperty<'w, 'a>],
}

/// One authored property of a walked prim.
struct AuthoredProperty<'w, 'a> {
    name: &'a str,
    /// Strongest first.
    specs: PropertySpecs<'w, 'a>,
    /// What the prim's schemas define under the name (None: nothing).
    definition: Option<&'w PropertyDef<'static>>,
}

impl<'w, 'a> AuthoredPrim<'w, 'a> {
    /// Each authored property: its name, its specs (strongest first) and its definition.
    pub(crate) fn properties(
        &self,
    ) -> impl Iterator<
        Item = (
            &'a str,
            &'w [OpinionSpec<'a>],
            Option<&'w PropertyDef<'static>>,
        ),
    > + '_ {
        self.properties
            .iter()
            .map(|property| (property.name, &*property.specs, property.definition))
    }
}

/// Prims per task: a chunk's properties and definitions stay in the cache while every
/// per-prim rule reads them, and two threads finish together.
const PRIMS_PER_CHUNK: usize = 512;

/// The traversed prims among `ids` with their authored properties and definitions,
/// handed to `visit`. The chunk's properties are one vector, sized before it is filled.
fn walk_prims<'a>(
    ctx: &Context<'_, 'a>,
    ids: Range<usize>,
    visit: impl FnOnce(&[AuthoredPrim<'_, 'a>]),
) {
    let first_light = ctx.lights.partition_point(|&light| light < ids.start);
    let mut lights = ctx.lights[first_light..].iter().copied().peekable();
    let mut authored: Vec<(usize, bool, AuthoredProperties<'a>)> = Vec::with_capacity(ids.len());
    for id in ids.filter(|&id| ctx.in_scene(id)) {
        while lights.next_if(|&light| light < id).is_some() {}
        let is_light = lights.next_if_eq(&id).is_some();
        authored.push((id, is_light, AuthoredProperties::of(&ctx.stage.prims[id])));
    }
    let count = authored
        .iter()
        .map(|(_, _, properties)| properties.len())
        .sum();
    let mut properties: Vec<AuthoredProperty> = Vec::with_capacity(count);
    let mut ends = Vec::with_capacity(authored.len());
    let mut memo = DefinitionMemo::for_lookups(count);
    for (id, _, prim_properties) in &authored {
        let definition = ctx.definition(*id);
        properties.extend(
            prim_properties
                .iter()
                .map(|(name, specs)| AuthoredProperty {
                    name,
                    specs,
                    definition: memo.property(definition, name),
                }),
        );
        ends.push(properties.len());
    }
    let starts = std::iter::once(0).chain(ends.iter().copied());
    let prims: Vec<AuthoredPrim> = (authored.iter().zip(starts).zip(&ends))
        .map(|((&(id, is_light, _), start), &end)| AuthoredPrim {
            id,
            prim: &ctx.stage.prims[id],
            is_light,
            properties: &properties[start..end],
        })
        .collect();
    visit(&prims);
}

/// The walk's definition lookups, remembered by the definition's address and the name's
/// (address and length): the prims sharing a definition (a stage has a few dozen) author
/// names a layer holds once, so a chunk asks the same few hundred questions thousands of
/// times, and a hit costs a hash of two words where a lookup probes and compares the text.
/// Exact: the names are borrowed for the memo's life (`'n`), so the bytes at a
/// remembered address are the same name until the memo goes.
struct DefinitionMemo<'d, 'n> {
    slots: Vec<MemoSlot<'d>>,
    names: std::marker::PhantomData<&'n str>,
}

#[derive(Clone, Copy)]
struct MemoSlot<'d> {
    /// 0: an empty slot.
    definition_address: usize,
    name_address: usize,
    name_len: usize,
    found: Option<&'d PropertyDef<'static>>,
}

impl<'d, 'n> DefinitionMemo<'d, 'n> {
    /// Slots for a chunk of `lookups` lookups: a small stage's chunk fills a small table.
    fn for_lookups(lookups: usize) -> Self {
        let empty = MemoSlot {
            definition_address: 0,
            name_address: 0,
            name_len: 0,
            found: None,
        };
        let slots = lookups.next_power_of_two().clamp(16, 1024);
        DefinitionMemo {
            slots: vec![empty; slots],
            names: std::marker::PhantomData,
        }
    }

    /// `definition.property(name)`.
    fn property(
        &mut self,
        definition: &'d PrimDefinition<'static>,
        name: &'n str,
    ) -> Option<&'d PropertyDef<'static>> {
        let address = std::ptr::from_ref(definition) as usize;
        let (name_address, name_len) = (name.as_ptr() as usize, name.len());
        // The multiply leaves its best-mixed bits at the top.
        let mixed =
            ((name_address ^ address.rotate_left(29)) as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        let at = (mixed >> 32) as usize & (self.slots.len() - 1);
        let slot = &mut self.slots[at];
        if slot.definition_address == address
            && slot.name_address == name_address
            && slot.name_len == name_len
        {
            return slot.found;
        }
        let found = definition.property(name);
        *slot = MemoSlot {
            definition_address: address,
            name_address,
            name_len,
            found,
        };
        found
    }
}

/// What one thread takes at a time.
enum Task<'r> {
    Stage(&'r dyn Rule),
    Prims(Range<usize>),
    Lights(Range<usize>),
}

/// `0..len` cut into chunks of `size`.
fn chunks(len: usize, size: usize) -> impl Iterator<Item = Range<usize>> {
    (0..len)
        .step_by(size)
        .map(move |start| start..len.min(start + size))
}

/// Runs `rules` on `ctx` over up to `threads` threads. The findings come in pieces (each
/// a task's findings of one rule), rule by rule in the order of `rules`, each rule's in
/// the order a single thread finds them (per-prim and per-light rules: prim by prim in
/// stage order): the pieces one after another are the findings in the order found. They
/// are not moved into one vector: 10^5 findings are 40 MB, a fresh vector of which cost
/// more than all the steps after the rules that read the pieces where they are.
pub fn run_rules(ctx: &Context, rules: &[&dyn Rule], threads: usize) -> Vec<Vec<Diagnostic>> {
    run_rules_in_chunks(ctx, rules, threads, PRIMS_PER_CHUNK)
}

/// [`run_rules`] with the per-prim walk cut into chunks of `prims_per_chunk` prims.
fn run_rules_in_chunks(
    ctx: &Context,
    rules: &[&dyn Rule],
    threads: usize,
    prims_per_chunk: usize,
) -> Vec<Vec<Diagnostic>> {
    let walked_by = |needs: Needs| -> Vec<&dyn Rule> {
        let walked = rules.iter().copied().filter(|r| r.meta().needs == needs);
        walked.collect()
    };
    let (per_prim, per_light) = (walked_by(Needs::EachPrim), walked_by(Needs::EachLight));
    let is_walked =
        |rule: &dyn Rule| matches!(rule.meta().needs, Needs::EachPrim | Needs::EachLight);
    let mut tasks: Vec<Task> = rules
        .iter()
        .copied()
        .filter(|&r| !is_walked(r))
        .map(Task::Stage)
        .collect();
    let stage_tasks = tasks.len();
    if !per_prim.is_empty() {
        tasks.extend(chunks(ctx.stage.prims.len(), prims_per_chunk).map(Task::Prims));
    }
    let prim_tasks = tasks.len() - stage_tasks;
    if !per_light.is_empty() {
        tasks.extend(chunks(ctx.lights.len(), LIGHTS_PER_CHUNK).map(Task::Lights));
    }
    let stage_tasks_done = AtomicUsize::new(0);
    // Growth by doubling leaves up to half unused, and the pieces are held to the end.
    let shrunk = |mut found: Vec<Vec<Diagnostic>>| {
        found.iter_mut().for_each(Vec::shrink_to_fit);
        found
    };
    let mut done = map_in_parallel(&tasks, threads, |task| match task {
        Task::Stage(rule) => {
            let mut found = Vec::new();
            rule.check(ctx, &mut found);
            if stage_tasks_done.fetch_add(1, Ordering::AcqRel) + 1 == stage_tasks {
                ctx.whole_stage_rules_done();
            }
            shrunk(vec![found])
        }
        Task::Prims(range) => {
            let mut found: Vec<Vec<Diagnostic>> = vec![Vec::new(); per_prim.len()];
            walk_prims(ctx, range.clone(), |prims| {
                for (rule, out) in per_prim.iter().zip(&mut found) {
                    rule.check_prims(ctx, prims, out);
                }
            });
            shrunk(found)
        }
        Task::Lights(range) => {
            let mut found: Vec<Vec<Diagnostic>> = vec![Vec::new(); per_light.len()];
            for group in ctx.lights[range.clone()].chunks(LIGHTS_PER_GROUP) {
                // Each light's world has a place in the group's fixed array.
                debug_assert!(group.len() <= LIGHTS_PER_GROUP);
                let group = LightGroup {
                    ids: group,
                    worlds: OnceCell::new(),
                };
                let lights: Vec<Light> = (group.ids.iter().enumerate())
                    .map(|(at, &id)| Light::new(ctx, id, Some((&group, at))))
                    .collect();
                for (rule, out) in per_light.iter().zip(&mut found) {
                    for light in &lights {
                        rule.check_light(ctx, light, out);
                    }
                }
            }
            shrunk(found)
        }
    });
    // Stage tasks come first, one per rule, in `rules` order; then the prim chunks and
    // the light chunks, each in order.
    let mut light_chunks = done.split_off(stage_tasks + prim_tasks);
    let mut prim_chunks = done.split_off(stage_tasks);
    let mut stage_found = done.into_iter().flatten();
    let mut pieces: Vec<Vec<Diagnostic>> = Vec::new();
    let (mut prim_rule, mut light_rule) = (0, 0);
    let take = |chunks: &mut [Vec<Vec<Diagnostic>>], rule: usize| -> Vec<Vec<Diagnostic>> {
        chunks
            .iter_mut()
            .map(|chunk| std::mem::take(&mut chunk[rule]))
            .collect()
    };
    for rule in rules {
        match rule.meta().needs {
            Needs::EachPrim => {
                let mut found = take(&mut prim_chunks, prim_rule);
                rule.merge_chunks(&mut found);
                pieces.extend(found);
                prim_rule += 1;
            }
            Needs::EachLight => {
                pieces.extend(take(&mut light_chunks, light_rule));
                light_rule += 1;
            }
            _ => pieces.extend(stage_found.next()),
        }
    }
    pieces.retain(|piece| !piece.is_empty());
    pieces
}

/// The stack of a worker thread (and of the CLI's command). Composing and checking walk
/// the namespace recursively, so a scene nested as deep as a layer may be (5.8 * 10^4
/// prims, [`crate::usda::lex::Nesting`]) needs about 50 MiB in a release build, several
/// times that in a debug build. Only the pages used are ever touched.
pub const WORKER_STACK_BYTES: usize = 1 << 30;

/// `items.iter().map(f)` on up to `threads` threads taking items from a shared queue;
/// results come back in item order. A panic in `f` is raised again here. One thread's
/// items, or all of them when no thread can be started, run on the calling thread.
pub(crate) fn map_in_parallel<T: Sync, R: Send>(
    items: &[T],
    threads: usize,
    f: impl Fn(&T) -> R + Sync,
) -> Vec<R> {
    let threads = threads.clamp(1, items.len().max(1));
    if threads == 1 {
        return items.iter().map(f).collect();
    }
    let next = AtomicUsize::new(0);
    let work = || {
        let mut done = Vec::new();
        loop {
            let i = next.fetch_add(1, Ordering::Relaxed);
            let Some(item) = items.get(i) else {
                break;
            };
            done.push((i, f(item)));
        }
        done
    };
    let mut done: Vec<(usize, R)> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..threads)
            .filter_map(|_| {
                std::thread::Builder::new()
                    .stack_size(WORKER_STACK_BYTES)
                    .spawn_scoped(scope, work)
                    .ok()
            })
            .collect();
        let mut done = if workers.is_empty() {
            work()
        } else {
            Vec::new()
        };
        for worker in workers {
            match worker.join() {
                Ok(mut found) => done.append(&mut found),
                Err(panic) => std::panic::resume_unwind(panic),
            }
        }
        done
    });
    done.sort_by_key(|(i, _)| *i);
    done.into_iter().map(|(_, result)| result).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compose::Stage;
    use crate::lint::Config;
    use crate::test_scene::Scene;

    /// The walk's definitions follow the authored properties' order on a prim whose
    /// opinions author different names (merged first-seen, strongest first), and agree
    /// with a lookup by name, undefined names included.
    #[test]
    fn walked_definitions_follow_the_authored_properties() {
        let scene = Scene::new(
            "authored-defs",
            &[
                (
                    "lib.usda",
                    "#usda 1.0\ndef RectLight \"L\" {\n float inputs:width = 2\n float custom:b = 1\n float inputs:intensity = 3\n}\n",
                ),
                (
                    "root.usda",
                    "#usda 1.0\ndef Xform \"X\" {\n}\ndef RectLight \"L\" (references = @./lib.usda@</L>) {\n float custom:a = 1\n float inputs:intensity = 5\n float inputs:height = 4\n}\n",
                ),
            ],
        );
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        let config = Config::default();
        let ctx = Context::new(&stage, &config);
        let id = stage.prim_id("/L").unwrap();
        walk_prims(&ctx, 0..stage.prims.len(), |prims| {
            let lights: Vec<(usize, bool)> = prims.iter().map(|p| (p.id, p.is_light)).collect();
            assert_eq!(lights, [(id - 1, false), (id, true)]);
            let walked = &prims[1];
            let pairs: Vec<(&str, Option<&str>)> = walked
                .properties()
                .map(|(name, _, def)| (name, def.map(PropertyDef::name)))
                .collect();
            let by_name: Vec<(&str, Option<&str>)> = AuthoredProperties::of(ctx.prim(id))
                .iter()
                .map(|(name, _)| {
                    (
                        name,
                        ctx.definition(id).property(name).map(PropertyDef::name),
                    )
                })
                .collect();
            assert_eq!(pairs, by_name);
            assert_eq!(pairs.len(), 5);
            assert!(pairs.contains(&("custom:a", None)));
            assert!(pairs.contains(&("inputs:width", Some("inputs:width"))));
        });
    }

    /// Prims of different definitions authoring the same names in one layer (one text
    /// for each name) each get their own definition's answers, in every order: the walk
    /// remembers lookups by definition and name, not by name alone.
    #[test]
    fn walked_definitions_are_each_definitions_own() {
        let scene = Scene::new(
            "memo-defs",
            &[(
                "root.usda",
                "#usda 1.0\ndef RectLight \"A\" {\n float inputs:width = 2\n}\ndef Xform \"B\" {\n float inputs:width = 2\n}\ndef RectLight \"C\" {\n float inputs:width = 2\n}\ndef DiskLight \"D\" {\n float inputs:width = 2\n}\n",
            )],
        );
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        let config = Config::default();
        let ctx = Context::new(&stage, &config);
        walk_prims(&ctx, 0..stage.prims.len(), |prims| {
            let defined: Vec<(&str, bool)> = prims
                .iter()
                .map(|p| {
                    let (_, _, def) = p.properties().next().unwrap();
                    (p.prim.path.as_str(), def.is_some())
                })
                .collect();
            assert_eq!(
                defined,
                [("/A", true), ("/B", false), ("/C", true), ("/D", false)]
            );
        });
    }

    /// Far more (definition, name) pairs than the smallest table's 16 slots, asked twice
    /// in turn: every answer, after any collision, is the definition's own.
    #[test]
    fn memo_answers_survive_collisions() {
        let scene = Scene::new(
            "memo-collisions",
            &[(
                "root.usda",
                "#usda 1.0\ndef RectLight \"A\" {\n}\ndef SphereLight \"B\" {\n}\ndef DistantLight \"C\" {\n}\ndef Xform \"D\" {\n}\ndef Mesh \"E\" (prepend apiSchemas = [\"MeshLightAPI\"]) {\n}\n",
            )],
        );
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        let config = Config::default();
        let ctx = Context::new(&stage, &config);
        let definitions: Vec<_> = (0..stage.prims.len())
            .map(|id| ctx.definition(id))
            .collect();
        let mut names: Vec<String> = (definitions.iter())
            .flat_map(|definition| definition.property_names().map(str::to_owned))
            .collect();
        names.extend((0..40).map(|k| format!("inputs:made_up_{k}")));
        assert!(definitions.len() * names.len() > 16 * 8);
        let mut memo = DefinitionMemo::for_lookups(1);
        for _ in 0..2 {
            for name in &names {
                for &definition in &definitions {
                    let remembered = memo.property(definition, name);
                    let own = definition.property(name);
                    assert_eq!(
                        remembered.map(std::ptr::from_ref),
                        own.map(std::ptr::from_ref),
                        "{name}"
                    );
                }
            }
        }
    }

    /// A class inherited by several lights authors one spec of each kind the per-prim
    /// rules report once (a wrong type, a wrong variability, an unknown input, a legacy
    /// name, a bad token): cut one prim to a chunk, the rules find what they find in one
    /// chunk, each shared spec reported once and attribute-type-mismatch naming every prim.
    #[test]
    fn chunks_find_what_one_walk_finds() {
        let scene = Scene::new(
            "chunked-walk",
            &[(
                "root.usda",
                "#usda 1.0\nclass \"Base\" {\n double inputs:intensity = 2\n uniform float inputs:exposure = 0\n float inputs:intensty = 1\n float radius = 3\n uniform token light:materialSyncMode = \"bogus\"\n}\ndef SphereLight \"A\" (inherits = </Base>) {\n}\ndef SphereLight \"B\" (inherits = </Base>) {\n}\ndef SphereLight \"C\" (inherits = </Base>) {\n}\n",
            )],
        );
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        let config = Config::default();
        let ctx = Context::new(&stage, &config);
        let rules: Vec<&dyn Rule> = crate::rules::all()
            .iter()
            .copied()
            .filter(|rule| rule.meta().needs == Needs::EachPrim)
            .collect();
        let findings = |prims_per_chunk| -> Vec<String> {
            run_rules_in_chunks(&ctx, &rules, 1, prims_per_chunk)
                .iter()
                .flatten()
                .map(|finding| format!("{finding:?}"))
                .collect()
        };
        let one_walk = findings(stage.prims.len());
        assert_eq!(findings(1), one_walk);
        let once = |rule: &str| {
            let found = one_walk
                .iter()
                .filter(|f| f.contains(&format!("rule: \"{rule}\"")));
            found.count()
        };
        for rule in [
            "attribute-type-mismatch",
            "variability-mismatch",
            "unknown-light-input",
            "legacy-input-name",
            "invalid-token",
        ] {
            assert_eq!(once(rule), 1, "{rule}: {one_walk:#?}");
        }
        assert!(
            one_walk
                .iter()
                .any(|f| f.contains(r#"\"prims\":[\"/A\",\"/B\",\"/C\"]"#)),
            "{one_walk:#?}"
        );
    }

    /// A light checked in a group reads the default-time world its group prepared for its
    /// place, and evaluates, at every time, as the light checked alone.
    #[test]
    fn grouped_lights_evaluate_as_alone() {
        let layer = "#usda 1.0\ndef Xform \"G\" {\n double3 xformOp:translate = (1, 2, 3)\n uniform token[] xformOpOrder = [\"xformOp:translate\"]\n def RectLight \"A\" {\n double3 xformOp:translate = (5, 0, 0)\n uniform token[] xformOpOrder = [\"xformOp:translate\"]\n }\n def DiskLight \"B\" {\n float3 xformOp:rotateXYZ = (0, 0, 30)\n float inputs:intensity.timeSamples = { 1: 2, 4: 8 }\n uniform token[] xformOpOrder = [\"xformOp:rotateXYZ\"]\n }\n def SphereLight \"C\" {\n double3 xformOp:translate.timeSamples = { 1: (0, 0, 0), 3: (0, 7, 0) }\n uniform token[] xformOpOrder = [\"xformOp:translate\"]\n }\n def Scope \"D\" {\n def CylinderLight \"E\" {\n float3 xformOp:scale = (2, 1, 1)\n uniform token[] xformOpOrder = [\"xformOp:scale\"]\n }\n }\n}\n";
        let scene = Scene::new("grouped-worlds", &[("root.usda", layer)]);
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        let config = Config::default();
        let ctx = Context::new(&stage, &config);
        let ids = ["/G/A", "/G/B", "/G/C", "/G/D/E"].map(|path| stage.prim_id(path).unwrap());
        let group = LightGroup {
            ids: &ids,
            worlds: OnceCell::new(),
        };
        let mut worlds = Vec::new();
        for (at, &id) in ids.iter().enumerate() {
            let grouped = Light::new(&ctx, id, Some((&group, at)));
            let alone = Light::new(&ctx, id, None);
            let inputs = |light: &Light| -> Vec<_> {
                light.emissions().iter().map(|e| e.inputs.clone()).collect()
            };
            assert_eq!(inputs(&grouped), inputs(&alone), "{id}");
            worlds.push(grouped.emissions()[0].inputs.world);
        }
        // The lights' worlds differ: a light given another's would be seen.
        for (at, world) in worlds.iter().enumerate() {
            assert_eq!(worlds.iter().filter(|w| *w == world).count(), 1, "{at}");
        }
    }

    /// Every name any opinion authors may be authored; the light inputs it does not author
    /// here are answered as not authored, those sharing a long prefix with its names too.
    #[test]
    fn a_light_may_author_exactly_its_names() {
        let scene = Scene::new(
            "may-author",
            &[
                (
                    "lib.usda",
                    "#usda 1.0\ndef SphereLight \"L\" {\n float inputs:shaping:cone:angle = 20\n rel light:filters = </F>\n}\n",
                ),
                (
                    "root.usda",
                    "#usda 1.0\ndef SphereLight \"L\" (references = @./lib.usda@</L>) {\n float inputs:intensity = 5\n color3f inputs:color = (1, 1, 1)\n}\n",
                ),
            ],
        );
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        let config = Config::default();
        let ctx = Context::new(&stage, &config);
        let light = Light::new(&ctx, stage.prim_id("/L").unwrap(), None);
        for name in [
            "inputs:shaping:cone:angle",
            "light:filters",
            "inputs:intensity",
            "inputs:color",
        ] {
            assert!(light.may_author(name), "{name}");
        }
        let absent = [
            "inputs:shaping:cone:softness",
            "inputs:shaping:focus",
            "inputs:colorTemperature",
            "inputs:enableColorTemperature",
            "inputs:shaping:ies:angleScale",
            "inputs:shaping:ies:normalize",
            "inputs:exposure",
            "inputs:radius",
        ];
        let answered = absent.iter().filter(|name| !light.may_author(name)).count();
        assert_eq!(answered, absent.len());
        assert!(light.authored_values("inputs:colorTemperature").is_empty());
        assert_eq!(light.authored_values("inputs:intensity").len(), 1);
    }

    /// `authored_values_if` reads every value when some slot of some opinion passes
    /// (a sample, or a weaker opinion's default), and nothing when none does.
    #[test]
    fn authored_values_if_reads_all_values_when_any_slot_passes() {
        let scene = Scene::new(
            "authored-if",
            &[
                (
                    "lib.usda",
                    "#usda 1.0\ndef RectLight \"W\" {\n float inputs:intensity = -1\n}\n",
                ),
                (
                    "root.usda",
                    "#usda 1.0\ndef RectLight \"L\" {\n float inputs:intensity = 4\n float inputs:intensity.timeSamples = {\n 1: 2,\n 2: -3,\n }\n}\ndef RectLight \"W\" (references = @./lib.usda@</W>) {\n float inputs:exposure = 1\n}\n",
                ),
            ],
        );
        let (layers, root) = scene.load();
        let stage = Stage::compose(&layers, root);
        let config = Config::default();
        let ctx = Context::new(&stage, &config);
        let negative = |value: &Value| value.as_f64().is_some_and(|v| v < 0.0);
        let values = |path: &str, pass: &dyn Fn(&Value) -> bool| -> Vec<Option<f64>> {
            let light = Light::new(&ctx, stage.prim_id(path).unwrap(), None);
            let authored = light.authored_values_if("inputs:intensity", pass);
            authored.iter().map(|a| a.value.as_f64()).collect()
        };
        assert_eq!(values("/L", &negative), [Some(4.0), Some(2.0), Some(-3.0)]);
        assert_eq!(values("/W", &negative), [Some(-1.0)]);
        let above_ten = |value: &Value| value.as_f64().is_some_and(|v| v > 10.0);
        assert!(values("/L", &above_ten).is_empty());
        assert!(values("/W", &above_ten).is_empty());
    }
}
