//! redundant-fallback: a light's authored default that equals the fallback its own prim
//! definition gives (DistantLight's `inputs:intensity` 50000, MeshLightAPI's
//! materialSyncMode materialGlowTintsLight, a light's collection includeRoot 1) and that
//! overrides no weaker opinion. It changes nothing, and hides the intent: the next
//! reader cannot tell a deliberate value from noise.
//!
//! Values compare as the reader stores them: rounded to the attribute's declared width
//! (f32 for `float`, binary16 for `half`) and widened to f64, which is exact, so the
//! comparison is the one usd-core makes between its stored value and the fallback. f64
//! `==` means `-0` equals a `0` fallback and `nan` equals nothing.

use super::common::{is_light_filter, layer_text};
use crate::compose::{LayerId, Prim, ResolvedProperty};
use crate::lint::{
    AuthoredPrim, Category, Context, Diagnostic, Edit, Fix, FixAvailability, Needs, Rule, RuleMeta,
    Severity,
};
use crate::source::Span;
use crate::usda::model::{AuthoredValue, PropertySpec, SlotRef};

pub const META: &RuleMeta = &RuleMeta {
    id: "redundant-fallback",
    category: Category::Fallback,
    severity: Severity::Info,
    fix: FixAvailability::Safe,
    usd_core: None,
    summary: "an authored default equal to the schema fallback",
    needs: Needs::EachPrim,
    options: &[],
    doc: include_str!("../../rules/redundant-fallback.md"),
};

pub struct RedundantFallback;

/// Whether a weaker spec authors a value the default overrides (a value block does
/// not count: it resolves to the fallback too).
fn overrides_a_value(weaker: &[(usize, &PropertySpec)]) -> bool {
    weaker.iter().any(|(_, spec)| {
        spec.time_samples().is_some()
            || spec.default().is_some_and(|slot| {
                !matches!(
                    slot.value,
                    crate::usda::model::AuthoredValue::Value(crate::value::Value::Blocked)
                )
            })
    })
}

/// Deletes the property statement: its whole line when nothing else is on it.
/// None when the statement carries more than the default (metadata, time samples,
/// connections), which deleting would lose.
fn delete_statement(text: &str, spec: &PropertySpec) -> Option<Span> {
    let slot = spec.default()?;
    if !spec.fields().entries.is_empty()
        || spec.time_samples().is_some()
        || spec.connections().is_some()
        || slot.span.start < spec.span.start
        || slot.span.end > spec.span.end
    {
        return None;
    }
    let (start, end) = (spec.span.start as usize, spec.span.end as usize);
    // Byte by byte: the newlines are a line's indentation away, nearer than a vectorised
    // search pays for (10^5 findings on the light-heavy bench).
    let line_start = text
        .get(..start)?
        .bytes()
        .rposition(|b| b == b'\n')
        .map_or(0, |i| i + 1);
    let line_end = text
        .get(end..)?
        .bytes()
        .position(|b| b == b'\n')
        .map_or(text.len(), |i| end + i + 1);
    let alone = is_blank(&text[line_start..start]) && is_blank(&text[end..line_end]);
    Some(if alone {
        Span::new(line_start, line_end)
    } else {
        spec.span
    })
}

/// Whether `part` is whitespace only, as `char::is_whitespace` judges it. One pass: `trim`
/// scans from both ends. Spaces (nearly every indentation) are one compare, other ASCII
/// whitespace is answered without decoding.
fn is_blank(part: &str) -> bool {
    const SPACES: &[u8; 64] = &[b' '; 64];
    SPACES.get(..part.len()) == Some(part.as_bytes())
        || part.bytes().all(|b| b.is_ascii_whitespace() || b == 0x0b)
        || part.chars().all(char::is_whitespace)
}

