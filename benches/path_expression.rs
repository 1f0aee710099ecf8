//! Matches one expression against a 100,000-prim hierarchy, the same one
//! `tools/path_expression_oracle.py bench` times usd-core on:
//! /World/G{g}/S{s}/L{l}, 10 x 10 x 998 leaves cycling SphereLight, Mesh,
//! Xform; the groups have kind=group.

use std::hint::black_box;
use std::time::Instant;

use luxlint::facts::path_expression::{self, ObjectFacts, SearchObject, Specifier};

const EXPRESSION: &str = "/World//{isa:SphereLight} - /World/G3//";
const PRIMS: usize = 100_000;
const RUNS: usize = 5;

/// Facts for the synthetic hierarchy, derived from the leaf names.
struct Hierarchy;

impl Hierarchy {
    fn leaf_type(prim: &str) -> Option<&'static str> {
        let leaf = prim.rsplit('/').next()?.strip_prefix('L')?;
        let index: usize = leaf.parse().ok()?;
        Some(["SphereLight", "Mesh", "Xform"][index % 3])
    }
}

impl ObjectFacts for Hierarchy {
    fn is_abstract(&self, _: &str) -> bool {
        false
    }
    fn is_defined(&self, _: &str) -> bool {
        true
    }
    fn is_model(&self, prim: &str) -> bool {
        self.kind(prim).is_some()
    }
    fn is_group(&self, prim: &str) -> bool {
        self.kind(prim).is_some()
    }
    fn kind(&self, prim: &str) -> Option<String> {
        (prim.matches('/').count() == 2 && prim.starts_with("/World/G")).then(|| "group".to_owned())
    }
    fn specifier(&self, _: &str) -> Specifier {
        Specifier::Def
    }
    fn type_is_a(&self, prim: &str, type_name: &str, _strict: bool) -> bool {
        Self::leaf_type(prim) == Some(type_name)
    }
    fn has_api(&self, _: &str, _: &str, _: Option<&str>) -> bool {
        false
    }
    fn variant_selection(&self, _: &str, _: &str) -> Option<String> {
        None
    }
}

fn hierarchy() -> Vec<String> {
    let leaves = (PRIMS - 111) / 100;
    let mut paths = vec!["/World".to_owned()];
    for g in 0..10 {
        paths.push(format!("/World/G{g}"));
        for s in 0..10 {
            paths.push(format!("/World/G{g}/S{s}"));
            for l in 0..leaves {
                paths.push(format!("/World/G{g}/S{s}/L{l}"));
            }
        }
    }
    paths
}

fn best_of(runs: usize, mut run: impl FnMut() -> usize) -> (f64, usize) {
    let mut best = f64::INFINITY;
    let mut count = 0;
    for _ in 0..runs {
        let start = Instant::now();
        count = black_box(run());
        best = best.min(start.elapsed().as_secs_f64());
    }
    (best, count)
}

fn main() {
    let paths = hierarchy();
    let no_properties: Vec<String> = Vec::new();
    let objects: Vec<SearchObject<'_>> = paths
        .iter()
        .map(|path| SearchObject {
            path,
            property_names: &no_properties,
        })
        .collect();
    let expression = match path_expression::parse(EXPRESSION) {
        Ok(expression) => expression,
        Err(error) => panic!("benchmark expression does not parse: {error}"),
    };
    let matcher = match expression.link(&Hierarchy) {
        Ok(matcher) => matcher,
        Err(error) => panic!("benchmark expression does not link: {error}"),
    };
    let (search_seconds, included) =
        best_of(RUNS, || matcher.search(&objects, false, &Hierarchy).len());
    let (match_seconds, matched) = best_of(RUNS, || {
        paths
            .iter()
            .filter(|path| matcher.matches(path, &Hierarchy))
            .count()
    });
    let (parse_seconds, _) = best_of(RUNS, || {
        (0..10_000)
            .filter(|_| path_expression::parse(black_box(EXPRESSION)).is_ok())
            .count()
    });
    println!("expression: {EXPRESSION}");
    println!("prims: {}", paths.len());
    println!(
        "search (ComputeIncludedPaths-like): {:.2} ms, {included} included",
        search_seconds * 1e3
    );
    println!(
        "matches() per prim: {:.2} ms, {matched} matched",
        match_seconds * 1e3
    );
    println!(
        "parse: {:.2} us per expression",
        parse_seconds * 1e6 / 10_000.0
    );
}
