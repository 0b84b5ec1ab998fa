//! The summaries of transients (`summary max p, final Q;`): one statistic per item over each
//! transient's recorded rows, one row per sweep point in `summary.csv`, and the figures of
//! summaries against a sweep (`plot "peak" max p against h;`).
//!
//! The statistics are taken over the rows the CSV holds (so a test, or a reader, gets the same
//! numbers from the CSV): `max` and `min` of the values, `final` the last one, `mean` and
//! `rms` by the trapezoidal rule over time, `time_of_max` and `time_of_min` the first time the
//! extreme is reached. Record densely where a peak is sharp.

use std::path::Path;

use crate::process::{DynamicProcess, Stat, display_of};
use crate::{Model, VarId};
use multipole_solve::Recorder;

use crate::error::RunError;
use crate::{plot, shown};

/// The statistic `stat` of the series `(t, v)`; NaN for an empty one.
pub fn statistic(stat: Stat, t: &[f64], v: &[f64]) -> f64 {
    let n = t.len().min(v.len());
    if n == 0 {
        return f64::NAN;
    }
    let extreme = |better: fn(f64, f64) -> bool| {
        let mut at = 0;
        for i in 1..n {
            if better(v[i], v[at]) {
                at = i;
            }
        }
        at
    };
    let average = |f: &dyn Fn(f64) -> f64| {
        if n == 1 || t[n - 1] == t[0] {
            return f(v[0]);
        }
        let mut area = 0.0;
        for i in 1..n {
            area += 0.5 * (f(v[i]) + f(v[i - 1])) * (t[i] - t[i - 1]);
        }
        area / (t[n - 1] - t[0])
    };
    match stat {
        Stat::Max => v[extreme(|a, b| a > b)],
        Stat::Min => v[extreme(|a, b| a < b)],
        Stat::TimeOfMax => t[extreme(|a, b| a > b)],
        Stat::TimeOfMin => t[extreme(|a, b| a < b)],
        Stat::Final => v[n - 1],
        Stat::Mean => average(&|x| x),
        Stat::Rms => average(&|x| x * x).sqrt(),
    }
}

/// The header of a summary column: `max(pv.p1) [MPa]`.
fn column(model: &Model, process: &DynamicProcess, i: usize) -> String {
    let s = &process.summaries[i];
    let var = model.var(s.var);
    let unit = match s.stat {
        Stat::TimeOfMax | Stat::TimeOfMin => Some("s".to_string()),
        _ => s
            .display
            .as_ref()
            .map(|d| d.unit.clone())
            .or_else(|| var.unit.as_deref().map(str::to_string)),
    };
    let name = format!("{}({})", s.stat.word(), var.name);
    match unit {
        Some(u) => format!("{name} [{u}]"),
        None => name,
    }
}

/// The statistics of one transient's rows (time, then `recs`), as computed (in the declared
/// units; `time_of_*` in s).
pub(crate) fn of_rows(process: &DynamicProcess, recs: &[VarId], rows: &[Vec<f64>]) -> Vec<f64> {
    let t: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    process
        .summaries
        .iter()
        .map(|s| {
            let Some(c) = recs.iter().position(|v| *v == s.var) else {
                return f64::NAN;
            };
            let v: Vec<f64> = rows.iter().map(|r| r[1 + c]).collect();
            statistic(s.stat, &t, &v)
        })
        .collect()
}

/// The headers of the summaries' columns.
pub(crate) fn columns(model: &Model, process: &DynamicProcess) -> Vec<String> {
    (0..process.summaries.len())
        .map(|i| column(model, process, i))
        .collect()
}

/// Summary `i`'s value as `summary.csv` shows it.
pub(crate) fn shown_stat(process: &DynamicProcess, i: usize, value: f64) -> f64 {
    let s = &process.summaries[i];
    let c = s
        .display
        .as_ref()
        .filter(|_| !is_time(s.stat))
        .map(|d| (d.factor, d.offset));
    shown(value, c)
}

/// Whether a statistic is a time (not converted to a display unit).
fn is_time(stat: Stat) -> bool {
    matches!(stat, Stat::TimeOfMax | Stat::TimeOfMin)
}