impl Rule for RedundantFallback {
    fn meta(&self) -> &'static RuleMeta {
        META
    }

    fn check_prims(&self, ctx: &Context, prims: &[AuthoredPrim], out: &mut Vec<Diagnostic>) {
        let mut found: Vec<Redundant> = Vec::new();
        for authored in prims {
            let (id, prim) = (authored.id, authored.prim);
            if !(authored.is_light || is_light_filter(ctx, id)) {
                continue;
            }
            for (name, specs, def) in authored.properties() {
                let Some(def) = def else {
                    continue;
                };
                let Some(fallback) = def.fallback() else {
                    continue;
                };
                // Most authored values differ from the fallback: the strongest default,
                // when the layer holds it read, is compared in place, not resolved (and
                // copied) first. A block differs from every fallback too.
                let strongest = specs.iter().find_map(|(_, spec)| spec.default());
                if let Some(SlotRef {
                    value: AuthoredValue::Value(value),
                    ..
                }) = strongest
                    && value != fallback
                {
                    continue;
                }
                let property = ResolvedProperty {
                    specs: specs.into(),
                };
                let Some(resolved) = ctx.stage.default_value(prim, &property) else {
                    continue;
                };
                if resolved.value.as_ref() != Some(fallback) {
                    continue;
                }
                let Some(position) = property.specs.iter().position(|(_, spec)| {
                    spec.default()
                        .is_some_and(|slot| std::ptr::eq(slot.value, resolved.slot.value))
                }) else {
                    continue;
                };
                let spec = property.specs[position].1;
                // A differently typed opinion is attribute-type-mismatch's business.
                if spec.type_name() != def.type_name()
                    || overrides_a_value(&property.specs[position + 1..])
                {
                    continue;
                }
                found.push(Redundant {
                    prim,
                    name,
                    fallback_schema: def.fallback_schema(),
                    layer: prim.opinions[resolved.opinion].layer,
                    span: resolved.slot.span,
                    spec,
                });
            }
        }
        out.reserve_exact(found.len());
        out.extend(found.iter().map(|redundant| redundant.diagnostic(ctx)));
    }
}

/// A redundant default the walk found, made a diagnostic once every finding of the chunk
/// is known: the output is sized once, where 10^5 large diagnostics grown by doubling
/// were copied about twice over.
struct Redundant<'w, 'a> {
    prim: &'w Prim<'a>,
    name: &'a str,
    fallback_schema: &'static str,
    layer: LayerId,
    /// The authored default's.
    span: Span,
    spec: &'a PropertySpec,
}

impl Redundant<'_, '_> {
    fn diagnostic(&self, ctx: &Context) -> Diagnostic {
        let Redundant { name, layer, .. } = *self;
        let text = layer_text(ctx, layer);
        let authored = text.get(self.span.range()).unwrap_or("");
        let diagnostic = Diagnostic::new(
            META,
            // Concatenated: format! grew the string piece by piece, for 10^4 findings.
            [
                "`",
                name,
                "` is authored as ",
                authored,
                ", the ",
                self.fallback_schema,
                " fallback",
            ]
            .concat(),
            layer,
            self.span,
        )
        .prim(&self.prim.path)
        .property(self.spec.interned_name())
        .help("remove the opinion: the schema already answers this value");
        let Some(span) = delete_statement(text, self.spec) else {
            return diagnostic;
        };
        diagnostic.fix(Fix {
            applicability: FixAvailability::Safe,
            message: ["delete `", name, "`"].concat(),
            edits: vec![Edit {
                layer,
                span,
                replacement: String::new(),
            }],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::is_blank;

    /// Blank is `char::is_whitespace` throughout: the ASCII answer first, the vertical tab
    /// and non-ASCII spaces (no-break, em) by decoding, anything else not blank.
    #[test]
    fn blank_is_whitespace_as_char_judges_it() {
        let spaces = " ".repeat(70);
        for blank in [
            "",
            "    ",
            " \t\r\n",
            "\u{0b}\u{0c}",
            "\u{a0} \u{2003}\t",
            &spaces,
        ] {
            assert!(is_blank(blank), "{blank:?}");
        }
        let spaces_then = format!("{}x", &spaces[..20]);
        for not_blank in ["  x", "\u{a0}x", "\u{200b}", "}", &spaces_then] {
            assert!(!is_blank(not_blank), "{not_blank:?}");
        }
    }
}
