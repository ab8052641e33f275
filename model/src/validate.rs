//! Limits on what a spec may hold and the checks that keep hostile or accidental input from
//! hanging, exhausting memory or producing code that does not compile.
//!
//! Everything here runs in linear (or `n log n`) time in the size of the spec, so that a spec
//! at the limits is refused or accepted in milliseconds. The limits are documented in
//! `psm-spec/README.md` ("Limits"); a spec beyond one gets a [`SpecErrorKind::Limit`] error
//! naming the limit.

use std::collections::HashMap;
use std::io::Read;
use std::path::Path;

use crate::error::{Location, SpecError, SpecErrorKind};

/// Largest spec file (bytes). The shipped specs are under 10 KB; a 256-frame chain is ~60 KB.
pub const MAX_SPEC_BYTES: usize = 1 << 20;
/// Longest name (robot, joint, screw, frame, DH row), in ASCII characters. Names become Rust
/// identifiers, and the robot name a file name (`<robot>.rs`).
pub const MAX_NAME_LEN: usize = 64;
/// Most joints (entries of q).
pub const MAX_JOINTS: usize = 256;
/// Most `[[screws]]` entries, and most screws after the ones derived from DH rows are added.
pub const MAX_SCREWS: usize = 512;
/// Most output frames: `[[frames]]` entries plus the frames derived from DH rows.
pub const MAX_FRAMES: usize = 512;
/// Most `[[dh.rows]]`.
pub const MAX_DH_ROWS: usize = 512;
/// Most entries of one `drive` table.
pub const MAX_DRIVE_TERMS: usize = MAX_JOINTS;
/// Largest magnitude of any number in a spec: limits and lengths (m, rad), screw components,
/// angles, home and transform entries, gains. Kinematics beyond a kilometre or a thousand turns
/// is a units mistake, and bounded inputs keep every derived quantity finite.
pub const MAX_MAGNITUDE: f64 = 1e6;
/// Smallest magnitude of a non-zero gain: `q = theta / gain` must stay finite and meaningful.
pub const MIN_GAIN: f64 = 1e-6;

/// Rust keywords (strict, reserved and the 2024 edition's `gen`): refused as robot names, which
/// name a module in generated code and in a user's crate.
const KEYWORDS: &[&str] = &[
    "as", "async", "await", "break", "const", "continue", "crate", "dyn", "else", "enum", "extern",
    "false", "fn", "for", "gen", "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut",
    "pub", "ref", "return", "self", "Self", "static", "struct", "super", "trait", "true", "type",
    "unsafe", "use", "where", "while", "abstract", "become", "box", "do", "final", "macro",
    "override", "priv", "typeof", "unsized", "virtual", "yield", "try", "_",
];

/// Prefixes of the per-frame functions the code generator emits (`fk_<frame>`, …).
pub const FRAME_FUNCTIONS: [&str; 4] = ["fk", "jacobian_space", "jacobian_body", "fk_jacobian"];

fn error(file: &str, field: &str, location: Option<Location>, kind: SpecErrorKind) -> SpecError {
    SpecError {
        file: file.to_string(),
        field: field.to_string(),
        location,
        kind,
    }
}

/// Reads a spec file: at most [`MAX_SPEC_BYTES`] (so `/dev/zero` or a huge file is refused,
/// not read into memory), and UTF-8 (a bad byte is reported at its line and column).
pub fn read_spec(path: impl AsRef<Path>) -> Result<String, SpecError> {
    let path = path.as_ref();
    let file = path.display().to_string();
    let io = |e: std::io::Error| error(&file, "", None, SpecErrorKind::Io(e.to_string()));
    let f = std::fs::File::open(path).map_err(io)?;
    if f.metadata().map_err(io)?.is_dir() {
        return Err(error(
            &file,
            "",
            None,
            SpecErrorKind::Io("is a directory, not a spec file".into()),
        ));
    }
    let mut bytes = Vec::new();
    f.take(MAX_SPEC_BYTES as u64 + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() > MAX_SPEC_BYTES {
        return Err(too_big(&file));
    }
    String::from_utf8(bytes).map_err(|e| {
        let good = e.utf8_error().valid_up_to();
        let bytes = e.as_bytes();
        // The text before the bad byte is valid, so its location is exact.
        let before = std::str::from_utf8(&bytes[..good]).unwrap_or_default();
        error(
            &file,
            "",
            Some(Location::of_offset(before, good)),
            SpecErrorKind::Io(format!(
                "not UTF-8 text: invalid byte 0x{:02x}",
                bytes[good]
            )),
        )
    })
}

fn too_big(file: &str) -> SpecError {
    error(
        file,
        "",
        None,
        SpecErrorKind::Limit(format!(
            "the spec is larger than {MAX_SPEC_BYTES} bytes (MAX_SPEC_BYTES)"
        )),
    )
}

/// The text to parse: refused beyond [`MAX_SPEC_BYTES`]; a UTF-8 byte-order mark (as Windows
/// editors write) is dropped. CRLF line ends are plain TOML.
pub(crate) fn source_text<'s>(source: &'s str, file: &str) -> Result<&'s str, SpecError> {
    if source.len() > MAX_SPEC_BYTES {
        return Err(too_big(file));
    }
    Ok(source.strip_prefix('\u{feff}').unwrap_or(source))
}

