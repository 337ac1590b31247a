//! The workspace's shape (issue 12): no crate depends on one that depends on it, dev-dependencies
//! included, and no library source file grows past what one reads in a sitting.
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::process::Command;

/// The workspace's packages and, per package, its dependencies inside the workspace with their kind
/// (`normal`, `dev`, `build`).
fn workspace_dependencies() -> BTreeMap<String, Vec<(String, String)>> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--offline",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).expect("metadata is JSON");
    let packages = meta["packages"].as_array().expect("packages");
    let names: BTreeSet<String> = packages
        .iter()
        .map(|p| p["name"].as_str().unwrap_or_default().to_string())
        .collect();
    packages
        .iter()
        .map(|p| {
            let deps = p["dependencies"]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(|d| {
                    let name = d["name"].as_str()?.to_string();
                    let kind = d["kind"].as_str().unwrap_or("normal").to_string();
                    names.contains(&name).then_some((name, kind))
                })
                .collect();
            (p["name"].as_str().unwrap_or_default().to_string(), deps)
        })
        .collect()
}

#[test]
fn no_crate_depends_on_a_crate_that_depends_on_it() {
    let deps = workspace_dependencies();
    assert!(deps.len() >= 10, "{} packages", deps.len());
    let normal = |p: &str| -> Vec<String> {
        deps.get(p)
            .into_iter()
            .flatten()
            .filter(|(_, kind)| kind != "dev")
            .map(|(n, _)| n.clone())
            .collect()
    };
    let reaches = |from: &str, to: &str| {
        let mut seen = BTreeSet::new();
        let mut stack = vec![from.to_string()];
        while let Some(p) = stack.pop() {
            for n in normal(&p) {
                if n == to {
                    return true;
                }
                if seen.insert(n.clone()) {
                    stack.push(n);
                }
            }
        }
        false
    };
    for (package, list) in &deps {
        for (dep, kind) in list {
            assert!(
                !reaches(dep, package),
                "{package} has {dep} as a {kind} dependency, and {dep} depends on {package}"
            );
        }
    }
}

#[test]
fn no_library_source_file_is_over_800_lines() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = 0;
    let mut stack = vec![root.join("crates"), root.join("fuzz")];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).expect("a folder").flatten() {
            let path = entry.path();
            let in_src = path.components().any(|c| c.as_os_str() == "src");
            if path.is_dir() {
                if !path.ends_with("target") {
                    stack.push(path);
                }
            } else if in_src && path.extension().is_some_and(|e| e == "rs") {
                let lines = std::fs::read_to_string(&path)
                    .expect("a source file")
                    .lines()
                    .count();
                assert!(lines <= 800, "{} has {lines} lines", path.display());
                files += 1;
            }
        }
    }
    assert!(files > 50, "{files} source files found");
}
