//! Composing a stage in parts on several threads must give the stage the serial walk
//! gives: every prim with every field in the same order, the same path lookups, the same
//! errors in the same order.

use luxlint::compose::{Indexer, LayerId, LayerSet, Split, Stage};

/// Forced splits: parts from two children up (the first prim with two children is split,
/// everything below it composed on workers), and from more (splits further down, each
/// prim with that many children a fork and a join), on several thread counts.
pub const SPLITS: [Split; 5] = [
    Split {
        threads: 2,
        min_children: 2,
    },
    Split {
        threads: 3,
        min_children: 2,
    },
    Split {
        threads: 2,
        min_children: 3,
    },
    Split {
        threads: 4,
        min_children: 5,
    },
    Split {
        threads: 5,
        min_children: 9,
    },
];

/// The stage, one line per prim and per error: each prim's every field (an opinion's
/// spec by its address: both stages read the same layers) and what a lookup of its path
/// finds.
pub fn stage_lines(stage: &Stage) -> Vec<String> {
    let mut lines = Vec::with_capacity(stage.prims.len() + stage.errors.len());
    for (id, p) in stage.prims.iter().enumerate() {
        let opinions: Vec<String> = p
            .opinions
            .iter()
            .map(|o| {
                format!(
                    "{:?}:{:p}:{:?}:{}:{:?}:{}",
                    o.layer, o.spec, o.offset, o.map, o.arc, o.under_class
                )
            })
            .collect();
        lines.push(format!(
            "{id} {} parent={:?} children={:?} type={:?}/{:?} {:?} active={} defined={} \
             abstract={} instance={} proxy={} kind={:?} api={:?} opinions={opinions:?} \
             maps={:?} lookup={:?}",
            p.path,
            p.parent,
            p.children,
            p.type_name,
            p.schema_type,
            p.specifier,
            p.active,
            p.defined,
            p.is_abstract,
            p.instance,
            p.instance_proxy,
            p.kind,
            p.api_schemas,
            p.maps,
            stage.prim_id(&p.path),
        ));
    }
    lines.extend(stage.errors.iter().map(|e| format!("error {e:?}")));
    lines
}

/// Where each of [`SPLITS`] composes `root` differently from the serial walk (with
/// `budget` as the work budget, when given): the first differing line of each.
pub fn split_differences(layers: &LayerSet, root: LayerId, budget: Option<u64>) -> Vec<String> {
    let indexer = || {
        let indexer = Indexer::new(layers, root);
        match budget {
            Some(budget) => indexer.with_work_budget(budget),
            None => indexer,
        }
    };
    let serial = stage_lines(&Stage::compose_with(indexer()));
    let mut differences = Vec::new();
    for split in SPLITS {
        let parts = stage_lines(&Stage::compose_split(indexer(), split));
        if parts != serial {
            let at = (0..serial.len().max(parts.len()))
                .find(|&i| serial.get(i) != parts.get(i))
                .unwrap_or(0);
            differences.push(format!(
                "{split:?} (budget {budget:?}), line {at}:\n  serial: {:?}\n  parts:  {:?}",
                serial.get(at),
                parts.get(at)
            ));
        }
    }
    differences
}
