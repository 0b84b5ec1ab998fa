//! Project chores: `cargo xtask tidy` checks the conventions of the source tree (also run as a
//! test by `cargo test --workspace`); `cargo xtask gen SCHEME.spec` writes, builds and can run a
//! generated solver crate; `cargo xtask codegen [--check]` writes (or checks) the generated
//! crate kept in the repository.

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
        Some("gen") => generate(&args[1..]),
        Some("codegen") => codegen(args.iter().any(|a| a == "--check")),
        _ => {
            eprintln!(
                "usage: cargo xtask tidy\n       cargo xtask gen SCHEME.spec [--scheme NAME] [--out DIR] [--run]\n       cargo xtask codegen [--check]"
            );
            ExitCode::FAILURE
        }
    }
}

/// The generated crate kept in the repository (so that a change of the generator shows in
/// review), and the scheme it is made from.
const KEPT: (&str, &str) = (
    "examples/volume-discharge-solver",
    "specs/schemes/volume_discharge.spec",
);

/// The library's `.spec` files, by their path under the root, and their text.
fn library(root: &Path) -> Vec<(String, String)> {
    let mut lib = Vec::new();
    files(&root.join("specs/lib"), ".spec", &mut lib);
    lib.sort();
    lib.iter()
        .map(|p| {
            let r = p.strip_prefix(root).unwrap_or(p).display().to_string();
            (r, std::fs::read_to_string(p).unwrap_or_default())
        })
        .collect()
}

/// The files of a solver crate for the schemes of `spec` (a path under the root), with the
/// library under `specs/lib`.
fn crate_files(
    root: &Path,
    spec: &Path,
    only: Option<&str>,
    crates_dir: &str,
) -> Result<Vec<(String, String)>, String> {
    let rel = spec
        .canonicalize()
        .ok()
        .and_then(|p| p.strip_prefix(root).ok().map(Path::to_path_buf))
        .unwrap_or_else(|| spec.to_path_buf());
    let text = std::fs::read_to_string(spec).map_err(|e| format!("{}: {e}", spec.display()))?;
    let mut specs = vec![(rel.display().to_string(), text.clone())];
    // The files it loads (`use "other.spec";`, relative to the loading file), each once.
    let mut next = 0;
    while next < specs.len() {
        let (path, loading) = specs[next].clone();
        next += 1;
        let dir = root
            .join(&path)
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        for name in multipole_codegen::loaded(&loading) {
            let file = dir.join(&name);
            let other = file
                .canonicalize()
                .ok()
                .and_then(|p| p.strip_prefix(root).ok().map(Path::to_path_buf))
                .ok_or_else(|| format!("{path}: cannot load `{name}`"))?
                .display()
                .to_string();
            if !specs.iter().any(|(p, _)| *p == other) {
                let t = std::fs::read_to_string(&file).map_err(|e| format!("{other}: {e}"))?;
                specs.push((other, t));
            }
        }
    }
    let own: Vec<String> = specs.iter().map(|(_, t)| t.clone()).collect();
    for t in own {
        for f in multipole_codegen::imported(&t, &library(root)) {
            if !specs.iter().any(|(p, _)| *p == f.0) {
                specs.push(f);
            }
        }
    }
    let paths: Vec<String> = specs.iter().map(|(p, _)| p.clone()).collect();
    let schemes: Vec<(String, Vec<String>)> = match only {
        Some(s) => vec![s.to_string()],
        None => text
            .lines()
            .filter_map(|l| l.trim().strip_prefix("scheme "))
            .map(|l| l.split([' ', '{']).next().unwrap_or("").to_string())
            .collect(),
    }
    .into_iter()
    .map(|s| (s, paths.clone()))
    .collect();
    let stem = spec
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("scheme")
        .replace('_', "-");
    multipole_codegen::solver_crate(&multipole_codegen::CrateInput {
        name: format!("{stem}-solver"),
        runtime: multipole_codegen::runtime_path(&format!("{crates_dir}/multipole-runtime")),
        files: specs,
        schemes,
    })
}

fn generate(args: &[String]) -> ExitCode {
    let root = root();
    let Some(spec) = args
        .iter()
        .find(|a| !a.starts_with("--") && a.ends_with(".spec"))
    else {
        eprintln!("usage: cargo xtask gen SCHEME.spec [--scheme NAME] [--out DIR] [--run]");
        return ExitCode::FAILURE;
    };
    let value = |flag: &str| {
        args.iter()
            .position(|a| a == flag)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let spec = PathBuf::from(spec);
    let stem = spec
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("scheme")
        .to_string();
    let out = value("--out")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target/gen").join(&stem));
    let crates = root.join("crates").display().to_string();
    let files = match crate_files(&root, &spec, value("--scheme").as_deref(), &crates) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    if let Err(e) = multipole_codegen::write_crate(&out, &files) {
        eprintln!("error: {}: {e}", out.display());
        return ExitCode::FAILURE;
    }
    // The workspace's versions of every dependency.
    let _ = std::fs::copy(root.join("Cargo.lock"), out.join("Cargo.lock"));
    println!("wrote {}", out.display());
    let manifest = out.join("Cargo.toml");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string());
    let status = std::process::Command::new(&cargo)
        .args(["build", "--release", "--manifest-path"])
        .arg(&manifest)
        .env("CARGO_TARGET_DIR", root.join("target/gen-build"))
        .status();
    if !status.is_ok_and(|s| s.success()) {
        eprintln!("error: the generated crate did not build");
        return ExitCode::FAILURE;
    }
    if args.iter().any(|a| a == "--run") {
        let name = format!("{}-solver", stem.replace('_', "-"));
        let exe = root.join("target/gen-build/release").join(name);
        let status = std::process::Command::new(exe)
            .arg(out.join("out"))
            .status();
        if !status.is_ok_and(|s| s.success()) {
            return ExitCode::FAILURE;
        }
    }
    ExitCode::SUCCESS
}

