//! The study's summary: percentiles of max |e_i| against the bounds of Theorems 1–2, the fraction of
//! runs inside them, the worst runs, and which dispersed parameter drives the errors.

use crate::run::{col, value_columns, RunRow};
use serde::Serialize;

/// The percentiles reported (%): median, 95, 99 and 3 σ (99.73).
pub const PERCENTILES: [f64; 4] = [50.0, 95.0, 99.0, 99.73];

/// Percentiles and maximum of one figure over the runs that flew.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Spread {
    /// [`PERCENTILES`] of the figure, in order (linear interpolation between order statistics).
    pub percentiles: [f64; 4],
    /// The maximum.
    pub max: f64,
    /// The run with the maximum.
    pub max_run: u64,
}

/// One of the worst runs: how much of its bounds it used.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Worst {
    /// Run id.
    pub run: u64,
    /// max(max|e0| / bound0, max‖(e1,e2)‖ / bound12): 1 is at a bound.
    pub bound_usage: f64,
    /// max |e_i| (deg).
    pub max_e_deg: [f64; 3],
    /// max ‖(e1, e2)‖ (deg) and its Theorem 2 bound (deg).
    pub e12_deg: [f64; 2],
}

/// Rank correlation of one drawn parameter with a result.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Influence {
    /// The parameter's column.
    pub parameter: String,
    /// Spearman's ρ with max ‖(e1, e2)‖.
    pub rho_e12: f64,
    /// Spearman's ρ with max |e0|.
    pub rho_e0: f64,
}

/// The summary of a study.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Runs in the table.
    pub runs: usize,
    /// Runs that flew to the end.
    pub flown: usize,
    /// Runs that failed, with their reasons (the first 20).
    pub failed: Vec<(u64, String)>,
    /// Number of failed runs.
    pub failed_count: usize,
    /// Spread of max |e_i| per joint (deg).
    pub max_e_deg: [Spread; 3],
    /// Spread of max ‖(e1, e2)‖ (deg).
    pub e12_deg: Spread,
    /// Spread of max |e0| in the ultimate phase, after the initial error's decay (deg;
    /// [`crate::run::settle_times`]).
    pub settled_e0_deg: Spread,
    /// Spread of max ‖(e1, e2)‖ in the ultimate phase (deg).
    pub settled_e12_deg: Spread,
    /// Spread of the Theorem 1 bound over the runs (deg).
    pub bound_e0_deg: Spread,
    /// Spread of the Theorem 2 bound over the runs (deg).
    pub bound_e12_deg: Spread,
    /// Fraction of flown runs with max |e0| within Theorem 1's bound.
    pub inside_theorem1: f64,
    /// Fraction of flown runs with max ‖(e1, e2)‖ within Theorem 2's bound.
    pub inside_theorem2: f64,
    /// Fraction of flown runs inside both bounds.
    pub inside_both: f64,
    /// Fraction of flown runs whose Theorem 2 conditions (Eq. 39, 40) hold.
    pub theorem2_met: f64,
    /// Runs outside a bound (ids, the first 100).
    pub outside: Vec<u64>,
    /// The ten runs that used most of their bounds, worst first.
    pub worst: Vec<Worst>,
    /// Every drawn parameter's rank correlation, strongest (with max ‖(e1, e2)‖) first.
    pub influence: Vec<Influence>,
    /// Smallest cable tension over all runs (N).
    pub min_tension_n: f64,
    /// Runs with a slack cable at some step.
    pub runs_with_slack: usize,
    /// Largest switch lag (deg) over the runs.
    pub max_switch_lag_deg: f64,
    /// Total wall time of the runs (s; the sum over runs, not the study's elapsed time).
    pub wall_s_sum: f64,
}

/// The p-th percentile (0–100) of sorted values by linear interpolation between order statistics.
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let x = p / 100.0 * (sorted.len() - 1) as f64;
    let (lo, hi) = (x.floor() as usize, x.ceil() as usize);
    sorted[lo] + (sorted[hi] - sorted[lo]) * (x - lo as f64)
}

fn spread(rows: &[&RunRow], f: impl Fn(&RunRow) -> f64) -> Spread {
    let mut v: Vec<(f64, u64)> = rows.iter().map(|r| (f(r), r.run)).collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    let sorted: Vec<f64> = v.iter().map(|x| x.0).collect();
    let (max, max_run) = v.last().copied().unwrap_or((f64::NAN, 0));
    Spread {
        percentiles: PERCENTILES.map(|p| percentile(&sorted, p)),
        max,
        max_run,
    }
}

/// Ranks (1-based, ties averaged), ordered by `total_cmp` so that a NaN (a failed run's missing
/// value) ranks last instead of stopping the summary. Written here rather than taken from statrs:
/// its `OrderStatistics::ranks` orders by `partial_cmp(..).unwrap()` and panics on a NaN.
fn ranks(x: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..x.len()).collect();
    idx.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    let mut r = vec![0.0; x.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && x[idx[j + 1]] == x[idx[i]] {
            j += 1;
        }
        let avg = (i + j) as f64 / 2.0 + 1.0;
        for &k in &idx[i..=j] {
            r[k] = avg;
        }
        i = j + 1;
    }
    r
}

