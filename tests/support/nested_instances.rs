//! Nested prototypes: `/L0` (one child `Leaf`) to `/L{levels}`, each `/Lk` holding two
//! instances `A` and `B` of `/L(k-1)`, and `/Top` referencing the last. Every level's two
//! instances share a prototype, so one prototype holds two instances of the next, and
//! most of the stage's prims are copies of a prototype (instance proxies).

/// The layer's text.
pub fn nested_instances(levels: usize) -> String {
    let mut text = String::from("#usda 1.0\ndef \"L0\"\n{\n    def \"Leaf\"\n    {\n    }\n}\n");
    for k in 1..=levels {
        text.push_str(&format!("def \"L{k}\"\n{{\n"));
        for name in ["A", "B"] {
            text.push_str(&format!(
                "    def \"{name}\" (\n        instanceable = true\n        references = </L{}>\n    )\n    {{\n    }}\n",
                k - 1
            ));
        }
        text.push_str("}\n");
    }
    text.push_str(&format!(
        "def \"Top\" (\n    references = </L{levels}>\n)\n{{\n}}\n"
    ));
    text
}

/// The stage's prims, instance proxies counted, from the structure alone: `/L0` and
/// `Leaf` are 2, `/Lk` is itself and two copies of `/L(k-1)`'s subtree (3 * 2^k - 1
/// prims), and `/Top` is one more copy of the last.
pub fn prim_count(levels: usize) -> usize {
    let subtree = |k: usize| 3 * (1 << k) - 1;
    (0..=levels).map(subtree).sum::<usize>() + subtree(levels)
}
