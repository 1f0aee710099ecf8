//! Prints luxlint's prim index graph for prims of a stage, in the format of
//! `tools/prim_index_dump.py` (usd-core's graph), to diff the two per prim:
//!
//! `cargo run -q --example prim_index -- ROOT_LAYER PRIM_PATH...`

use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some((root, prims)) = args.split_first().filter(|(_, prims)| !prims.is_empty()) else {
        eprintln!("usage: prim_index ROOT_LAYER PRIM_PATH...");
        return ExitCode::from(2);
    };
    match luxlint::dump::prim_index_graphs(&PathBuf::from(root), prims) {
        Ok(text) => {
            print!("{text}");
            ExitCode::SUCCESS
        }
        Err(error) => {
            eprintln!("prim_index: {error}");
            ExitCode::FAILURE
        }
    }
}
