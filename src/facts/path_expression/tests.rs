//! Unit tests with expectations taken from usd-core 26.11 sessions (the
//! oracle), not from this code.

use super::*;

fn text(input: &str) -> String {
    match parse(input) {
        Ok(expression) => expression.to_string(),
        Err(error) => panic!("{input:?} failed: {error}"),
    }
}

fn error(input: &str) -> (usize, String) {
    match parse(input) {
        Ok(expression) => panic!("{input:?} parsed as {expression}"),
        Err(error) => (error.column, error.message),
    }
}

#[test]
fn canonical_text_matches_usd_core() {
    assert_eq!(text(""), "");
    assert_eq!(text("//"), "//");
    assert_eq!(text("/a//b"), "/a//b");
    assert_eq!(text("{isa:Mesh}"), "{isa:\"Mesh\"}");
    assert_eq!(
        text("/a{isa(Mesh, strict=true)}"),
        "/a{isa(\"Mesh\", strict=1)}"
    );
    assert_eq!(text("/a\t/b"), "/a /b");
    assert_eq!(text("/a\n/b"), "/a");
    assert_eq!(text("~//"), "");
    assert_eq!(text("// + /a"), "//");
    assert_eq!(text("(//) - /a"), "~/a");
    assert_eq!(text("~(~/a)"), "/a");
    assert_eq!(text("(/a & /b) + /c"), "(/a & /b) + /c");
    assert_eq!(text("/a & /b + /c"), "/a & /b + /c");
    assert_eq!(text("/a - (/b - /c)"), "/a - (/b - /c)");
    assert_eq!(text("%../a:x"), "%../a:x");
    assert_eq!(text("{f(,)}"), "{f(\"\", \"\")}");
    assert_eq!(
        text("{f:99999999999999999999,-0,1e400}"),
        "{f:\"99999999999999999999\",0,inf}"
    );
    assert_eq!(text("{(a and b) and c}"), "{a and b and c}");
    assert_eq!(text("{not(x)}"), "{not x}");
    assert_eq!(text("/a{f: x}"), "/a{f:\"\" x}");
}

#[test]
fn errors_match_usd_core_columns_and_messages() {
    assert_eq!(error("  "), (3, "expected path expression".to_owned()));
    assert_eq!(error("~~/a"), (2, "expected path expression".to_owned()));
    assert_eq!(
        error("(/a"),
        (4, "expected ')' to close expression group".to_owned())
    );
    assert_eq!(
        error("/a[b"),
        (5, "expected ']' to close bracket class".to_owned())
    );
    assert_eq!(
        error("/a."),
        (4, "expected property pattern element after '.'".to_owned())
    );
    assert_eq!(
        error("../"),
        (4, "expected path pattern element after '/'".to_owned())
    );
    assert_eq!(
        error("//.color"),
        (3, "expected end of path expression".to_owned())
    );
    assert_eq!(error("%/a:"), (5, "expected identifier".to_owned()));
    assert_eq!(
        error("%/a"),
        (4, "expected expression reference path after '/'".to_owned())
    );
    assert_eq!(
        error("/a +"),
        (5, "expected path expression after operator".to_owned())
    );
    assert_eq!(error("{isa:1.5e}"), (10, "expected digits".to_owned()));
    assert_eq!(
        error("{f(k=1, 2)}"),
        (9, "expected keyword argument after ','".to_owned())
    );
    assert_eq!(
        error("{a and}"),
        (7, "expected predicate expression after operator".to_owned())
    );
    // usd-core counts bytes (11); the column here counts characters.
    assert_eq!(error("{f:\"é\"} x(").0, 10);
}

#[test]
fn deep_nesting_is_an_error_not_a_crash() {
    let deep = format!("{}/a{}", "(".repeat(5000), ")".repeat(5000));
    assert!(parse(&deep).is_err());
}

#[test]
fn references_resolve_and_simplify() {
    let expression = parse("/a + %_ + %/B:c").unwrap_or_default();
    assert!(expression.contains_references());
    let weaker = parse("//").unwrap_or_default();
    let resolved = expression.resolve_references(Some(&weaker), &mut |_, _| None);
    assert_eq!(resolved.to_string(), "//");
    let resolved = expression.resolve_references(None, &mut |path, name| {
        assert_eq!((path, name), ("/B", "c"));
        parse("/x").ok()
    });
    assert_eq!(resolved.to_string(), "/a + /x");
    assert!(!resolved.contains_references());
}

#[test]
fn relative_patterns_anchor_at_the_collection_prim() {
    let expression = parse("b ../c .// %:other %../x:y").unwrap_or_default();
    assert_eq!(
        expression.make_absolute("/A/B").to_string(),
        "/A/B/b /A/c /A/B// %:other %/A/x:y"
    );
    // `..` above the root leaves the pattern relative, so nothing matches.
    assert!(
        !parse("../../x")
            .unwrap_or_default()
            .make_absolute("/A")
            .is_complete()
    );
}

/// An absolute expression is anchored as it is, borrowed: every collection's expression is
/// anchored, and copying the tree was most of the work. A relative one is anchored anew.
#[test]
fn an_absolute_expression_is_anchored_without_a_copy() {
    let absolute = parse("/A/b + %/B:c").unwrap_or_default();
    let anchored = absolute.absolute("/Elsewhere");
    assert!(matches!(anchored, Cow::Borrowed(_)));
    assert_eq!(anchored.to_string(), "/A/b + %/B:c");
    let relative = parse("b %:other").unwrap_or_default();
    let anchored = relative.absolute("/A");
    assert!(matches!(anchored, Cow::Owned(_)));
    assert_eq!(anchored.to_string(), "/A/b %:other");
}
