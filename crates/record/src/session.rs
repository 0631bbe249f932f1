//! Where recordings go: the options, the sinks of a [`Session`] (an `.rrd` file, a spawned viewer,
//! a running viewer), and [`RecordError`].

use crate::Recorder;
use lsms_twin::CraneModel;
use rerun::sink::{FileSink, GrpcSink, LogSink, SinkFlushError};
use rerun::{RecordingStreamBuilder, TextLog};
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

/// An error while opening, writing or reading a recording.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordError(pub String);

impl fmt::Display for RecordError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for RecordError {}

macro_rules! record_error_from {
    ($($t:ty),*) => {$(
        impl From<$t> for RecordError {
            fn from(e: $t) -> Self {
                RecordError(e.to_string())
            }
        }
    )*};
}
record_error_from!(
    rerun::RecordingStreamError,
    rerun::SerializationError,
    rerun::sink::FileSinkError,
    std::io::Error
);

/// Where a run is recorded: any of an `.rrd` file, a spawned viewer, a running viewer.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordOptions {
    /// Write the recording to this `.rrd` file.
    pub rrd: Option<PathBuf>,
    /// Start a Rerun viewer (if one is installed) and stream to it.
    pub spawn: bool,
    /// Stream to a running viewer at this address (`host:port` or a `rerun+http://…/proxy` URL).
    pub connect: Option<String>,
    /// Rate of the 3D scene (Hz, at most 60); scalars are logged at every control tick.
    pub scene_hz: f64,
}

impl Default for RecordOptions {
    fn default() -> Self {
        RecordOptions {
            rrd: None,
            spawn: false,
            connect: None,
            scene_hz: 30.0,
        }
    }
}

impl RecordOptions {
    /// Whether any sink is asked for.
    pub fn is_on(&self) -> bool {
        self.rrd.is_some() || self.spawn || self.connect.is_some()
    }
}

/// A file sink shared by the recordings of one session (one `.rrd` holds several recordings).
struct SharedFile(Arc<FileSink>);

impl LogSink for SharedFile {
    fn send(&self, msg: rerun::log::LogMsg) {
        self.0.send(msg);
    }
    fn flush_blocking(&self, timeout: Duration) -> Result<(), SinkFlushError> {
        LogSink::flush_blocking(&*self.0, timeout)
    }
    fn defers_finalization_to_shutdown(&self) -> bool {
        true
    }
}

/// The open sinks of one command: every run of it becomes one recording in them.
///
/// The `.rrd` is written to a temporary file beside its target and renamed onto the target by
/// [`Session::close`], so a command that fails leaves an existing file untouched; what it had
/// recorded (a refused trajectory, a run that stopped) is kept in `<stem>.failed.rrd` instead.
pub struct Session {
    file: Option<Arc<FileSink>>,
    path: Option<PathBuf>,
    tmp: Option<PathBuf>,
    grpc: Option<String>,
    scene_hz: f64,
}

/// Whether an executable called `exe` is in a directory of `PATH`.
fn on_path(exe: &str) -> bool {
    std::env::var_os("PATH").is_some_and(|p| {
        std::env::split_paths(&p).any(|d| {
            let f = d.join(exe);
            f.is_file()
        })
    })
}

/// The proxy URL of a `--connect` address (`host:port` or already a URL).
fn proxy_url(addr: &str) -> String {
    if addr.contains("://") {
        addr.to_string()
    } else {
        format!("rerun+http://{addr}/proxy")
    }
}

/// Parse a proxy URL, naming `--connect` in the error.
fn parse_proxy(url: &str) -> Result<rerun::external::re_uri::ProxyUri, RecordError> {
    url.parse()
        .map_err(|e| RecordError(format!("--connect {url}: {e}")))
}

/// Check that the 3D scene rate is in (0, 60] Hz.
fn check_scene_hz(scene_hz: f64) -> Result<(), RecordError> {
    if scene_hz.is_finite() && scene_hz > 0.0 && scene_hz <= 60.0 {
        Ok(())
    } else {
        Err(RecordError(format!(
            "scene rate {scene_hz} Hz must be in (0, 60]"
        )))
    }
}

/// Create the `.rrd` file at `p` (and its directory).
/// The temporary file beside `p` that a session records into until it is closed.
fn temp_beside(p: &Path) -> PathBuf {
    let name = p
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "recording.rrd".into());
    p.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Where the recording of a failed command goes: `<stem>.failed.rrd` beside the target.
pub fn failed_path(p: &Path) -> PathBuf {
    let stem = p
        .file_stem()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "recording".into());
    p.with_file_name(format!("{stem}.failed.rrd"))
}

/// Open the temporary file of target `p`; returns the sink and the temporary path.
fn open_file(p: &Path) -> Result<(Arc<FileSink>, PathBuf), RecordError> {
    if let Some(dir) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| RecordError(format!("{}: {e}", dir.display())))?;
    }
    if p.is_dir() {
        return Err(RecordError(format!("{}: is a directory", p.display())));
    }
    let tmp = temp_beside(p);
    let sink =
        FileSink::new(tmp.clone()).map_err(|e| RecordError(format!("{}: {e}", p.display())))?;
    Ok((Arc::new(sink), tmp))
}