/// Spearman's rank correlation of x and y (0 when either is constant).
pub fn spearman(x: &[f64], y: &[f64]) -> f64 {
    let (rx, ry) = (ranks(x), ranks(y));
    let n = rx.len() as f64;
    let (mx, my) = (rx.iter().sum::<f64>() / n, ry.iter().sum::<f64>() / n);
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in rx.iter().zip(&ry) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx) * (a - mx);
        syy += (b - my) * (b - my);
    }
    if sxx == 0.0 || syy == 0.0 {
        0.0
    } else {
        sxy / (sxx * syy).sqrt()
    }
}

fn usage(r: &RunRow) -> f64 {
    let v = &r.values;
    let u = |m: f64, b: f64| {
        if b > 0.0 {
            m / b
        } else if m > 0.0 {
            f64::INFINITY
        } else {
            0.0
        }
    };
    u(v[col::MEASURED_E0], v[col::BOUND_E0]).max(u(v[col::MEASURED_E12], v[col::BOUND_E12]))
}

/// Summarize the rows of a study (in any order).
pub fn summarize(rows: &[RunRow]) -> Summary {
    let flown: Vec<&RunRow> = rows.iter().filter(|r| r.ok()).collect();
    let n = flown.len().max(1) as f64;
    let frac = |f: &dyn Fn(&RunRow) -> bool| flown.iter().filter(|r| f(r)).count() as f64 / n;
    let in0 = |r: &RunRow| r.values[col::MEASURED_E0] <= r.values[col::BOUND_E0];
    let in12 = |r: &RunRow| r.values[col::MEASURED_E12] <= r.values[col::BOUND_E12];
    let mut by_usage: Vec<&RunRow> = flown.clone();
    by_usage.sort_by(|a, b| usage(b).total_cmp(&usage(a)).then(a.run.cmp(&b.run)));
    let worst = by_usage
        .iter()
        .take(10)
        .map(|r| Worst {
            run: r.run,
            bound_usage: usage(r),
            max_e_deg: [0, 1, 2].map(|j| r.values[col::MAX_E + j]),
            e12_deg: [r.values[col::MEASURED_E12], r.values[col::BOUND_E12]],
        })
        .collect();
    let names = value_columns();
    let e12: Vec<f64> = flown.iter().map(|r| r.values[col::MEASURED_E12]).collect();
    let e0: Vec<f64> = flown.iter().map(|r| r.values[col::MEASURED_E0]).collect();
    let mut influence: Vec<Influence> = (0..col::N_DRAWN)
        .map(|i| {
            let x: Vec<f64> = flown.iter().map(|r| r.values[i]).collect();
            Influence {
                parameter: names[i].0.clone(),
                rho_e12: spearman(&x, &e12),
                rho_e0: spearman(&x, &e0),
            }
        })
        .collect();
    influence.sort_by(|a, b| b.rho_e12.abs().total_cmp(&a.rho_e12.abs()));
    let mut failed: Vec<(u64, String)> = rows
        .iter()
        .filter(|r| !r.ok())
        .map(|r| (r.run, r.error.clone()))
        .collect();
    let failed_count = failed.len();
    failed.truncate(20);
    let mut outside: Vec<u64> = flown
        .iter()
        .filter(|r| !(in0(r) && in12(r)))
        .map(|r| r.run)
        .collect();
    outside.sort_unstable();
    outside.truncate(100);
    Summary {
        runs: rows.len(),
        flown: flown.len(),
        failed,
        failed_count,
        max_e_deg: [0, 1, 2].map(|j| spread(&flown, |r| r.values[col::MAX_E + j])),
        e12_deg: spread(&flown, |r| r.values[col::MEASURED_E12]),
        settled_e0_deg: spread(&flown, |r| r.values[col::SETTLED_E0]),
        settled_e12_deg: spread(&flown, |r| r.values[col::SETTLED_E12]),
        bound_e0_deg: spread(&flown, |r| r.values[col::BOUND_E0]),
        bound_e12_deg: spread(&flown, |r| r.values[col::BOUND_E12]),
        inside_theorem1: frac(&in0),
        inside_theorem2: frac(&in12),
        inside_both: frac(&|r| in0(r) && in12(r)),
        theorem2_met: frac(&|r| r.theorem2_met),
        outside,
        worst,
        influence,
        min_tension_n: flown
            .iter()
            .map(|r| r.values[col::MIN_TENSION])
            .fold(f64::INFINITY, f64::min),
        runs_with_slack: flown.iter().filter(|r| r.slack_steps > 0).count(),
        max_switch_lag_deg: flown
            .iter()
            .map(|r| r.values[col::SWITCH_LAG])
            .fold(0.0, f64::max),
        wall_s_sum: rows
            .iter()
            .map(|r| r.values[col::WALL_S])
            .filter(|w| w.is_finite())
            .sum(),
    }
}

