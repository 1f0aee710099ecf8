//! The reader keeps no block larger than what it holds. A list grown by doubling and then
//! shrunk with `realloc` can keep its whole block: mimalloc (the binary's allocator) answers
//! a shrink in place while at most half the block would be unused. So the reader must not
//! shrink: what a record keeps is moved into an allocation of its exact size.
//!
//! And a property costs its layer little more than its record: a million of them, in a
//! light-heavy layer, are most of what the read holds beside the text.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use luxlint::usda::model::Layer;
use luxlint::usda::{HeaderMode, parse_layer};

struct CountingShrinks;

thread_local! {
    /// Reallocations to a smaller size on this thread (the test reads on one thread).
    static SHRINKS: Cell<usize> = const { Cell::new(0) };
    /// Bytes allocated on this thread and not yet freed (a read below the parallel size
    /// allocates and frees on its own thread).
    static LIVE: Cell<isize> = const { Cell::new(0) };
}

fn count_live(bytes: usize, sign: isize) {
    LIVE.with(|live| live.set(live.get() + sign * bytes as isize));
}

unsafe impl GlobalAlloc for CountingShrinks {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_live(layout.size(), 1);
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        count_live(layout.size(), -1);
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if new_size < layout.size() {
            SHRINKS.with(|shrinks| shrinks.set(shrinks.get() + 1));
        }
        count_live(new_size, 1);
        count_live(layout.size(), -1);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: CountingShrinks = CountingShrinks;

/// Prims with 1 to 40 children (list lengths between powers of two, where doubling leaves
/// the most unused), token and float arrays, dictionaries, relationship targets and
/// metadata lists of those lengths.
fn layer_text() -> String {
    let mut text = String::from("#usda 1.0\ndef Xform \"World\"\n{\n");
    for group in 1..=40 {
        text.push_str(&format!("    def Scope \"G{group}\"\n    {{\n"));
        for light in 0..group {
            let tokens: Vec<String> = (0..group).map(|i| format!("\"t{i}\"")).collect();
            let floats: Vec<String> = (0..group).map(|i| format!("{i}.5")).collect();
            let targets: Vec<String> = (0..group).map(|i| format!("</World/G{i}>")).collect();
            let entries: Vec<String> = (0..group).map(|i| format!("int k{i} = {i}")).collect();
            text.push_str(&format!(
                "        def SphereLight \"L{light}\" (\n            prepend apiSchemas = [{}]\n            customData = {{ {} }}\n        )\n        {{\n            token[] names = [{}]\n            float[] values = [{}]\n            rel light:filters = [{}]\n        }}\n",
                tokens.join(", "),
                entries.join("; "),
                tokens.join(", "),
                floats.join(", "),
                targets.join(", "),
            ));
        }
        text.push_str("    }\n");
    }
    text.push_str("}\n");
    text
}

#[test]
fn the_reader_shrinks_no_block_in_place() {
    let text = layer_text();
    let before = SHRINKS.with(Cell::get);
    let layer = parse_layer(&text, HeaderMode::Usda).expect("the layer reads");
    let shrinks = SHRINKS.with(Cell::get) - before;
    assert_eq!(layer.root_prims[0].children.len(), 40);
    assert_eq!(shrinks, 0, "shrinking reallocations while reading");
}

/// The bytes a read of `text` holds at its end, and the layer it read.
fn held_by_reading(text: &str) -> (isize, Layer) {
    let before = LIVE.with(Cell::get);
    let layer = parse_layer(text, HeaderMode::Usda).expect("the layer reads");
    (LIVE.with(Cell::get) - before, layer)
}

/// Bytes a read of `prims` prims of the same `attributes` attributes (names and type names
/// repeat across prims, as a layer's lights repeat their inputs; values held inline)
/// holds at its end.
fn held_by_read(prims: usize, attributes: usize) -> isize {
    let mut text = String::from("#usda 1.0\n");
    for prim in 0..prims {
        text.push_str(&format!("def SphereLight \"L{prim}\"\n{{\n"));
        for attribute in 0..attributes {
            let ty = ["float", "color3f", "bool"][attribute % 3];
            let value = ["1.5", "(1, 0.5, 0)", "true"][attribute % 3];
            text.push_str(&format!("    {ty} inputs:a{attribute} = {value}\n"));
        }
        text.push_str("}\n");
    }
    let (held, layer) = held_by_reading(&text);
    assert_eq!(layer.root_prims.len(), prims);
    assert_eq!(layer.root_prims[0].properties.len(), attributes);
    held
}

/// What each of 30 more items on each of 200 prims adds to a read, where `held(prims, n)`
/// is what a read of `prims` prims of `n` items holds.
fn added_per_item(held: fn(usize, usize) -> isize) -> f64 {
    const PRIMS: usize = 200;
    (held(PRIMS, 60) - held(PRIMS, 30)) as f64 / (PRIMS * 30) as f64
}

/// A property costs the read its record and no more: 40 bytes, its name, type name, flags
/// and where its parts were written behind one key shared by every record written alike
/// (a record holding its own offsets, 48 bytes, fails this). Measured as what 30 more
/// attributes on each of 200 prims add.
#[test]
fn a_property_costs_its_record() {
    let per_property = added_per_item(held_by_read);
    assert!(
        per_property < 41.0,
        "{per_property:.2} bytes held per property"
    );
}

/// Bytes a read of `prims` prims, each with one relationship of `targets` targets, holds
/// at its end.
fn held_by_targets(prims: usize, targets: usize) -> isize {
    let mut text = String::from("#usda 1.0\n");
    for prim in 0..prims {
        let paths: Vec<String> = (0..targets)
            .map(|target| format!("</World/Geo/Prop_{prim}_{target}>"))
            .collect();
        text.push_str(&format!(
            "def SphereLight \"L{prim}\"\n{{\n    rel light:filters = [{}]\n}}\n",
            paths.join(", ")
        ));
    }
    let (held, layer) = held_by_reading(&text);
    let targets_read = layer.root_prims[0].properties[0]
        .targets()
        .expect("targets");
    assert_eq!(targets_read.edits[0].items.len(), targets);
    held
}

/// A target written as its absolute path costs its item and no more (16 bytes: its span
/// and an empty pointer), its path being the text inside the span: a target holding its
/// path as a string (32 bytes and the string's block) fails this. Measured as what 30
/// more targets on each of 200 relationships add.
#[test]
fn a_target_costs_its_item() {
    let per_target = added_per_item(held_by_targets);
    assert!(per_target < 17.0, "{per_target:.2} bytes held per target");
}

/// Bytes a read of `prims` lights holds, each with `fields` metadata fields.
fn held_by_fields(prims: usize, fields: usize) -> isize {
    let mut text = String::from("#usda 1.0\n");
    for prim in 0..prims {
        let metadata = ["prepend apiSchemas = [\"ShapingAPI\"]", "kind = \"prop\""];
        text.push_str(&format!(
            "def SphereLight \"L{prim}\" (\n    {}\n)\n{{\n}}\n",
            metadata[..fields].join("\n    ")
        ));
    }
    let (held, layer) = held_by_reading(&text);
    assert_eq!(layer.root_prims[0].fields.entries.len(), fields);
    held
}

/// A prim's only metadata field (most lights' is `apiSchemas`) is held in its list's one
/// block: the field and the list op it holds, 138 bytes for one token. A list holding a
/// vector (its 24-byte header in a block of its own, then the field) fails this.
#[test]
fn a_prims_only_field_is_one_block() {
    const PRIMS: usize = 200;
    let per_prim = (held_by_fields(PRIMS, 1) - held_by_fields(PRIMS, 0)) as f64 / PRIMS as f64;
    assert!(
        per_prim < 140.0,
        "{per_prim:.2} bytes held per one-field prim"
    );
}
