//! A spec is input from strangers: no string in it may become code in the user's crate.
//! One test per path by which spec text reaches generated code: the header comment (the
//! description, the spec's file name, the robot name), identifiers, string constants, docs.

use poekin_codegen::{Error, SpecErrorKind, SpecSource, generate_to_string};

/// A one-joint DH spec with the given description line (a TOML basic string body).
fn spec(description: &str) -> String {
    format!(
        r#"format_version = 1
robot = "arm"
description = "{description}"
default_frame = "tip"
[[joints]]
name = "shoulder"
kind = "revolute"
lower = -1.5
upper = 1.5
[dh]
convention = "modified"
[[dh.rows]]
name = "link1"
parent = "base"
kind = "revolute"
drive = {{ shoulder = 1 }}
[[dh.rows]]
name = "tip"
parent = "link1"
kind = "fixed"
a = 0.3
"#
    )
}

/// Rust that must never be compiled, as a TOML basic-string body (quotes escaped for TOML).
const PAYLOAD: &str = r#"compile_error!(\"injected\");"#;

/// The generated file's tokens (comments dropped by the parser), as text.
fn tokens(code: &str) -> String {
    let file = syn::parse_file(code).unwrap_or_else(|e| panic!("generated code must parse: {e}"));
    quote::ToTokens::to_token_stream(&file).to_string()
}

/// Generated code is safe: it parses, no payload reached the tokens, the header is comment
/// lines only, and no character that changes how a line is read or lexed survives.
fn assert_safe(code: &str) {
    let t = tokens(code);
    assert!(!t.contains("compile_error"), "payload became code:\n{code}");
    for line in code.lines().take_while(|l| !l.is_empty()) {
        assert!(
            line.starts_with("//"),
            "header line is not a comment: {line:?}"
        );
    }
    for c in code.chars() {
        assert!(
            !matches!(c, '\r' | '\u{2028}' | '\u{2029}' | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}'),
            "generated code holds {c:?}"
        );
    }
}

fn generate(name: &str, text: &str) -> String {
    generate_to_string(&SpecSource::new(name, text)).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn description_with_newline_stays_in_the_comment() {
    let code = generate("arm.toml", &spec(&format!("an arm\\n{PAYLOAD}\\n")));
    assert_safe(&code);
    // What the spec said is still readable, escaped, on the header line.
    assert!(
        code.contains(r#"an arm\ncompile_error!("injected");\n"#),
        "{code}"
    );
}

#[test]
fn description_with_crlf_and_bare_cr() {
    for d in ["a\\r\\nb", "a\\rb", "\\r\\n\\r\\n"] {
        let code = generate("arm.toml", &spec(&format!("{d}{PAYLOAD}")));
        assert_safe(&code);
    }
}

#[test]
fn description_with_unicode_line_separators_and_bidi_overrides() {
    for d in [
        "\\u2028", "\\u2029", "\\u202e", "\\u2066", "\\u0085", "\\u000b", "\\u000c", "\\u0000",
    ] {
        let code = generate("arm.toml", &spec(&format!("x{d}{PAYLOAD}")));
        assert_safe(&code);
    }
}

#[test]
fn description_closing_a_block_comment_is_harmless() {
    let code = generate("arm.toml", &spec(&format!("*/ {PAYLOAD} /* // */")));
    assert_safe(&code);
}

#[test]
fn spec_file_name_with_newline_stays_in_the_comment() {
    let name = "evil\ncompile_error!(\"injected\");\r\n.toml";
    let code = generate(name, &spec("fine"));
    assert_safe(&code);
}

#[test]
fn names_that_are_not_identifiers_are_refused() {
    // Names reach identifiers (`q_<joint>`, `fk_<frame>`) and string constants; only ASCII
    // identifiers pass validation, so quotes, newlines and raw identifiers never get there.
    for bad in [
        "sh\\\"oulder",
        "sh\\noulder",
        "r#fn",
        "fk-tip",
        "épaule",
        "1st",
    ] {
        let text = spec("x").replace("name = \"shoulder\"", &format!("name = \"{bad}\""));
        match generate_to_string(&SpecSource::new("arm.toml", text)) {
            Err(Error::Spec(e)) => {
                assert!(
                    matches!(e.kind, SpecErrorKind::InvalidName(_)),
                    "{bad}: {e}"
                );
                assert_eq!(e.field, "joints[0].name", "{bad}");
            }
            other => panic!("{bad}: expected an invalid-name error, got {other:?}"),
        }
    }
}

#[test]
fn keyword_names_become_prefixed_identifiers() {
    // A joint called `fn` and a frame called `match` are fine: generated identifiers are
    // always prefixed (`q_fn`, `fk_match`), and names in constants are string literals.
    let text = spec("x")
        .replace("name = \"shoulder\"", "name = \"fn\"")
        .replace("{ shoulder = 1 }", "{ \"fn\" = 1 }")
        .replace("name = \"tip\"", "name = \"match\"")
        .replace("default_frame = \"tip\"", "default_frame = \"match\"");
    let code = generate("arm.toml", &text);
    let t = tokens(&code);
    assert!(t.contains("fk_match"), "{code}");
    assert!(
        code.contains("pub const JOINT_NAMES: [&str; N] = [\"fn\"];"),
        "{code}"
    );
}
