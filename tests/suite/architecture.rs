//! The crate-graph invariants of ARCHITECTURE.md, read from `cargo tree` (the features a user
//! of each crate gets: `cargo tree -p X` resolves X alone, as a user's build would, not the
//! workspace's union) and `cargo metadata`. Each test is one invariant; its message names the
//! path that broke it.

use std::collections::BTreeSet;

/// Runs cargo with `args` in the repository root, offline first, then once more with the
/// registry (a fresh machine may lack the other platforms' packages; see metadata.rs).
fn cargo(args: &[&str]) -> String {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let run = |extra: &[&str]| {
        std::process::Command::new(&cargo)
            .args(args)
            .args(["--locked"])
            .args(extra)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .expect("run cargo")
    };
    let mut out = run(&["--offline"]);
    if !out.status.success() {
        out = run(&[]);
    }
    assert!(
        out.status.success(),
        "cargo {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("UTF-8")
}

/// One line of `cargo tree`: a package at its depth below the root (0).
struct Node {
    depth: usize,
    name: String,
    version: String,
}

/// `cargo tree -p package` over normal and build edges (what a user compiles), with
/// `features` (`None`: the defaults), in its printed order.
fn tree(package: &str, features: Option<&str>) -> Vec<Node> {
    let mut args = vec![
        "tree",
        "-p",
        package,
        "-e",
        "normal,build",
        "--prefix",
        "depth",
        "--format",
        "{p}",
    ];
    if let Some(f) = features {
        args.extend(["--features", f]);
    }
    cargo(&args)
        .lines()
        .filter_map(|line| {
            let digits = line.chars().take_while(char::is_ascii_digit).count();
            let depth = line[..digits].parse().ok()?;
            let mut w = line[digits..].split_whitespace();
            let name = w.next()?.to_string();
            let version = w.next()?.trim_start_matches('v').to_string();
            Some(Node {
                depth,
                name,
                version,
            })
        })
        .collect()
}

/// The packages (`name`, `version`) that `package` reaches, itself included.
fn reachable(package: &str, features: Option<&str>) -> BTreeSet<(String, String)> {
    tree(package, features)
        .into_iter()
        .map(|n| (n.name, n.version))
        .collect()
}

/// The packages `package` depends on directly (default features).
fn direct(package: &str) -> BTreeSet<String> {
    tree(package, None)
        .into_iter()
        .filter(|n| n.depth == 1)
        .map(|n| n.name)
        .collect()
}

fn names(set: &BTreeSet<(String, String)>) -> BTreeSet<&str> {
    set.iter().map(|(n, _)| n.as_str()).collect()
}

/// The packages through which `package` reaches `dependency`: the parent of every
/// `dependency` line of its tree.
fn dependents_of(package: &str, features: Option<&str>, dependency: &str) -> BTreeSet<String> {
    let mut path: Vec<String> = Vec::new();
    let mut out = BTreeSet::new();
    for n in tree(package, features) {
        path.truncate(n.depth);
        if n.name == dependency && n.depth > 0 {
            out.insert(path[n.depth - 1].clone());
        }
        path.push(n.name);
    }
    out
}

/// `syn` may be there only as the derives' (serde's and thiserror's) parser, whatever major
/// version those pick: no generator, no parser of our own.
fn syn_only_for_derives(package: &str, features: Option<&str>) {
    let through = dependents_of(package, features, "syn");
    let allowed: BTreeSet<String> = ["serde_derive", "thiserror-impl"].map(String::from).into();
    assert!(
        through.is_subset(&allowed),
        "{package} ({features:?}) reaches syn through {through:?}, not only serde's and thiserror's derives"
    );
}

#[test]
fn model_knows_no_code_generation_and_no_runtime() {
    let d = direct("poekin-model");
    for banned in ["syn", "quote", "proc-macro2", "prettyplease"] {
        assert!(
            !d.contains(banned),
            "poekin-model depends on {banned}: {d:?}"
        );
    }
    let all = reachable("poekin-model", None);
    let n = names(&all);
    for banned in ["poekin", "poekin-codegen", "poekin-math", "prettyplease"] {
        assert!(!n.contains(banned), "poekin-model reaches {banned}");
    }
    syn_only_for_derives("poekin-model", None);
}

#[test]
fn library_knows_no_generator_and_no_cli() {
    // With every feature on, the optional solvers and parsers bring their own dependencies
    // (clarabel's serde_json and derive_builder's syn 1); the library itself still names no
    // generator, argument parser, JSON or plotting crate, and reaches none of the first.
    let d = direct("poekin");
    for banned in [
        "poekin-codegen",
        "syn",
        "quote",
        "proc-macro2",
        "prettyplease",
        "clap",
        "plotters",
        "png",
        "serde_json",
    ] {
        assert!(!d.contains(banned), "poekin depends on {banned}: {d:?}");
    }
    for features in [None, Some("full")] {
        let n = reachable("poekin", features);
        let n = names(&n);
        for banned in ["poekin-codegen", "prettyplease", "clap", "plotters", "png"] {
            assert!(
                !n.contains(banned),
                "poekin ({features:?}) reaches {banned}"
            );
        }
    }
    // The default build: syn only as serde's and thiserror's derive parser, no JSON.
    syn_only_for_derives("poekin", None);
    assert!(!names(&reachable("poekin", None)).contains("serde_json"));
}

#[test]
fn the_python_package_sits_on_the_library() {
    let d = direct("poekin-python");
    assert!(
        d.contains("poekin"),
        "poekin-python does not use the library: {d:?}"
    );
    let n = reachable("poekin-python", None);
    let n = names(&n);
    for banned in [
        "poekin-cli",
        "poekin-codegen",
        "clap",
        "plotters",
        "png",
        "prettyplease",
    ] {
        assert!(!n.contains(banned), "poekin-python reaches {banned}");
    }
}

#[test]
fn default_features_are_the_lean_core() {
    let all = reachable("poekin", None);
    let n = names(&all);
    for banned in [
        "clarabel",
        "urdf-rs",
        "xml-rs",
        "jsonc-parser",
        "cobyla",
        "csv",
    ] {
        assert!(
            !n.contains(banned),
            "poekin's default features reach {banned}"
        );
    }
    assert!(
        all.len() <= 50,
        "poekin's default features reach {} packages (at most 50): {n:?}",
        all.len()
    );
    // And the features do turn them on (a feature that enables nothing would pass the above).
    let full = names(&reachable("poekin", Some("full")))
        .into_iter()
        .map(String::from)
        .collect::<BTreeSet<_>>();
    for needed in [
        "clarabel",
        "urdf-rs",
        "xml-rs",
        "jsonc-parser",
        "cobyla",
        "csv",
    ] {
        assert!(
            full.contains(needed),
            "poekin's `full` feature does not reach {needed}"
        );
    }
}

#[test]
fn codegen_knows_no_runtime() {
    let n = reachable("poekin-codegen", None);
    let n = names(&n);
    for banned in ["poekin", "poekin-math", "clap"] {
        assert!(!n.contains(banned), "poekin-codegen reaches {banned}");
    }
}

#[test]
fn only_the_cli_parses_arguments_and_draws() {
    for package in ["poekin-model", "poekin-math", "poekin-codegen", "poekin"] {
        let d = direct(package);
        for banned in ["clap", "plotters", "plotters-backend", "png"] {
            assert!(!d.contains(banned), "{package} depends on {banned}");
        }
    }
    let cli = direct("poekin-cli");
    assert!(cli.contains("clap") && cli.contains("plotters"), "{cli:?}");
}

/// The `.rs` files under `dir` (relative to the repository root), recursively, with their
/// text.
fn sources(dir: &str) -> Vec<(std::path::PathBuf, String)> {
    let mut out = Vec::new();
    let mut stack = vec![std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(dir)];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).expect("read source directory") {
            let p = e.expect("directory entry").path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                let text = std::fs::read_to_string(&p).expect("read source");
                out.push((p, text));
            }
        }
    }
    assert!(!out.is_empty(), "no sources under {dir}");
    out
}

#[test]
fn the_runtime_evaluates_through_the_kinematics_core() {
    let core = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src/kinematics");
    for (path, text) in sources("src") {
        if path.starts_with(&core) {
            continue;
        }
        for needle in ["poekin_model::eval", "eval::poe", "eval::dh"] {
            assert!(
                !text.contains(needle),
                "{} names {needle}: the library evaluates kinematics through src/kinematics",
                path.display()
            );
        }
    }
    for (path, text) in sources("cli/src") {
        assert!(
            !text.contains("by_robot("),
            "{} picks compiled-in code itself: use Robot::generated / Engine::Generated",
            path.display()
        );
    }
}
