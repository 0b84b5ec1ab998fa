//! Project chores: `cargo xtask tidy` checks the conventions of the source tree (also run as a
//! test by `cargo test --workspace`).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("tidy") => {
            let problems = tidy(&root());
            for p in &problems {
                eprintln!("{p}");
            }
            if problems.is_empty() {
                println!("tidy: ok");
                ExitCode::SUCCESS
            } else {
                ExitCode::FAILURE
            }
        }
        _ => {
            eprintln!("usage: cargo xtask tidy");
            ExitCode::FAILURE
        }
    }
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

fn files(dir: &Path, ext: &str, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if p.is_dir() {
            if name != "target" && !name.starts_with('.') {
                files(&p, ext, out);
            }
        } else if name.ends_with(ext) {
            out.push(p);
        }
    }
}

/// The crates each crate may depend on: syntax <- model <- plan <- {run, codegen} <- cli.
const ALLOWED: &[(&str, &[&str])] = &[
    ("multipole-syntax", &[]),
    ("multipole-model", &["multipole-syntax"]),
    ("multipole-plan", &["multipole-syntax", "multipole-model"]),
    ("multipole-solve", &[]),
    (
        "multipole-run",
        &[
            "multipole-syntax",
            "multipole-model",
            "multipole-plan",
            "multipole-solve",
        ],
    ),
    (
        "multipole-codegen",
        &["multipole-syntax", "multipole-model", "multipole-plan"],
    ),
];

/// Every problem found, one line each.
fn tidy(root: &Path) -> Vec<String> {
    let mut problems = Vec::new();
    let mut rs = Vec::new();
    for dir in ["crates", "tests", "xtask"] {
        files(&root.join(dir), ".rs", &mut rs);
    }
    rs.sort();
    for path in &rs {
        let rel = path
            .strip_prefix(root)
            .unwrap_or(path)
            .display()
            .to_string();
        let text = std::fs::read_to_string(path).unwrap_or_default();
        if !text.starts_with("//!") {
            problems.push(format!(
                "{rel}: does not start with a `//!` comment saying what it owns"
            ));
        }
        for (i, line) in text.lines().enumerate() {
            if line.ends_with(' ') || line.ends_with('\t') {
                problems.push(format!("{rel}:{}: trailing whitespace", i + 1));
            }
            for banned in ["dbg!(", "todo!(", "#[ignore]", "unimplemented!("] {
                // The list itself is allowed here.
                if line.contains(banned) && !rel.starts_with("xtask") {
                    problems.push(format!("{rel}:{}: `{banned}`", i + 1));
                }
            }
        }
    }
    for (krate, allowed) in ALLOWED {
        let manifest = root.join("crates").join(krate).join("Cargo.toml");
        let Ok(text) = std::fs::read_to_string(&manifest) else {
            continue;
        };
        for line in text.lines() {
            let dep = line.split(['.', ' ', '=']).next().unwrap_or("");
            if dep.starts_with("multipole-") && !allowed.contains(&dep) && dep != *krate {
                problems.push(format!(
                    "crates/{krate}/Cargo.toml: depends on {dep}, against the direction syntax <- model <- plan <- {{run, codegen}} <- cli"
                ));
            }
        }
    }
    problems
}

#[cfg(test)]
mod tests {
    #[test]
    fn tree_is_tidy() {
        let problems = super::tidy(&super::root());
        assert!(problems.is_empty(), "{}", problems.join("\n"));
    }
}