/// A count against its limit: `Err` with the message when `n > max`.
pub(crate) fn count(what: &str, n: usize, max: usize, constant: &str) -> Result<(), String> {
    if n > max {
        Err(format!(
            "{n} {what}: at most {max} are supported ({constant})"
        ))
    } else {
        Ok(())
    }
}

/// Why a name is unusable, checked before its characters (so a 10 000-character name is not
/// echoed back in full): `None` when it is fine.
pub fn name_problem(s: &str) -> Option<SpecErrorKind> {
    if s.len() > MAX_NAME_LEN {
        let shown: String = s.chars().take(16).collect();
        return Some(SpecErrorKind::Limit(format!(
            "name \"{shown}…\" is {} bytes long; at most {MAX_NAME_LEN} are allowed (MAX_NAME_LEN)",
            s.len()
        )));
    }
    let mut chars = s.chars();
    let ok = matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_');
    (!ok).then(|| SpecErrorKind::InvalidName(s.to_string()))
}

/// Why a robot name is unusable beyond [`name_problem`]: a Rust keyword cannot name the
/// generated module.
pub fn robot_name_problem(s: &str) -> Option<SpecErrorKind> {
    KEYWORDS.contains(&s).then(|| {
        SpecErrorKind::Invalid(format!(
            "robot name {s:?} is a Rust keyword and cannot name the generated module"
        ))
    })
}

/// Why a number is unusable: not finite, or beyond [`MAX_MAGNITUDE`].
pub(crate) fn number_problem(x: f64) -> Option<SpecErrorKind> {
    if !x.is_finite() {
        Some(SpecErrorKind::NotFinite(x))
    } else if x.abs() > MAX_MAGNITUDE {
        Some(SpecErrorKind::Limit(format!(
            "|{x:e}| exceeds {MAX_MAGNITUDE:e} (MAX_MAGNITUDE: metres, radians and gains beyond it are units mistakes)"
        )))
    } else {
        None
    }
}

/// The first item whose parent chain runs into a cycle, with that chain up to the first
/// repeated item (`a -> b -> c -> b`). Each item is visited once: `O(n)`, where walking every chain with a
/// `contains` check is `O(n^3)` on a deep chain.
pub(crate) fn find_cycle(parents: &[Option<usize>]) -> Option<(usize, Vec<usize>)> {
    // 0: not visited, 1: on the walk in progress, 2: known to reach the base.
    let mut state = vec![0u8; parents.len()];
    for start in 0..parents.len() {
        let mut walk = Vec::new();
        let mut cur = Some(start);
        while let Some(c) = cur {
            match state[c] {
                2 => break,
                1 => {
                    // `c` is on this walk: report the walk from `start` until it repeats.
                    walk.push(c);
                    return Some((start, walk));
                }
                _ => {
                    state[c] = 1;
                    walk.push(c);
                    cur = parents[c];
                }
            }
        }
        for k in walk {
            state[k] = 2;
        }
    }
    None
}

/// A name clash: the two items and the identifier they both become.
pub(crate) struct Clash {
    /// Index of the earlier item; `None` for a dispatcher of the generated module.
    pub first: Option<usize>,
    /// Index of the later item.
    pub second: usize,
    /// The identifier both produce.
    pub ident: String,
}

