//! A bounded, seeded fuzz pass over the spec stages: parser, validator, generator and runtime
//! evaluator. Seeds are the shipped specs, the test fixtures and `tests/fuzz_corpus/spec/`
//! (inputs that once broke a stage, kept as regressions); each iteration applies a few random
//! byte- and token-level mutations. Every input must load or be refused with a `SpecError`;
//! what loads must generate code or refuse with an error, and evaluate, never panic.
//!
//! `POEKIN_FUZZ_ITERS` sets the number of iterations (default 2000, a few seconds); a panic
//! writes the input to `target/fuzz-crash-<i>.toml` to add to the corpus.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;

use poekin::sample::SplitMix64;
use poekin::{Engine, JacobianKind, Robot};
use poekin_codegen::{SpecSource, generate_to_string};

/// Tokens that have broken TOML readers, numeric code or identifiers somewhere.
const TOKENS: &[&str] = &[
    "nan",
    "-nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e-308",
    "5e-324",
    "0",
    "-0",
    "1e6",
    "1000001",
    "\"pi/0\"",
    "\"1e999*pi\"",
    "\"9223372036854775807*pi/2\"",
    "\u{feff}",
    "\r\n",
    "\r",
    "\n",
    "[",
    "]",
    "{",
    "}",
    "[[",
    "]]",
    "\"",
    "'''",
    "\"\"\"",
    "\\",
    "\\u0000",
    "=",
    ",",
    ".",
    "#",
    "\0",
    "é",
    "\u{10ffff}",
    "[[frames]]",
    "[[joints]]",
    "[[screws]]",
    "[dh]",
    "[[dh.rows]]",
    "parent = \"base\"",
    "name = \"base\"",
    "name = \"jacobian\"",
    "name = \"Yaw\"",
    "drive = {}",
    "home = []",
    "omega = [0, 0, 1, 0]",
    "true",
    "1979-05-27",
];

fn mutate(rng: &mut SplitMix64, text: &[u8]) -> Vec<u8> {
    let mut t = text.to_vec();
    let pick = |rng: &mut SplitMix64, n: usize| (rng.next_u64() % (n as u64 + 1)) as usize;
    // Mostly one mutation, so that many inputs stay valid and reach the later stages.
    for _ in 0..1 + usize::from(rng.next_u64().is_multiple_of(4)) {
        let at = pick(rng, t.len());
        match rng.next_u64() % 8 {
            0 => {
                if at < t.len() {
                    t[at] ^= 1 << (rng.next_u64() % 8);
                }
            }
            1 => t.insert(at, rng.next_u64() as u8),
            2 => {
                let tok = TOKENS[rng.next_u64() as usize % TOKENS.len()];
                t.splice(at..at, tok.bytes());
            }
            3 => {
                let end = (at + pick(rng, 40)).min(t.len());
                t.drain(at..end);
            }
            4 => {
                let end = (at + pick(rng, 200)).min(t.len());
                let copy = t[at..end].to_vec();
                t.splice(at..at, copy);
            }
            5 => t.truncate(at),
            6 => {
                // Deep nesting: arrays or inline tables hundreds of levels deep.
                let depth = 1 + pick(rng, 600);
                let (open, close) = if rng.next_u64().is_multiple_of(2) {
                    ("[", "]")
                } else {
                    ("{a=", "}")
                };
                let nest = format!("\nx = {}1{}\n", open.repeat(depth), close.repeat(depth));
                t.splice(at..at, nest.bytes());
            }
            _ => {
                // Replace a value after an `=` on the line at `at` with a token.
                let line_start = t[..at]
                    .iter()
                    .rposition(|&b| b == b'\n')
                    .map_or(0, |i| i + 1);
                let line_end = t[at..]
                    .iter()
                    .position(|&b| b == b'\n')
                    .map_or(t.len(), |i| at + i);
                if let Some(eq) = t[line_start..line_end].iter().position(|&b| b == b'=') {
                    let tok = TOKENS[rng.next_u64() as usize % TOKENS.len()];
                    t.splice(line_start + eq + 1..line_end, format!(" {tok}").bytes());
                }
            }
        }
    }
    t
}

