//! Rerun recordings and PNG figures of LSMS twin runs.
//!
//! [`Session`] opens the sinks that the command line asked for (an `.rrd` file, a spawned viewer, a
//! running viewer); [`Session::recorder`] gives a [`Recorder`] per run, an
//! [`Observer`](lsms_sim::runner::Observer) that logs the run on the `sim_time` timeline.
//! [`figures`] draws PNG figures shaped like the paper's Figs. 5–8, and [`inspect`] reads an `.rrd`
//! back (for tests and tools).

mod blueprint;
pub mod figures;
pub mod geometry_figure;
pub mod inspect;
mod paths;
mod recorder;
mod session;
pub mod study_figures;
mod visuals;

pub use blueprint::blueprint;
pub use paths::{ENTITY_PATHS, SIM_TIME};
pub use recorder::{Recorder, RecorderSummary, SLACK_TENSION_N};
pub use session::{
    failed_path, RecordError, RecordOptions, Session, CONNECT_TIMEOUT, SPAWN_TIMEOUT,
};
