//! The prims a finding stands for: its `data.prims` when it lists them (one
//! attribute-type-mismatch finding covers every prim that shares the spec: instance
//! proxies, inheriting prims), else its own prim.

use luxlint::check::Located;

pub fn prims_of(d: &Located) -> Vec<String> {
    let data = d.data.as_ref().map(|data| data.value());
    match data.as_ref().and_then(|data| data["prims"].as_array()) {
        Some(prims) => prims
            .iter()
            .filter_map(|p| p.as_str().map(str::to_string))
            .collect(),
        None => d.prim.iter().map(|p| p.to_string()).collect(),
    }
}
