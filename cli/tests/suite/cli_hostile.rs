//! The `poekin` binary under hostile input: stdin that is a directory, `/dev/zero` as a spec,
//! huge counts, negative tolerances, a target 1e308 m away, and a seeded fuzz pass of JSON
//! lines for `fk`, `jacobian` and `ik` (every line answered, never a panic or a hang).

use std::io::Write;
use std::process::{Command, Output, Stdio};

use poekin::sample::SplitMix64;

const CLASSIC: &str = "psm-spec/psm-classic.toml";

fn poekin_with(args: &[&str], stdin: Stdio, input: Option<&[u8]>) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_poekin"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .stdin(stdin)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run poekin");
    if let Some(bytes) = input {
        let mut s = child.stdin.take().expect("stdin");
        // Writing may fail once poekin has stopped reading; that is its choice.
        let _ = s.write_all(bytes);
    }
    let out = child.wait_with_output().expect("poekin output");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "poekin panicked: {err}");
    out
}

fn poekin(args: &[&str], input: &[u8]) -> Output {
    poekin_with(args, Stdio::piped(), Some(input))
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn stdin_that_is_a_directory_is_one_error() {
    crate::common::at_root();
    let dir = std::fs::File::open("tests").expect("open a directory");
    let out = poekin_with(&["fk", CLASSIC], Stdio::from(dir), None);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(text.lines().count(), 1, "{text}");
    assert!(text.contains("line 1: cannot read input"), "{text}");
    assert_eq!(out.status.code(), Some(1));
}

#[test]
fn dev_zero_and_directories_are_not_specs() {
    crate::common::at_root();
    for cmd in ["check", "gen", "fk"] {
        let out = poekin(
            &[cmd, "/dev/zero", "--q", "0"][..if cmd == "fk" { 4 } else { 2 }],
            b"",
        );
        assert_eq!(out.status.code(), Some(1), "{cmd}");
        assert!(
            stderr(&out).contains("MAX_SPEC_BYTES"),
            "{cmd}: {}",
            stderr(&out)
        );
    }
    let out = poekin(&["check", "tests"], b"");
    assert!(stderr(&out).contains("is a directory"), "{}", stderr(&out));
}

#[test]
fn huge_counts_are_usage_errors() {
    crate::common::at_root();
    let huge = "18446744073709551615";
    for args in [
        vec!["check", CLASSIC, "--samples", huge],
        vec!["bench", CLASSIC, "--configs", huge],
        vec!["bench", CLASSIC, "--passes", huge],
        vec!["bench-ik", CLASSIC, "--targets", huge],
        vec!["ik", CLASSIC, "--method", "dls", "--max-iterations", huge],
        vec!["ik", CLASSIC, "--method", "dls", "--restarts", huge],
    ] {
        let out = poekin(&args, b"");
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        assert!(
            stderr(&out).contains("is not in"),
            "{args:?}: {}",
            stderr(&out)
        );
    }
}

#[test]
fn negative_tolerance_is_refused_by_name() {
    crate::common::at_root();
    for args in [
        ["check", CLASSIC, "--tol", "-1"],
        ["check", CLASSIC, "--tol=-1", "--samples=1"],
    ] {
        let out = poekin(&args, b"");
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        assert!(
            stderr(&out).contains("--tol must be a finite number >= 0"),
            "{args:?}: {}",
            stderr(&out)
        );
    }
}

#[test]
fn far_target_is_an_error_line() {
    crate::common::at_root();
    let target = "1,0,0,1e308, 0,1,0,0, 0,0,1,0, 0,0,0,1";
    let out = poekin(&["ik", CLASSIC, "--target", target], b"");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("\"error\"") && text.contains("from the base"),
        "{text}"
    );
    assert!(!text.contains("null"), "{text}");
    assert_eq!(out.status.code(), Some(1));
}