impl Summary {
    /// The summary as text tables for a terminal.
    pub fn text(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "runs: {} ({} flew, {} failed)",
            self.runs, self.flown, self.failed_count
        );
        let _ = writeln!(
            s,
            "\nfigure [deg]           p50       p95       p99    p99.73       max  (run)"
        );
        let line = |s: &mut String, name: &str, x: &Spread| {
            let p = x.percentiles;
            let _ = writeln!(
                s,
                "{name:<18} {:>9.4} {:>9.4} {:>9.4} {:>9.4} {:>9.4}  ({})",
                p[0], p[1], p[2], p[3], x.max, x.max_run
            );
        };
        for j in 0..3 {
            line(&mut s, &format!("max|e{j}|"), &self.max_e_deg[j]);
        }
        line(&mut s, "max‖(e1,e2)‖", &self.e12_deg);
        line(&mut s, "settled max|e0|", &self.settled_e0_deg);
        line(&mut s, "settled max‖e12‖", &self.settled_e12_deg);
        line(&mut s, "Theorem 1 bound", &self.bound_e0_deg);
        line(&mut s, "Theorem 2 bound", &self.bound_e12_deg);
        let _ = writeln!(
            s,
            "\ninside Theorem 1: {:.2} %   inside Theorem 2: {:.2} %   inside both: {:.2} %   Theorem 2 conditions met: {:.2} %",
            100.0 * self.inside_theorem1,
            100.0 * self.inside_theorem2,
            100.0 * self.inside_both,
            100.0 * self.theorem2_met
        );
        if !self.outside.is_empty() {
            let ids: Vec<String> = self.outside.iter().map(u64::to_string).collect();
            let _ = writeln!(s, "runs outside a bound: {}", ids.join(" "));
        }
        let _ = writeln!(s, "\nworst runs (bound usage = measured / bound):");
        let _ = writeln!(
            s,
            "   run   usage   max|e0|   max|e1|   max|e2|  ‖e12‖  bound12"
        );
        for w in &self.worst {
            let _ = writeln!(
                s,
                "{:>6} {:>7.3} {:>9.4} {:>9.4} {:>9.4} {:>6.3} {:>8.3}",
                w.run,
                w.bound_usage,
                w.max_e_deg[0],
                w.max_e_deg[1],
                w.max_e_deg[2],
                w.e12_deg[0],
                w.e12_deg[1]
            );
        }
        let _ = writeln!(
            s,
            "\nmost influential parameters (Spearman ρ with max‖(e1,e2)‖, with max|e0|):"
        );
        for i in self.influence.iter().take(5) {
            let _ = writeln!(
                s,
                "  {:<22} {:>+7.3} {:>+7.3}",
                i.parameter, i.rho_e12, i.rho_e0
            );
        }
        let _ = writeln!(
            s,
            "\nmin tension {:.2} N, runs with a slack cable: {}, largest switch lag {:.3} deg",
            self.min_tension_n, self.runs_with_slack, self.max_switch_lag_deg
        );
        for (run, e) in &self.failed {
            let _ = writeln!(s, "failed run {run}: {e}");
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_interpolate_order_statistics() {
        let v: Vec<f64> = (0..=100).map(f64::from).collect();
        assert_eq!(percentile(&v, 50.0), 50.0);
        assert!((percentile(&v, 99.73) - 99.73).abs() < 1e-12);
        assert_eq!(percentile(&[3.0], 95.0), 3.0);
    }

    #[test]
    fn spearman_sees_monotone_relations() {
        let x: Vec<f64> = (0..50).map(f64::from).collect();
        let y: Vec<f64> = x.iter().map(|v| v.powi(3)).collect();
        let z: Vec<f64> = x.iter().map(|v| -v.exp()).collect();
        assert!((spearman(&x, &y) - 1.0).abs() < 1e-12);
        assert!((spearman(&x, &z) + 1.0).abs() < 1e-12);
        assert_eq!(spearman(&x, &[1.0; 50]), 0.0);
    }
}

/// Schema of [`StudyReport`].
pub const STUDY_SCHEMA: &str = "lsms.montecarlo-study/1";

/// A study's report (`summary.json`, `lsms montecarlo --json`): what was studied and its summary.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StudyReport<'a> {
    /// [`STUDY_SCHEMA`].
    pub schema: &'static str,
    /// The study.
    pub study: &'a crate::table::StudyMeta,
    /// Its summary.
    pub summary: &'a Summary,
}

impl<'a> StudyReport<'a> {
    /// The report of the study `study` summarized by `summary`.
    pub fn new(study: &'a crate::table::StudyMeta, summary: &'a Summary) -> Self {
        StudyReport {
            schema: STUDY_SCHEMA,
            study,
            summary,
        }
    }
}