/// Writes `summary.csv` beside `csv`: the sweep values (as the CSV shows them), the summaries
/// (in their display units), and, for a sweep, whether the point failed; then the figures of
/// summaries. `points` holds each point's sweep values, statistics and failure. Returns the CSV
/// and the figures, when the process has summaries.
pub(crate) fn write(
    model: &Model,
    process: &DynamicProcess,
    csv: &Path,
    points: &[(Vec<f64>, Vec<f64>, bool)],
) -> Result<Option<(std::path::PathBuf, Vec<std::path::PathBuf>)>, RunError> {
    if process.summaries.is_empty() {
        return Ok(None);
    }
    let path = csv.with_file_name("summary.csv");
    let io = |e| RunError::Io {
        path: path.display().to_string(),
        source: e,
    };
    let swept: Vec<VarId> = process.sweeps.iter().map(|s| s.var).collect();
    let mut head: Vec<String> = swept
        .iter()
        .map(|v| crate::sweep_header(model, &process.display, *v))
        .collect();
    head.extend(columns(model, process));
    if !swept.is_empty() {
        head.push("failed".to_string());
    }
    let sweep_conv = crate::conversions(&process.display, &swept);
    let mut rec = Recorder::create(&path, &head).map_err(io)?;
    let mut row = Vec::with_capacity(head.len());
    for (x, stats, failed) in points {
        row.clear();
        row.extend(x.iter().zip(&sweep_conv).map(|(v, c)| shown(*v, *c)));
        for (i, v) in stats.iter().enumerate() {
            row.push(shown_stat(process, i, *v));
        }
        if !swept.is_empty() {
            row.push(if *failed { 1.0 } else { 0.0 });
        }
        rec.row(&row).map_err(io)?;
    }
    rec.finish().map_err(io)?;
    let figs = figures(model, process, csv, points)?;
    Ok(Some((path, figs)))
}

/// The figures of summaries against a sweep: one curve per statistic and per value of the
/// other sweeps.
fn figures(
    model: &Model,
    process: &DynamicProcess,
    csv: &Path,
    points: &[(Vec<f64>, Vec<f64>, bool)],
) -> Result<Vec<std::path::PathBuf>, RunError> {
    let mut figs = Vec::new();
    for p in process.plots.iter().filter(|p| !p.stats.is_empty()) {
        let crate::process::PlotAxis::Var(xv) = p.x else {
            continue;
        };
        let Some(xi) = process.sweeps.iter().position(|s| s.var == xv) else {
            continue;
        };
        let others: Vec<usize> = (0..process.sweeps.len()).filter(|&i| i != xi).collect();
        let conv = |v: VarId| display_of(&p.display, v).map(|d| (d.factor, d.offset));
        let mut curves = Vec::new();
        let mut y_labels = Vec::new();
        for (&y, &stat) in p.ys.iter().zip(&p.stats) {
            // The statistic's column among the summaries, or computed for the plot alone.
            let Some(si) = process
                .summaries
                .iter()
                .position(|s| s.var == y && s.stat == stat)
            else {
                continue;
            };
            let yc = if is_time(stat) { None } else { conv(y) };
            let name = format!("{}({})", stat.word(), model.var(y).name);
            let unit = if is_time(stat) {
                Some("s".to_string())
            } else {
                display_of(&p.display, y)
                    .map(|d| d.unit.clone())
                    .or_else(|| model.var(y).unit.as_deref().map(str::to_string))
            };
            y_labels.push(match unit {
                Some(u) => format!("{name} [{u}]"),
                None => name.clone(),
            });
            let mut keys: Vec<Vec<u64>> = Vec::new();
            for (x, _, _) in points {
                let key: Vec<u64> = others.iter().map(|&i| x[i].to_bits()).collect();
                if !keys.contains(&key) {
                    keys.push(key);
                }
            }
            for key in keys {
                let pts: Vec<(f64, f64)> = points
                    .iter()
                    .filter(|(x, _, _)| {
                        others
                            .iter()
                            .map(|&i| x[i].to_bits())
                            .eq(key.iter().copied())
                    })
                    .map(|(x, stats, _)| (shown(x[xi], conv(xv)), shown(stats[si], yc)))
                    .collect();
                let mut label = name.clone();
                if !others.is_empty() {
                    let parts: Vec<String> = others
                        .iter()
                        .zip(&key)
                        .map(|(&i, bits)| {
                            let v = process.sweeps[i].var;
                            let name = crate::sweep_name(model, v);
                            format!("{name} = {}", f64::from_bits(*bits))
                        })
                        .collect();
                    label = format!("{label} ({})", parts.join(", "));
                }
                curves.push(plot::Curve { label, points: pts });
            }
        }
        figs.push(plot::Figure {
            title: p.title.clone(),
            x_label: crate::sweep_header(model, &p.display, xv),
            y_label: y_labels.join(", "),
            curves,
        });
    }
    crate::write_figures(csv, "summary", &figs)
}

