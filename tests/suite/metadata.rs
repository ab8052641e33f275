//! The published crates' metadata is true: `rust-version` is exactly the newest one that the
//! locked dependencies declare (so it neither lies low nor asks too much), and both crates
//! carry what a stranger needs to depend on them. Reads `cargo metadata`; no second
//! toolchain is needed.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use serde_json::Value;

/// `cargo metadata` of the whole lock file (every platform's dependencies: a Windows user's
/// compiler counts too). Offline first; a fresh machine has not downloaded the other
/// platforms' packages (a build fetches only the host's), so then once more with the
/// registry, which `.ci/run` may reach.
fn metadata() -> Value {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let run = |extra: &[&str]| {
        std::process::Command::new(&cargo)
            .args(["metadata", "--format-version", "1", "--locked"])
            .args(extra)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .expect("run cargo metadata")
    };
    let mut out = run(&["--offline"]);
    if !out.status.success() {
        out = run(&[]);
    }
    assert!(
        out.status.success(),
        "cargo metadata failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("cargo metadata JSON")
}

fn version(v: &str) -> Vec<u64> {
    v.split('.')
        .map(|p| p.parse().expect("numeric version"))
        .collect()
}

const PUBLISHED: [&str; 5] = [
    "poekin",
    "poekin-model",
    "poekin-codegen",
    "poekin-math",
    "poekin-cli",
];

/// Packages reachable from the published crates through normal and build dependencies
/// (dev-dependencies do not constrain a user's compiler).
fn user_dependencies(meta: &Value) -> BTreeSet<String> {
    let packages = meta["packages"].as_array().unwrap();
    let id_of = |name: &str| {
        packages
            .iter()
            .find(|p| p["name"] == name && p["source"].is_null())
            .unwrap_or_else(|| panic!("workspace package {name}"))["id"]
            .as_str()
            .unwrap()
            .to_string()
    };
    let nodes: BTreeMap<String, &Value> = meta["resolve"]["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| (n["id"].as_str().unwrap().to_string(), n))
        .collect();
    let mut seen = BTreeSet::new();
    let mut stack: Vec<String> = PUBLISHED.iter().map(|n| id_of(n)).collect();
    while let Some(id) = stack.pop() {
        if !seen.insert(id.clone()) {
            continue;
        }
        for dep in nodes[&id]["deps"].as_array().unwrap() {
            let user_facing = dep["dep_kinds"]
                .as_array()
                .unwrap()
                .iter()
                .any(|k| k["kind"].as_str() != Some("dev"));
            if user_facing {
                stack.push(dep["pkg"].as_str().unwrap().to_string());
            }
        }
    }
    seen
}

#[test]
fn rust_version_is_the_newest_that_the_locked_dependencies_need() {
    let meta = metadata();
    let reachable = user_dependencies(&meta);
    let mut needed: Option<(Vec<u64>, String)> = None;
    let mut declared = BTreeMap::new();
    for p in meta["packages"].as_array().unwrap() {
        let id = p["id"].as_str().unwrap();
        let Some(rv) = p["rust_version"].as_str() else {
            continue;
        };
        let name = p["name"].as_str().unwrap();
        if PUBLISHED.contains(&name) && p["source"].is_null() {
            declared.insert(name.to_string(), rv.to_string());
        } else if reachable.contains(id) {
            let v = version(rv);
            if needed.as_ref().is_none_or(|(n, _)| v > *n) {
                needed = Some((v, format!("{name} {}", p["version"].as_str().unwrap())));
            }
        }
    }
    let (needed, by) = needed.expect("some dependency declares a rust-version");
    for name in PUBLISHED {
        let d = declared
            .get(name)
            .unwrap_or_else(|| panic!("{name} declares no rust-version"));
        let mut d = version(d);
        d.resize(needed.len().max(d.len()), 0);
        let mut n = needed.clone();
        n.resize(d.len(), 0);
        assert_eq!(
            d, n,
            "{name}: rust-version must equal the newest a locked dependency needs ({by})"
        );
    }
}

#[test]
fn published_crates_carry_what_a_stranger_needs() {
    let meta = metadata();
    for p in meta["packages"].as_array().unwrap() {
        let name = p["name"].as_str().unwrap();
        if !(PUBLISHED.contains(&name) && p["source"].is_null()) {
            continue;
        }
        for field in [
            "description",
            "license",
            "repository",
            "documentation",
            "readme",
        ] {
            assert!(
                p[field].as_str().is_some_and(|s| !s.is_empty()),
                "{name}: Cargo.toml has no `{field}`"
            );
        }
        for field in ["keywords", "categories"] {
            let n = p[field].as_array().map_or(0, |a| a.len());
            assert!(
                (1..=5).contains(&n),
                "{name}: `{field}` needs 1 to 5 entries"
            );
        }
        let dir = Path::new(p["manifest_path"].as_str().unwrap())
            .parent()
            .unwrap();
        for file in [
            p["readme"].as_str().unwrap(),
            "LICENSE-MIT",
            "LICENSE-APACHE",
        ] {
            assert!(
                dir.join(file).is_file(),
                "{name}: {} is missing",
                dir.join(file).display()
            );
        }
        assert_eq!(p["license"], "MIT OR Apache-2.0");
    }
}
