//! Monte Carlo dispersion analysis of the LSMS closed loop (issue 13): over the cranes and conditions
//! that can occur — points moved within Assumption 4's ε, pulley radii, cable EA and damping, payload,
//! motor lag and speed error (Assumption 5), sensor noise, initial pose — how large the tracking
//! errors get against the bounds of Theorems 1–2 (Eq. 38, 41), and which run was the worst.
//!
//! - [`dispersion`]: the distributions, from TOML, checked.
//! - [`draw`]: run k's values (a function of the seed and k only) and its dispersed crane.
//! - [`run`]: the [`Study`] (built once, shared by every run and thread) and one run's [`RunRow`].
//! - [`table`]: Parquet and CSV; [`summary`]: percentiles, bounds, worst runs, influence;
//!   [`shard`]: cluster slices and their merge.

pub mod dispersion;
pub mod draw;
pub mod run;
pub mod shard;
pub mod summary;
pub mod table;

pub use dispersion::{DispersionError, Dispersions, Distribution};
pub use run::{Flight, RunRow, Study, StudyError, StudyReference};
pub use shard::{merge, MergeError, Shard};
pub use summary::{summarize, Summary};
pub use table::StudyMeta;

use std::ops::Range;
use std::sync::atomic::{AtomicU64, Ordering};

/// Fly the runs `ids` of `study` on `jobs` threads (rayon) and return their rows in id order;
/// `progress` is called with the number of runs done after each one. The rows do not depend on
/// `jobs`: every run depends on the study and its id only.
pub fn run_many(
    study: &Study,
    ids: Range<u64>,
    jobs: usize,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Vec<RunRow>, String> {
    use rayon::prelude::*;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(|e| format!("the thread pool: {e}"))?;
    let done = AtomicU64::new(0);
    Ok(pool.install(|| {
        ids.into_par_iter()
            .map(|k| {
                let row = study.row(k);
                progress(done.fetch_add(1, Ordering::Relaxed) + 1);
                row
            })
            .collect()
    }))
}
