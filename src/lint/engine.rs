//! Running the rules over one stage: whole-stage rules each as one task, per-light rules
//! in one walk over the lights, cut into chunks that the threads share.

use std::cell::OnceCell;
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::compose::Prim;
use crate::facts::light_emission::{Authored, Evaluation, Family, authored_values, evaluations};
use crate::lint::{Context, Diagnostic, Needs, Rule};

/// One light as the per-light rules see it (its prim and definition are the context's,
/// by `id`). Facts about it are computed the first time a rule asks and dropped with the
/// light once every rule has seen it: the emissions of 10^5 lights held for the whole run
/// were a tenth of a check's peak memory.
pub struct Light<'c, 's, 'a> {
    pub id: usize,
    ctx: &'c Context<'s, 'a>,
    family: OnceCell<Family>,
    emissions: OnceCell<Vec<Evaluation>>,
    names: OnceCell<NameSignature>,
}

impl<'c, 's, 'a> Light<'c, 's, 'a> {
    fn new(ctx: &'c Context<'s, 'a>, id: usize) -> Self {
        Light {
            id,
            ctx,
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

    /// The schema family of the light ([`Family::of`]), which the emissions and the
    /// rules about its shape both need.
    pub fn family(&self) -> Family {
        *self
            .family
            .get_or_init(|| Family::of(self.ctx.stage, self.ctx.registry, self.id))
    }

    /// The emission at the default time, then at every sample time of its inputs
    /// ([`crate::facts::light_emission::evaluations`]).
    pub fn emissions(&self) -> &[Evaluation] {
        self.emissions
            .get_or_init(|| evaluations(self.ctx.stage, self.ctx.registry, self.id, self.family()))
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

/// What one thread takes at a time.
enum Task<'r> {
    Stage(&'r dyn Rule),
    Lights(std::ops::Range<usize>),
}

/// Runs `rules` on `ctx` over up to `threads` threads. The findings come in one vector,
/// rule by rule in the order of `rules`, each rule's in the order a single thread finds
/// them (per-light rules: light by light in stage order).
pub fn run_rules(ctx: &Context, rules: &[&dyn Rule], threads: usize) -> Vec<Diagnostic> {
    let per_light: Vec<&dyn Rule> = rules
        .iter()
        .copied()
        .filter(|r| r.meta().needs == Needs::EachLight)
        .collect();
    let mut tasks: Vec<Task> = rules
        .iter()
        .copied()
        .filter(|r| r.meta().needs != Needs::EachLight)
        .map(Task::Stage)
        .collect();
    if !per_light.is_empty() {
        let lights = ctx.lights.len();
        tasks.extend(
            (0..lights)
                .step_by(LIGHTS_PER_CHUNK)
                .map(|start| Task::Lights(start..lights.min(start + LIGHTS_PER_CHUNK))),
        );
    }
    let stage_tasks = rules.len() - per_light.len();
    let stage_tasks_done = AtomicUsize::new(0);
    let mut done = map_in_parallel(&tasks, threads, |task| match task {
        Task::Stage(rule) => {
            let mut found = Vec::new();
            rule.check(ctx, &mut found);
            if stage_tasks_done.fetch_add(1, Ordering::AcqRel) + 1 == stage_tasks {
                ctx.whole_stage_rules_done();
            }
            // Growth by doubling leaves up to half unused until the findings are merged.
            found.shrink_to_fit();
            vec![found]
        }
        Task::Lights(range) => {
            let mut found: Vec<Vec<Diagnostic>> = vec![Vec::new(); per_light.len()];
            for &id in &ctx.lights[range.clone()] {
                let light = Light::new(ctx, id);
                for (rule, out) in per_light.iter().zip(&mut found) {
                    rule.check_light(ctx, &light, out);
                }
            }
            found.iter_mut().for_each(Vec::shrink_to_fit);
            found
        }
    });
    // Stage tasks come first, one per rule, in `rules` order; then the chunks in order.
    let mut chunks = done.split_off(stage_tasks);
    let mut stage_found = done.into_iter().flatten();
    let mut pieces: Vec<Vec<Diagnostic>> = Vec::new();
    let mut light_rule = 0;
    for rule in rules {
        if rule.meta().needs == Needs::EachLight {
            pieces.extend(
                chunks
                    .iter_mut()
                    .map(|chunk| std::mem::take(&mut chunk[light_rule])),
            );
            light_rule += 1;
        } else {
            pieces.extend(stage_found.next());
        }
    }
    // Sized once and filled piece by piece, each freed as it is moved: 10^5 findings
    // are never held twice over in vectors grown by doubling.
    let mut all = Vec::with_capacity(pieces.iter().map(Vec::len).sum());
    for mut piece in pieces {
        all.append(&mut piece);
    }
    all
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
        let light = Light::new(&ctx, stage.prim_id("/L").unwrap());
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
}