#[test]
fn windows_spec_and_json_lines_are_accepted() {
    crate::common::at_root();
    let spec = std::fs::read_to_string(CLASSIC).unwrap();
    let path = std::env::temp_dir().join(format!("poekin-win-{}.toml", std::process::id()));
    let mut bytes = b"\xEF\xBB\xBF".to_vec();
    bytes.extend(spec.replace('\n', "\r\n").bytes());
    std::fs::write(&path, bytes).unwrap();
    let p = path.to_str().unwrap();
    let out = poekin(&["check", p, "--samples", "10"], b"");
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let out = poekin(
        &["fk", CLASSIC],
        b"\xEF\xBB\xBF{\"q\": [0, 0, 0.1, 0, 0, 0]}\r\n",
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.starts_with("{\"T\""), "{text}");
    assert_eq!(out.status.code(), Some(0));
    let _ = std::fs::remove_file(&path);
}

#[test]
fn overlong_and_non_utf8_lines_get_one_error_each() {
    crate::common::at_root();
    let mut input = vec![b'['; 2 << 20];
    input.extend(b"\n\xff\xfe\n{\"q\": [0, 0, 0.1, 0, 0, 0]}\n");
    let out = poekin(&["fk", CLASSIC], &input);
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 3, "{text}");
    assert!(
        lines[0].contains("line 1: line longer than"),
        "{}",
        lines[0]
    );
    assert!(lines[1].contains("line 2: not UTF-8"), "{}", lines[1]);
    assert!(lines[2].starts_with("{\"T\""), "{}", lines[2]);
}

/// Seeded mutations of valid query lines: every non-blank line gets exactly one answer.
#[test]
fn fuzzed_json_lines_are_each_answered() {
    crate::common::at_root();
    let seeds: [(&str, &[&str], &str); 3] = [
        ("fk", &[], r#"{"q": [0.3, -0.2, 0.12, 0.7, 0.4, 0.5]}"#),
        (
            "jacobian",
            &["--kind", "body"],
            r#"{"q": [0.3, -0.2, 0.12, 0.7, 0.4, 0.5]}"#,
        ),
        (
            "ik",
            &[
                "--method",
                "dls",
                "--restarts",
                "0",
                "--max-iterations",
                "20",
            ],
            r#"{"T": [[0, 1, 0, 0.05], [1, 0, 0, 0.02], [0, 0, -1, -0.15], [0, 0, 0, 1]], "q0": [0, 0, 0.12, 0, 0, 0]}"#,
        ),
    ];
    let tokens: &[&str] = &[
        "1e999",
        "-1e999",
        "NaN",
        "null",
        "\"x\"",
        "[]",
        "{}",
        "-0",
        "1e308",
        "5e-324",
        ",",
        "]",
        "[",
        "\"",
        "\\",
        "\u{feff}",
        "é",
        "true",
        "[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[",
    ];
    let mut rng = SplitMix64(0x7e57);
    for (cmd, extra, seed) in seeds {
        let mut input = Vec::new();
        let mut expected = 0;
        for _ in 0..200 {
            let mut line = seed.as_bytes().to_vec();
            for _ in 0..1 + rng.next_u64() % 3 {
                let at = (rng.next_u64() % (line.len() as u64 + 1)) as usize;
                match rng.next_u64() % 4 {
                    0 if at < line.len() => line[at] = rng.next_u64() as u8,
                    1 => line.truncate(at),
                    2 => {
                        let t = tokens[rng.next_u64() as usize % tokens.len()];
                        line.splice(at..at, t.bytes());
                    }
                    _ => {
                        let end = (at + 8).min(line.len());
                        line.drain(at..end);
                    }
                }
            }
            // A line is a line: a mutated newline would split it.
            line.retain(|&b| b != b'\n');
            let blank = std::str::from_utf8(&line).is_ok_and(|s| s.trim().is_empty());
            expected += usize::from(!blank);
            input.extend(&line);
            input.push(b'\n');
        }
        let mut args = vec![cmd, CLASSIC];
        args.extend_from_slice(extra);
        let out = poekin(&args, &input);
        let text = String::from_utf8_lossy(&out.stdout);
        assert_eq!(text.lines().count(), expected, "{cmd}");
        for l in text.lines() {
            let v: serde_json::Value =
                serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}"));
            assert!(v.is_object(), "{l}");
        }
        assert!(matches!(out.status.code(), Some(0 | 1)), "{cmd}");
    }
}