fn seeds() -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    for dir in [
        "psm-spec",
        "tests/fixtures",
        "tests/fixtures/codegen",
        "tests/fuzz_corpus/spec",
    ] {
        let mut files: Vec<_> = std::fs::read_dir(dir)
            .unwrap_or_else(|e| panic!("{dir}: {e}"))
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        files.sort();
        for p in files {
            out.push((p.display().to_string(), std::fs::read(&p).unwrap()));
        }
    }
    out
}

/// Every stage on one input; `Err` when it was refused (by a stage that may refuse).
fn exercise(bytes: &[u8], file: Option<&Path>, generate: bool) -> Result<(), String> {
    let robot = match file {
        Some(p) => Robot::from_file(p),
        None => Robot::from_source(&String::from_utf8_lossy(bytes), "fuzz.toml"),
    }
    .map_err(|e| e.to_string())?;
    let m = robot.model();
    let q: Vec<f64> = m.joints.iter().map(|j| 0.5 * (j.lower + j.upper)).collect();
    for f in 0..m.frames.len() {
        let _ = robot.fk(f, &q);
        let _ = robot.jacobian_with(Engine::Poe, JacobianKind::Body, f, &q);
        if m.dh.is_some() {
            let _ = robot.fk_with(Engine::Dh, f, &q);
        }
    }
    if generate {
        let text = String::from_utf8_lossy(bytes).into_owned();
        generate_to_string(&SpecSource::new("fuzz.toml", text)).map_err(|e| e.to_string())?;
    }
    Ok(())
}

#[test]
fn mutated_specs_never_panic() {
    let iters: usize = std::env::var("POEKIN_FUZZ_ITERS").map_or(2000, |v| v.parse().unwrap());
    let seeds = seeds();
    let mut rng = SplitMix64(0xf022);
    let tmp = std::env::temp_dir().join(format!("poekin-fuzz-{}.toml", std::process::id()));
    let (mut loaded, mut generated) = (0, 0);
    for i in 0..iters {
        let (name, seed) = &seeds[rng.next_u64() as usize % seeds.len()];
        let input = mutate(&mut rng, seed);
        // Some inputs go through the file reader (bytes that are not UTF-8, the size limit).
        let via_file = i % 16 == 0;
        if via_file {
            std::fs::write(&tmp, &input).unwrap();
        }
        let generate = i % 4 == 0;
        let result = catch_unwind(AssertUnwindSafe(|| {
            exercise(&input, via_file.then_some(tmp.as_path()), generate)
        }));
        match result {
            Ok(Ok(())) => {
                loaded += 1;
                generated += usize::from(generate);
            }
            Ok(Err(_)) => {}
            Err(_) => {
                let out = format!("target/fuzz-crash-{i}.toml");
                let _ = std::fs::write(&out, &input);
                panic!("iteration {i} (mutated {name}) panicked; input written to {out}");
            }
        }
    }
    let _ = std::fs::remove_file(&tmp);
    eprintln!("{iters} mutated specs: {loaded} loaded, {generated} generated, none panicked");
    // The mutations are not all fatal: the pass exercises the later stages too.
    assert!(loaded > iters / 50, "only {loaded} of {iters} loaded");
}

/// Each corpus entry: its expected outcome is in its first line (`# expect: ok` or
/// `# expect: error <text>`), so a regression is caught, not only a panic.
#[test]
fn corpus_regressions() {
    let dir = Path::new("tests/fuzz_corpus/spec");
    let mut n = 0;
    for (name, bytes) in seeds()
        .into_iter()
        .filter(|(n, _)| n.starts_with(&*dir.to_string_lossy()))
    {
        let text = String::from_utf8_lossy(&bytes);
        let first = text
            .trim_start_matches('\u{feff}')
            .lines()
            .next()
            .unwrap_or("")
            .trim_end();
        let expect = first
            .strip_prefix("# expect: ")
            .unwrap_or_else(|| panic!("{name}: first line must be `# expect: …`"));
        let got = exercise(&bytes, Some(Path::new(&name)), true);
        match (expect.strip_prefix("error "), &got) {
            (None, Ok(())) if expect == "ok" => {}
            (Some(want), Err(e)) if e.contains(want) => {}
            _ => panic!("{name}: expected {expect}, got {got:?}"),
        }
        n += 1;
    }
    assert!(n >= 5, "corpus has {n} entries");
}