/// Spawn a viewer and give its proxy URL; `None` (and a line on stderr) when none is installed.
fn spawn_viewer() -> Result<Option<String>, RecordError> {
    if !on_path("rerun") {
        eprintln!(
            "--spawn: no Rerun viewer (`rerun`) on PATH; install one with `cargo install rerun-cli --locked` or `pip install rerun-sdk`; not spawning"
        );
        return Ok(None);
    }
    let spawned = rerun::spawn(&rerun::SpawnOptions::default())
        .map_err(|e| RecordError(format!("--spawn: {e}")))?;
    Ok(Some(format!(
        "rerun+http://127.0.0.1:{}/proxy",
        spawned.port
    )))
}

impl Session {
    /// Open the sinks of `opts`; `None` when nothing is to be recorded. A `--spawn` without an
    /// installed viewer prints one line on stderr and records to the other sinks only.
    pub fn open(opts: &RecordOptions) -> Result<Option<Session>, RecordError> {
        if !opts.is_on() {
            return Ok(None);
        }
        check_scene_hz(opts.scene_hz)?;
        let mut grpc = opts.connect.as_deref().map(proxy_url);
        if let Some(url) = &grpc {
            parse_proxy(url)?;
        }
        let (file, tmp) = match opts.rrd.as_deref().map(open_file).transpose()? {
            Some((f, t)) => (Some(f), Some(t)),
            None => (None, None),
        };
        if opts.spawn {
            let spawned = spawn_viewer()?;
            if grpc.is_none() {
                grpc = spawned;
            }
        }
        if file.is_none() && grpc.is_none() {
            return Ok(None);
        }
        Ok(Some(Session {
            file,
            path: opts.rrd.clone(),
            tmp,
            grpc,
            scene_hz: opts.scene_hz,
        }))
    }

    /// The `.rrd` path of this session, if it writes one.
    pub fn rrd_path(&self) -> Option<&Path> {
        self.path.as_deref()
    }

    /// A recorder for one run called `name` of `model` (the plant's URDF model), as a new recording.
    pub fn recorder(&self, name: &str, model: &CraneModel) -> Result<Recorder, RecordError> {
        let mut sinks: Vec<Box<dyn LogSink>> = Vec::new();
        if let Some(f) = &self.file {
            sinks.push(Box::new(SharedFile(f.clone())));
        }
        if let Some(url) = &self.grpc {
            sinks.push(Box::new(GrpcSink::new(parse_proxy(url)?)));
        }
        let rec = RecordingStreamBuilder::new("lsms")
            .recording_name(name)
            .enabled(true)
            .set_sinks(sinks)?;
        Recorder::new(rec, model, self.scene_hz)
    }

    /// Log a refused trajectory (or any error before a run starts) as its own short recording.
    pub fn refused(&self, name: &str, model: &CraneModel, why: &str) -> Result<(), RecordError> {
        let mut r = self.recorder(name, model)?;
        r.event(
            0.0,
            TextLog::new(format!("refused trajectory: {why}")).with_level("ERROR"),
        )?;
        r.finish(None).map(|_| ())
    }

    /// Flush everything, write the file's footer and put the `.rrd` in place (recorders must have
    /// finished).
    pub fn close(mut self) -> Result<(), RecordError> {
        match (self.path.take(), self.tmp.take()) {
            (Some(path), Some(tmp)) => self.finish_file(&tmp, &path),
            _ => Ok(()),
        }
    }

    /// Flush and close the file sink, then rename the temporary file `tmp` to `to`.
    fn finish_file(&mut self, tmp: &Path, to: &Path) -> Result<(), RecordError> {
        if let Some(f) = self.file.take() {
            let flushed = LogSink::flush_blocking(&*f, Duration::from_secs(60))
                .map_err(|e| RecordError(format!("flushing the .rrd: {e}")));
            drop(f);
            if let Err(e) = flushed {
                let _ = std::fs::remove_file(tmp);
                return Err(e);
            }
        }
        std::fs::rename(tmp, to).map_err(|e| {
            let _ = std::fs::remove_file(tmp);
            RecordError(format!("{}: {e}", to.display()))
        })
    }
}

impl Drop for Session {
    /// A session dropped without [`Session::close`] belongs to a command that failed: its
    /// recording goes to `<stem>.failed.rrd`, and the target is left as it was.
    fn drop(&mut self) {
        if let (Some(path), Some(tmp)) = (self.path.take(), self.tmp.take()) {
            let failed = failed_path(&path);
            match self.finish_file(&tmp, &failed) {
                Ok(()) => eprintln!(
                    "the recording of the failed command is in {}",
                    failed.display()
                ),
                Err(e) => eprintln!("error: keeping the recording of the failed command: {e}"),
            }
        }
    }
}