/// Writes `sample.csv` beside `csv` for a process that samples (a random sweep, a `sample`
/// block): one row per quantity (a summary of a sweep of transients, a recorded variable of a
/// static sweep), as the CSV shows it, with the number of points that did not fail, the mean,
/// the standard deviation (of the sample, n - 1), the extremes and the 5, 25, 50, 75 and 95 %
/// quantiles ([`quantile`]). A point that failed (NaN) is left out.
///
/// `points` are each point's values of the grid sweeps (those not sampled, as shown) and its
/// quantities. With grid sweeps (`grid` names them), the statistics are taken over the sample
/// at each of their points, which lead the rows: a sample of tolerances at every load of a
/// ramp, say.
pub(crate) fn write_sample(
    csv: &Path,
    grid: &[String],
    names: &[String],
    points: &[(Vec<f64>, Vec<f64>)],
) -> Result<std::path::PathBuf, RunError> {
    // The grid's points in order of first appearance, each with its sample's points.
    let mut groups: Vec<(&[f64], Vec<&[f64]>)> = Vec::new();
    let mut index: std::collections::HashMap<Vec<u64>, usize> = std::collections::HashMap::new();
    for (at, values) in points {
        let key: Vec<u64> = at.iter().map(|x| x.to_bits()).collect();
        let k = *index.entry(key).or_insert_with(|| {
            groups.push((at, Vec::new()));
            groups.len() - 1
        });
        groups[k].1.push(values);
    }
    let path = csv.with_file_name("sample.csv");
    let io = |e| RunError::Io {
        path: path.display().to_string(),
        source: e,
    };
    let mut head: Vec<String> = grid.to_vec();
    head.extend(
        [
            "quantity", "n", "mean", "sd", "min", "p5", "p25", "p50", "p75", "p95", "max",
        ]
        .map(str::to_string),
    );
    let mut rec = Recorder::create(&path, &head).map_err(io)?;
    for (at, members) in &groups {
        for (i, name) in names.iter().enumerate() {
            let mut v: Vec<f64> = members
                .iter()
                .map(|m| m[i])
                .filter(|x| !x.is_nan())
                .collect();
            v.sort_by(f64::total_cmp);
            let n = v.len();
            let mean = v.iter().sum::<f64>() / n as f64;
            let sd = if n > 1 {
                (v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1) as f64).sqrt()
            } else {
                f64::NAN
            };
            let q = |p: f64| quantile(&v, p);
            let stats = [
                n as f64,
                mean,
                sd,
                q(0.0),
                q(0.05),
                q(0.25),
                q(0.5),
                q(0.75),
                q(0.95),
                q(1.0),
            ];
            rec.labelled_row(at, Some(name), &stats).map_err(io)?;
        }
    }
    rec.finish().map_err(io)?;
    Ok(path)
}

/// The `q`-th quantile (0 to 1) of sorted values, interpolated linearly between order
/// statistics (Hyndman and Fan's type 7, the default of R and NumPy).
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        1 => sorted[0],
        n => {
            let h = (n - 1) as f64 * q.clamp(0.0, 1.0);
            let (i, f) = (h.floor() as usize, h - h.floor());
            if i + 1 < n {
                sorted[i] + f * (sorted[i + 1] - sorted[i])
            } else {
                sorted[n - 1]
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics_follow_their_definitions() {
        let t = [0.0, 1.0, 2.0, 4.0];
        let v = [1.0, 3.0, -1.0, 3.0];
        assert_eq!(statistic(Stat::Max, &t, &v), 3.0);
        assert_eq!(statistic(Stat::TimeOfMax, &t, &v), 1.0, "the first time");
        assert_eq!(statistic(Stat::Min, &t, &v), -1.0);
        assert_eq!(statistic(Stat::TimeOfMin, &t, &v), 2.0);
        assert_eq!(statistic(Stat::Final, &t, &v), 3.0);
        // Trapezoids: (1+3)/2 + (3-1)/2 + (-1+3)/2*2 = 2 + 1 + 2 = 5 over 4 s.
        assert_eq!(statistic(Stat::Mean, &t, &v), 5.0 / 4.0);
        // Of v^2: (1+9)/2 + (9+1)/2 + (1+9)/2*2 = 5 + 5 + 10 = 20 over 4 s.
        assert_eq!(statistic(Stat::Rms, &t, &v), 5.0f64.sqrt());
        assert!(statistic(Stat::Max, &[], &[]).is_nan());
    }
}
