//! The USDA reader: text -> [`model::Layer`], with a span for every spec, field and value.

pub mod lex;
pub mod model;
pub mod parser;
pub mod path;
pub mod types;
pub mod values;

pub use lex::ParseError;
pub use parser::{HeaderMode, parse_layer};
