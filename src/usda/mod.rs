//! The USDA reader: text -> [`model::Layer`], with a span for every spec, field and value.

pub mod lex;
pub mod model;
pub mod names;
pub mod numeric_array;
pub mod parser;
pub mod path;
mod spec_path;
pub mod split;
pub mod types;
pub mod values;

pub use lex::{ParseError, STACK_SAFE_DEPTH};
pub use parser::{HeaderMode, parse_layer, parse_layer_in_chunks};

/// The first bytes of a binary (crate) USD file.
const USDC_MAGIC: &[u8] = b"PXR-USDC";
const UTF8_BOM: &[u8] = b"\xEF\xBB\xBF";

/// Reads a layer from the bytes of a file: rejects binary `usdc` files and text that is
/// not UTF-8 (with the offset of the first bad byte), then parses it like [`parse_layer`].
///
/// usd-core ignores the rest of the header line after the version, whatever its bytes, so
/// invalid UTF-8 there is accepted: those bytes are read as `?` (offsets stay the same).
pub fn read_layer_bytes(bytes: &[u8], mode: HeaderMode) -> Result<model::Layer, ParseError> {
    if bytes.starts_with(USDC_MAGIC) {
        return Err(ParseError {
            offset: 0,
            message: "not a text layer: this is a binary usdc (crate) file".into(),
        });
    }
    if bytes.starts_with(UTF8_BOM) {
        return Err(ParseError {
            offset: 0,
            message: "the layer starts with a UTF-8 byte order mark, which usd-core rejects".into(),
        });
    }
    match std::str::from_utf8(bytes) {
        Ok(text) => parse_layer(text, mode),
        Err(error) => {
            let header_end = bytes
                .iter()
                .position(|&b| b == b'\n')
                .unwrap_or(bytes.len());
            if mode == HeaderMode::Usda && error.valid_up_to() < header_end {
                let mut repaired = bytes.to_vec();
                replace_invalid_utf8(&mut repaired[..header_end]);
                if let Ok(text) = std::str::from_utf8(&repaired) {
                    return parse_layer(text, mode);
                }
            }
            let offset = error.valid_up_to();
            Err(ParseError {
                offset,
                message: format!("invalid UTF-8 (byte 0x{:02x})", bytes[offset]),
            })
        }
    }
}

/// Overwrites every byte of an invalid UTF-8 sequence with `?`, in place.
fn replace_invalid_utf8(bytes: &mut [u8]) {
    let mut start = 0;
    while let Err(error) = std::str::from_utf8(&bytes[start..]) {
        let bad_start = start + error.valid_up_to();
        let bad_len = error.error_len().unwrap_or(bytes.len() - bad_start);
        bytes[bad_start..bad_start + bad_len].fill(b'?');
        start = bad_start + bad_len;
    }
}
