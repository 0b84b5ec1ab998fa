//! `multipole fmu`: a scheme's dynamic process as an FMI 2.0 FMU. The FMU's crate (the
//! standalone solver as a `cdylib`, `multipole_codegen::fmu_crate`) is written and built with
//! cargo, and the archive holds its `modelDescription.xml` and `binaries/linux64/<id>.so`.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use crate::{LibArgs, emit, load_model, runtime_dependency};

/// The versions of every crate the workspace was tested with: the FMU's crate builds with
/// them (cargo keeps only what it needs).
const LOCK: &str = include_str!("../../../Cargo.lock");

pub fn export(
    file: &PathBuf,
    scheme: Option<&str>,
    out: Option<&Path>,
    runtime: Option<&str>,
    build_dir: Option<&Path>,
    lib: &LibArgs,
) -> ExitCode {
    let (sources, model) = match load_model(file, scheme, lib) {
        Ok(x) => x,
        Err(code) => return code,
    };
    let runtime = match runtime_dependency(runtime) {
        Ok(r) => r,
        Err(code) => return code,
    };
    let texts = match crate::source_texts(&sources) {
        Ok(t) => t,
        Err(code) => return code,
    };
    let files = match multipole_codegen::fmu_crate(&texts, &model.name, &runtime) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    };
    let id = multipole_codegen::model_identifier(&model.name);
    let out = out.map_or_else(|| PathBuf::from(format!("{id}.fmu")), Path::to_path_buf);
    let build = build_dir.map_or_else(
        || std::env::temp_dir().join("multipole-fmu"),
        Path::to_path_buf,
    );
    let dir = build.join(&id);
    // Found before the build, which takes a minute the first time.
    if let Err(e) = writable(&out) {
        eprintln!(
            "error: the FMU cannot be written to `{}`: {e}",
            out.display()
        );
        return ExitCode::from(1);
    }
    match build_fmu(&files, &dir, &build.join("target"), &id, &out) {
        Ok(()) => {
            outln!("wrote {}", out.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}

/// Whether the FMU `out` can be written: its folder made, the file opened to append to (an FMU
/// already there left as it is, a new file removed again).
fn writable(out: &Path) -> std::io::Result<()> {
    if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)?;
    }
    let existed = out.exists();
    std::fs::OpenOptions::new()
        .append(true)
        .create(true)
        .open(out)?;
    if !existed {
        let _ = std::fs::remove_file(out);
    }
    Ok(())
}

/// Writes the crate into `dir`, builds it into `target` and packs the FMU into `out`.
fn build_fmu(
    files: &[(String, String)],
    dir: &Path,
    target: &Path,
    id: &str,
    out: &Path,
) -> Result<(), String> {
    let (description, sources): (Vec<_>, Vec<_>) = files
        .iter()
        .cloned()
        .partition(|(p, _)| p == "modelDescription.xml");
    // Two `multipole fmu` of the same model identifier share the crate's folder and its
    // library: the second waits for the first (an advisory lock, released when the file is
    // closed, at the end of this function or of the process).
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create `{}`: {e}", dir.display()))?;
    let lock_path = dir.with_extension("lock");
    let held = std::fs::File::create(&lock_path)
        .and_then(|f| f.lock().map(|()| f))
        .map_err(|e| format!("cannot lock `{}`: {e}", lock_path.display()))?;
    let _ = std::fs::remove_dir_all(dir.join("src"));
    multipole_codegen::write_crate(dir, &sources).map_err(|e| e.to_string())?;
    let lock = dir.join("Cargo.lock");
    if !lock.exists() {
        std::fs::write(&lock, LOCK)
            .map_err(|e| format!("cannot write `{}`: {e}", lock.display()))?;
    }
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string());
    eprintln!(
        "building the FMU's crate in {} (cargo build --release)",
        dir.display()
    );
    let status = std::process::Command::new(&cargo)
        .args(["build", "--release", "--quiet", "--manifest-path"])
        .arg(dir.join("Cargo.toml"))
        .env("CARGO_TARGET_DIR", target)
        .status()
        .map_err(|e| format!("cargo is needed to build an FMU and cannot be started ({e})"))?;
    if !status.success() {
        return Err(format!(
            "the FMU's crate did not build ({}); its sources are in {}",
            status,
            dir.display()
        ));
    }
    let so = target.join("release").join(format!("lib{id}.so"));
    let binary = std::fs::read(&so).map_err(|e| format!("{}: {e}", so.display()))?;
    drop(held);
    let xml = description
        .first()
        .map(|(_, t)| t.clone())
        .ok_or("internal error: no model description")?;
    if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .map_err(|e| format!("cannot create `{}`: {e}", parent.display()))?;
    }
    let io = |e: std::io::Error| format!("cannot write `{}`: {e}", out.display());
    let zipped = |e: zip::result::ZipError| format!("cannot write `{}`: {e}", out.display());
    let file = std::fs::File::create(out).map_err(io)?;
    let mut zip = zip::ZipWriter::new(file);
    let stored = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Stored)
        .unix_permissions(0o644);
    zip.start_file("modelDescription.xml", stored)
        .map_err(zipped)?;
    zip.write_all(xml.as_bytes()).map_err(io)?;
    zip.start_file(
        format!("binaries/linux64/{id}.so"),
        stored.unix_permissions(0o755),
    )
    .map_err(zipped)?;
    zip.write_all(&binary).map_err(io)?;
    zip.finish().map_err(zipped)?;
    Ok(())
}
