//! Shards of a study: `--shard K/N` runs the units of work whose index modulo `N` is `K` (a
//! dynamic sweep's points, a static sweep's lines) and keeps what they computed, bit for bit,
//! in `static.shard.ron` or `dynamic.shard.ron` beside where the CSV would be; `merge` reads
//! the `N` shards and gives their units, in order, to the same writer an unsharded run uses,
//! so the merged CSVs, summaries and figures are the unsharded run's, byte for byte.
//!
//! The shards are checked against each other and against the model merge is given: the same
//! `N`, every `K` once, and the same fingerprint (the program, the process's settings, the
//! given values and the run's options), so a spec changed between the shards and the merge is
//! an error, not a quietly mixed result.

use std::hash::{Hash, Hasher};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::RunError;

/// One shard of `count`: the units whose index modulo `count` is `index`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// `K/N`, with `0 <= K < N`.
    pub fn parse(text: &str) -> Result<Shard, String> {
        let bad = || format!("`--shard {text}` is not `K/N` with 0 <= K < N (for example `0/4`)");
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let (Ok(index), Ok(count)) = (k.trim().parse::<usize>(), n.trim().parse::<usize>()) else {
            return Err(bad());
        };
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// The units of `total` this shard runs, in order.
    pub(crate) fn units(&self, total: usize) -> Vec<usize> {
        (self.index..total).step_by(self.count).collect()
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// A point's failure as a shard keeps it: what `multipole run` reports of it.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct Failure {
    code: String,
    message: String,
    vars: Vec<String>,
    time: Option<f64>,
}

impl Failure {
    pub(crate) fn of(e: &RunError) -> Failure {
        Failure {
            code: e.code().to_string(),
            message: e.to_string(),
            vars: e.vars().into_iter().map(str::to_string).collect(),
            time: e.time(),
        }
    }

    pub(crate) fn into_error(self) -> RunError {
        RunError::Recorded {
            code: self.code,
            message: self.message,
            vars: self.vars,
            time: self.time,
        }
    }
}

/// A static sweep's line: each point's values as computed, or its failure; the loop counts.
#[derive(Debug, Serialize, Deserialize)]
pub(crate) struct StaticUnit {
    pub(crate) points: Vec<Result<Vec<f64>, Failure>>,
    pub(crate) counts: crate::Counts,
}

/// A dynamic sweep's point: its rows as computed, its steps and evaluations or its failure,
/// the loop counts.
#[derive(Debug, Serialize, Deserialize)]
pub(crate) struct DynamicUnit {
    pub(crate) rows: Vec<Vec<f64>>,
    pub(crate) outcome: Result<crate::Integrated, Failure>,
    pub(crate) counts: crate::Counts,
}

/// What the format of a shard file is; a file of another is refused.
const FORMAT: u32 = 2;

/// A shard's file: which shard, of what, and its units by index.
#[derive(Debug, Serialize, Deserialize)]
pub(crate) struct ShardFile<U> {
    format: u32,
    shard: Shard,
    fingerprint: u64,
    /// How many units the whole run has.
    units: usize,
    /// A process with nothing to split (a transient without sweeps) runs whole in shard 0:
    /// the files it wrote, by name, which merge copies.
    pub(crate) whole: Vec<String>,
    pub(crate) done: Vec<(usize, U)>,
    /// The folder the file was read from.
    #[serde(skip)]
    dir: PathBuf,
}

/// The shard file of the process whose CSV is `csv`: `static.csv` keeps `static.shard.ron`.
pub fn shard_path(csv: &Path) -> PathBuf {
    csv.with_extension("shard.ron")
}

/// The fingerprint of a run: what must be the same for shards to be merged (the program, the
/// variables' given values, by their bits, and the process's settings). Taken only by a shard
/// and its merge.
pub(crate) fn fingerprint(
    prog: &crate::program::Program,
    values: &[f64],
    parts: &[&dyn std::fmt::Debug],
) -> u64 {
    let mut h = fnv::FnvHasher::default();
    prog.fingerprint().hash(&mut h);
    for v in values {
        v.to_bits().hash(&mut h);
    }
    for p in parts {
        format!("{p:?}").hash(&mut h);
    }
    h.finish()
}

impl<U: Serialize> ShardFile<U> {
    pub(crate) fn new(shard: Shard, fingerprint: u64, units: usize) -> ShardFile<U> {
        ShardFile {
            format: FORMAT,
            shard,
            fingerprint,
            units,
            whole: Vec::new(),
            done: Vec::new(),
            dir: PathBuf::new(),
        }
    }

    /// Writes the file: RON, whose numbers read back bit for bit.
    pub(crate) fn write(&self, path: &Path) -> Result<(), RunError> {
        let io = |source| RunError::Io {
            path: path.display().to_string(),
            source,
        };
        let text = ron::to_string(self).map_err(|e| io(std::io::Error::other(e)))?;
        std::fs::write(path, text).map_err(io)
    }
}

/// Runs `shard`'s units of `total` on `jobs` threads (`work`), turns each result into what the
/// shard file keeps (`keep`, on this thread, in unit order) and writes the file to `path`.
#[allow(clippy::too_many_arguments)] // reason: the shard, its run's settings, and the two steps
pub(crate) fn run<T: Send, U: Serialize>(
    shard: Shard,
    fingerprint: u64,
    total: usize,
    jobs: Option<usize>,
    progress: &Option<crate::Progress>,
    path: &Path,
    work: impl Fn(usize) -> T + Sync,
    mut keep: impl FnMut(usize, T) -> U,
) -> Result<(), RunError> {
    let owned = shard.units(total);
    let mut file = ShardFile::new(shard, fingerprint, total);
    crate::in_order(
        owned.len(),
        jobs,
        |i| work(owned[i]),
        |i, result| {
            file.done.push((owned[i], keep(owned[i], result)));
            crate::report(progress, (i + 1) as f64 / owned.len() as f64);
        },
    );
    file.write(path)
}

/// Reads the shard files of one process and checks that they are the `N` shards of one run
/// with `fingerprint` and `units` units: the files in shard order.
pub(crate) fn read_all<U: for<'de> Deserialize<'de>>(
    paths: &[PathBuf],
    fingerprint: u64,
    units: usize,
) -> Result<Vec<ShardFile<U>>, RunError> {
    let mut files: Vec<ShardFile<U>> = Vec::new();
    for path in paths {
        let bad = |why: String| RunError::Setup(format!("`{}` {why}", path.display()));
        let text = std::fs::read_to_string(path).map_err(|source| RunError::Io {
            path: path.display().to_string(),
            source,
        })?;
        let mut file: ShardFile<U> = ron::from_str(&text)
            .map_err(|e| bad(format!("is not a shard of this process ({e})")))?;
        file.dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        if file.format != FORMAT {
            return Err(bad(format!(
                "was written in shard format {} (this multipole reads {FORMAT}): run it again",
                file.format
            )));
        }
        if file.fingerprint != fingerprint || file.units != units {
            return Err(bad(
                "was run from another model or other settings (the spec, a `--set` or an option \
                 changed since): run the shards again"
                    .to_string(),
            ));
        }
        if files.iter().any(|f| f.shard == file.shard) {
            return Err(bad(format!("is shard {} a second time", file.shard)));
        }
        if let Some(first) = files.first()
            && first.shard.count != file.shard.count
        {
            return Err(bad(format!(
                "is shard {} but the first is of {}",
                file.shard, first.shard.count
            )));
        }
        files.push(file);
    }
    let Some(count) = files.first().map(|f| f.shard.count) else {
        return Err(RunError::Setup("no shard to merge".to_string()));
    };
    let missing: Vec<String> = (0..count)
        .filter(|k| !files.iter().any(|f| f.shard.index == *k))
        .map(|k| format!("{k}/{count}"))
        .collect();
    if !missing.is_empty() {
        let (s, verb) = if missing.len() == 1 {
            ("", "is")
        } else {
            ("s", "are")
        };
        return Err(RunError::Setup(format!(
            "shard{s} {} {verb} missing: merge needs all {count}",
            missing.join(", ")
        )));
    }
    files.sort_by_key(|f| f.shard.index);
    for f in &files {
        let expected = f.shard.units(units);
        if f.done.len() != expected.len() || f.done.iter().zip(&expected).any(|(d, e)| d.0 != *e) {
            return Err(RunError::Setup(format!(
                "shard {} holds {} of its {} units: it did not finish; run it again",
                f.shard,
                f.done.len(),
                expected.len()
            )));
        }
    }
    Ok(files)
}

/// Copies the files of a process that ran whole in shard 0 beside `csv`: what merge writes of
/// a transient without sweeps.
pub(crate) fn copy_whole<U>(
    first: &ShardFile<U>,
    csv: &Path,
) -> Result<crate::RunSummary, RunError> {
    let dir = csv.parent().unwrap_or(Path::new("."));
    let mut summary = crate::RunSummary::default();
    for name in &first.whole {
        let (from, to) = (first.dir.join(name), dir.join(name));
        let same = matches!(
            (from.canonicalize(), to.canonicalize()),
            (Ok(a), Ok(b)) if a == b
        );
        if !same {
            std::fs::copy(&from, &to).map_err(|source| RunError::Io {
                path: to.display().to_string(),
                source,
            })?;
        }
        if to == csv {
            let text = std::fs::read_to_string(&to).map_err(|source| RunError::Io {
                path: to.display().to_string(),
                source,
            })?;
            summary.rows = text.lines().count().saturating_sub(1) as u64;
        } else if name == "summary.csv" {
            summary.summary = Some(to);
        } else {
            summary.plots.push(to);
        }
    }
    Ok(summary)
}

/// The units of the shards in index order, each taken out once: unit `u` is in shard
/// `u % N`, at place `u / N`.
pub(crate) fn in_unit_order<U>(files: Vec<ShardFile<U>>) -> impl Iterator<Item = (usize, U)> {
    let mut iters: Vec<_> = files.into_iter().map(|f| f.done.into_iter()).collect();
    let n = iters.len();
    (0..).map_while(move |u| iters[u % n].next())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shard_is_k_of_n() {
        assert_eq!(Shard::parse("2/5"), Ok(Shard { index: 2, count: 5 }));
        for bad in ["5/5", "1/0", "x/2", "3", "-1/2", ""] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
        assert_eq!(Shard::parse("1/3").unwrap().units(8), vec![1, 4, 7]);
    }

    #[test]
    fn numbers_read_back_bit_for_bit() {
        let values = vec![
            0.1,
            -0.0,
            f64::MIN_POSITIVE / 3.0,
            1e300,
            -2.5e-310,
            f64::INFINITY,
            f64::NEG_INFINITY,
            std::f64::consts::PI,
            1.0 / 3.0,
        ];
        let mut f = ShardFile::new(Shard { index: 0, count: 1 }, 7, 1);
        f.done.push((
            0,
            DynamicUnit {
                rows: vec![values.clone()],
                outcome: Ok(crate::Integrated {
                    steps: 3,
                    evaluations: 4,
                    factorisations: 5,
                }),
                counts: vec![(1, 2.5, 3, 4)],
            },
        ));
        let text = ron::to_string(&f).unwrap();
        let back: ShardFile<DynamicUnit> = ron::from_str(&text).unwrap();
        assert_eq!(back.done[0].1.outcome.as_ref().unwrap().factorisations, 5);
        let got = &back.done[0].1.rows[0];
        for (a, b) in values.iter().zip(got) {
            assert_eq!(a.to_bits(), b.to_bits(), "{a:e}");
        }
        // NaN reads back as NaN.
        let nan: Vec<f64> = ron::from_str(&ron::to_string(&vec![f64::NAN]).unwrap()).unwrap();
        assert!(nan[0].is_nan());
    }
}