/// Every generated file kept in the repository, by its path under the root, and its text.
fn kept_files(root: &Path) -> Result<Vec<(PathBuf, String)>, String> {
    let (dir, spec) = KEPT;
    let mut out: Vec<(PathBuf, String)> =
        crate_files(root, &root.join(spec), None, "../../crates")?
            .into_iter()
            .map(|(p, t)| (Path::new(dir).join(p), t))
            .collect();
    // The plans the benchmarks run as generated code: the oscillator (generated, interpreted
    // and hand-written compared), the long line (the line library's benchmark) and the
    // transmission's transient.
    for (spec, scheme, module) in [
        ("tests/cases/run/oscillator.spec", "Released", "oscillator"),
        ("specs/schemes/long_line.spec", "LongLine", "long_line"),
        (
            "specs/schemes/transmission_dynamic.spec",
            "TransmissionDynamic",
            "transmission_dynamic",
        ),
    ] {
        out.push((
            PathBuf::from(format!("tests/benches/generated/{module}.rs")),
            plan_module(root, spec, scheme)?,
        ));
    }
    Ok(out)
}

/// The generated module of the dynamic plan of `scheme` in `spec` (a path under the root),
/// loaded with the library files it imports.
fn plan_module(root: &Path, spec: &str, scheme: &str) -> Result<String, String> {
    let text = std::fs::read_to_string(root.join(spec)).map_err(|e| format!("{spec}: {e}"))?;
    let mut own = vec![(spec.to_string(), text.clone())];
    own.extend(multipole_codegen::imported(&text, &library(root)));
    let (model, _, dynamic) = multipole_codegen::load(&own, scheme)?;
    let plan = dynamic.ok_or_else(|| format!("{spec}: `{scheme}` has no dynamic process"))?;
    let prog = multipole_run::program::compile(&model, &plan);
    Ok(multipole_codegen::plan_file(
        &prog,
        &format!("The dynamic plan of `{spec}`."),
    ))
}

fn codegen(check: bool) -> ExitCode {
    let root = root();
    let files = match kept_files(&root) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let formatted: Result<Vec<(PathBuf, String)>, _> = files
        .into_iter()
        .map(|(p, t)| {
            let t = if p.extension().is_some_and(|e| e == "rs") {
                multipole_codegen::rustfmt(&t)?
            } else {
                t
            };
            Ok::<_, multipole_codegen::FormatError>((p, t))
        })
        .collect();
    // The checked-in files are formatted: without rustfmt they cannot be compared.
    let formatted = match formatted {
        Ok(f) => f,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    if check {
        let stale: Vec<String> = formatted
            .iter()
            .filter(|(p, t)| {
                std::fs::read_to_string(root.join(p)).ok().as_deref() != Some(t.as_str())
            })
            .map(|(p, _)| p.display().to_string())
            .collect();
        if stale.is_empty() {
            println!("codegen: {} generated files up to date", formatted.len());
            return ExitCode::SUCCESS;
        }
        eprintln!(
            "codegen: stale: {} (run `cargo xtask codegen`)",
            stale.join(", ")
        );
        return ExitCode::FAILURE;
    }
    for (p, t) in &formatted {
        let full = root.join(p);
        if let Some(parent) = full.parent()
            && let Err(e) = std::fs::create_dir_all(parent)
        {
            eprintln!("error: {}: {e}", parent.display());
            return ExitCode::FAILURE;
        }
        if let Err(e) = std::fs::write(&full, t) {
            eprintln!("error: {}: {e}", full.display());
            return ExitCode::FAILURE;
        }
    }
    println!("codegen: wrote {} files", formatted.len());
    ExitCode::SUCCESS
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

/// The crates each crate may depend on: syntax <- model <- plan <- run <- codegen <- cli (solve is a leaf under run; jit, beside codegen, is a back end over run that only the cli and the tests use).
const ALLOWED: &[(&str, &[&str])] = &[
    ("multipole-solve", &[]),
    ("multipole-runtime", &["multipole-solve"]),
    ("multipole-syntax", &["multipole-runtime"]),
    (
        "multipole-model",
        &["multipole-syntax", "multipole-solve", "multipole-runtime"],
    ),
    ("multipole-plan", &["multipole-syntax", "multipole-model"]),
    (
        "multipole-run",
        &[
            "multipole-syntax",
            "multipole-model",
            "multipole-plan",
            "multipole-solve",
            "multipole-runtime",
        ],
    ),
    (
        "multipole-codegen",
        &[
            "multipole-syntax",
            "multipole-model",
            "multipole-plan",
            "multipole-run",
            "multipole-runtime",
        ],
    ),
    (
        "multipole-jit",
        &[
            "multipole-syntax",
            "multipole-model",
            "multipole-run",
            "multipole-runtime",
        ],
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
                    "crates/{krate}/Cargo.toml: depends on {dep}, against the direction solve <- runtime <- syntax <- model <- plan <- run <- codegen <- cli"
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

    /// `cargo xtask codegen --check`: the generated files kept in the repository are fresh.
    #[test]
    fn kept_generated_files_are_fresh() {
        assert_eq!(super::codegen(true), std::process::ExitCode::SUCCESS);
    }
}
