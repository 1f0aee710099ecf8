//! Prints luxlint's composed-stage record (`dump::stage_record`, the format of the
//! conformance oracle and `tools/compose_fuzz.py`) for each root layer given, one JSON
//! line each, with the time composing took on stderr: to check one fuzz scene alone.
//!
//! `cargo run -q --example stage_record -- ROOT_LAYER...`

use std::path::Path;
use std::time::Instant;

fn main() {
    for root in std::env::args().skip(1) {
        let start = Instant::now();
        let record = luxlint::dump::stage_record(Path::new(&root));
        eprintln!("{root}: {:.3} s", start.elapsed().as_secs_f64());
        println!("{record}");
    }
}