/// Names that the code generator lower-cases must stay distinct: joints become `q_<name>`.
pub(crate) fn case_clash<'a>(names: impl Iterator<Item = &'a str>) -> Option<Clash> {
    let mut seen: HashMap<String, usize> = HashMap::new();
    for (i, n) in names.enumerate() {
        let id = n.to_ascii_lowercase();
        if let Some(&first) = seen.get(&id) {
            return Some(Clash {
                first: Some(first),
                second: i,
                ident: id,
            });
        }
        seen.insert(id, i);
    }
    None
}

/// Frames become the functions `fk_<frame>`, `jacobian_space_<frame>`, `jacobian_body_<frame>`
/// and `fk_jacobian_<frame>` (lower-cased) beside the dispatchers `fk`, `jacobian_space`, …:
/// the first two frames whose functions collide (`tool` and `jacobian_tool` both give
/// `fk_jacobian_tool`; `Tool` and `tool` give `fk_tool`). A frame colliding with itself is
/// impossible: the four prefixes give distinct names for one frame. A frame called `jacobian`
/// clashes with the dispatcher `fk_jacobian` (`first` is then `None`).
pub(crate) fn function_clash<'a>(frames: impl Iterator<Item = &'a str>) -> Option<Clash> {
    let mut seen: HashMap<String, Option<usize>> = FRAME_FUNCTIONS
        .iter()
        .map(|d| (d.to_string(), None))
        .collect();
    for (i, n) in frames.enumerate() {
        let lower = n.to_ascii_lowercase();
        for kind in FRAME_FUNCTIONS {
            let ident = format!("{kind}_{lower}");
            if let Some(&first) = seen.get(&ident) {
                return Some(Clash {
                    first,
                    second: i,
                    ident,
                });
            }
            seen.insert(ident, Some(i));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cycles_are_found_in_linear_time_and_named() {
        assert!(find_cycle(&[None, Some(0), Some(1)]).is_none());
        let (at, cycle) = find_cycle(&[None, Some(2), Some(1)]).unwrap();
        assert_eq!((at, cycle), (1, vec![1, 2, 1]));
        let (_, cycle) = find_cycle(&[Some(0)]).unwrap();
        assert_eq!(cycle, vec![0, 0]);
        // A tail into a cycle: the chain from the first item, up to the repeat.
        let (at, cycle) = find_cycle(&[Some(1), Some(2), Some(1)]).unwrap();
        assert_eq!((at, cycle), (0, vec![0, 1, 2, 1]));
        // A 200 000-deep chain is walked once.
        let deep: Vec<Option<usize>> = (0..200_000usize).map(|i| i.checked_sub(1)).collect();
        assert!(find_cycle(&deep).is_none());
    }

    #[test]
    fn generated_name_clashes() {
        let c = function_clash(["tool", "jacobian_tool"].into_iter()).unwrap();
        assert_eq!(
            (c.first, c.second, c.ident.as_str()),
            (Some(0), 1, "fk_jacobian_tool")
        );
        let c = function_clash(["a", "Tool", "tool"].into_iter()).unwrap();
        assert_eq!(
            (c.first, c.second, c.ident.as_str()),
            (Some(1), 2, "fk_tool")
        );
        let c = function_clash(["space", "jacobian"].into_iter()).unwrap();
        assert_eq!(
            (c.first, c.second, c.ident.as_str()),
            (None, 1, "fk_jacobian")
        );
        assert!(function_clash(["space", "body", "jacobians"].into_iter()).is_none());
        let c = case_clash(["Yaw", "pitch", "yaw"].into_iter()).unwrap();
        assert_eq!((c.first, c.second), (Some(0), 2));
    }

    #[test]
    fn names_and_numbers() {
        assert!(name_problem("yaw_1").is_none());
        assert!(matches!(
            name_problem("1a"),
            Some(SpecErrorKind::InvalidName(_))
        ));
        let long = "a".repeat(10_000);
        let Some(SpecErrorKind::Limit(m)) = name_problem(&long) else {
            panic!("long name accepted");
        };
        assert!(m.len() < 200, "{m}");
        assert!(name_problem(&"a".repeat(MAX_NAME_LEN)).is_none());
        assert!(robot_name_problem("fn").is_some() && robot_name_problem("psm").is_none());
        assert!(number_problem(1e6).is_none());
        assert!(matches!(
            number_problem(1.5e6),
            Some(SpecErrorKind::Limit(_))
        ));
        assert!(matches!(
            number_problem(f64::NAN),
            Some(SpecErrorKind::NotFinite(_))
        ));
    }
}
