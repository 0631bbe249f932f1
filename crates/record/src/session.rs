//! Where recordings go: the options, the sinks of a [`Session`] (an `.rrd` file, a spawned viewer,
//! a running viewer), and [`RecordError`].

use crate::Recorder;
use lsms_model::files::TempPath;
use lsms_model::files::{Output, Outputs};
use lsms_model::CraneModel;
use rerun::sink::{FileSink, GrpcSink, LogSink, SinkFlushError};
use rerun::{RecordingStreamBuilder, TextLog};
use std::io::{Read, Write};
use std::net::{IpAddr, SocketAddr, TcpStream, ToSocketAddrs};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Longest `--connect` waits for a viewer: resolving its address, opening a connection and the
/// viewer's first answer together.
pub const CONNECT_TIMEOUT: Duration = Duration::from_secs(5);

/// Longest `--spawn` waits for the viewer it started to open its port and answer.
pub const SPAWN_TIMEOUT: Duration = Duration::from_secs(10);

/// An error while opening, writing or reading a recording.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct RecordError(pub String);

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
/// The `.rrd` target is checked when the session opens ([`Output::file`]) and recorded into a
/// temporary file, which [`Session::close`] (or [`Session::close_into`], with the command's other
/// outputs) puts in place: renamed onto a regular file, written through into a device or FIFO. A
/// command that fails leaves the target untouched; what it had recorded (a refused trajectory, a
/// run that stopped) is kept in `<stem>.failed.rrd` beside a regular-file target instead.
pub struct Session {
    file: Option<Arc<FileSink>>,
    /// The checked `.rrd` output and the temporary file the sink writes.
    path: Option<(Output, TempPath)>,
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

/// Where the recording of a failed command goes: `<stem>.failed.rrd` beside the target.
pub fn failed_path(p: &Path) -> PathBuf {
    let stem = p
        .file_stem()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "recording".into());
    p.with_file_name(format!("{stem}.failed.rrd"))
}

/// Check the `.rrd` output `p` ([`Output::file`]: its directory must exist; a link is followed, a
/// device or FIFO is written through at the close) and open the sink on its temporary file.
fn open_file(p: &Path) -> Result<(Arc<FileSink>, Output, TempPath), RecordError> {
    let out = Output::file(p).map_err(|e| RecordError(e.to_string()))?;
    let tmp = out.temp_file().map_err(|e| RecordError(e.to_string()))?;
    let sink = FileSink::new(tmp.to_path_buf())
        .map_err(|e| RecordError(format!("{}: {e}", p.display())))?;
    Ok((Arc::new(sink), out, tmp))
}

/// The socket addresses of `host` (a name, an IPv4 address or a bracketed IPv6 address), resolved
/// within `timeout` (a name server that does not answer is left behind on its own thread).
fn resolve(host: &str, port: u16, timeout: Duration) -> Result<Vec<SocketAddr>, String> {
    let bare = host.trim_start_matches('[').trim_end_matches(']');
    if let Ok(ip) = bare.parse::<IpAddr>() {
        return Ok(vec![SocketAddr::new(ip, port)]);
    }
    let (tx, rx) = std::sync::mpsc::channel();
    let name = bare.to_string();
    std::thread::spawn(move || {
        let _ = tx.send(
            (name.as_str(), port)
                .to_socket_addrs()
                .map(|a| a.collect::<Vec<_>>()),
        );
    });
    match rx.recv_timeout(timeout) {
        Ok(Ok(a)) if !a.is_empty() => Ok(a),
        Ok(Ok(_)) => Err(format!("{host} has no address")),
        Ok(Err(e)) => Err(format!("cannot resolve {host}: {e}")),
        Err(_) => Err(format!(
            "resolving {host} took longer than {} s",
            timeout.as_secs_f64()
        )),
    }
}

/// The client's HTTP/2 connection preface and an empty SETTINGS frame (RFC 9113 §3.4).
const H2_PREFACE: &[u8] = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n\x00\x00\x00\x04\x00\x00\x00\x00\x00";

/// Check that a viewer answers at `uri` before `deadline`: its address resolves, a connection
/// opens, and, for `rerun+http`, the server answers the HTTP/2 preface with its SETTINGS frame, the
/// first thing every gRPC (HTTP/2) server sends. A listener that accepts and stays silent, or an
/// address that drops packets, fails here instead of blocking the recording.
fn probe_viewer(uri: &rerun::external::re_uri::ProxyUri, deadline: Instant) -> Result<(), String> {
    use rerun::external::re_uri::Scheme;
    let left = || deadline.saturating_duration_since(Instant::now());
    let host = uri.origin.host.to_string();
    let port = uri.origin.port;
    let addrs = resolve(&host, port, left())?;
    let mut why = String::new();
    for addr in addrs {
        if left().is_zero() {
            break;
        }
        let mut s = match TcpStream::connect_timeout(&addr, left()) {
            Ok(s) => s,
            Err(e) => {
                why = format!("connecting to {addr}: {e}");
                continue;
            }
        };
        if uri.origin.scheme != Scheme::RerunHttp {
            return Ok(()); // TLS: the client speaks first; a connection is all we can check.
        }
        let answer = (|| {
            s.set_write_timeout(Some(left().max(Duration::from_millis(1))))?;
            s.write_all(H2_PREFACE)?;
            s.set_read_timeout(Some(left().max(Duration::from_millis(1))))?;
            let mut frame = [0u8; 9];
            s.read_exact(&mut frame)?;
            Ok::<_, std::io::Error>(frame)
        })();
        return match answer {
            Ok(frame) if frame[3] == 0x4 => Ok(()),
            Ok(_) => Err(format!(
                "{addr} answered, but not as a gRPC (HTTP/2) server"
            )),
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) =>
            {
                Err(format!("{addr} accepted the connection but did not answer"))
            }
            Err(e) => Err(format!("{addr} did not answer: {e}")),
        };
    }
    if why.is_empty() {
        why = "no address could be tried".into();
    }
    Err(why)
}

/// Spawn a viewer and give its proxy URL; `None` (and a line on stderr) when none is installed.
///
/// Like `rerun::spawn`, a process already listening on the default port is taken for a viewer (it
/// must answer as one); otherwise `rerun --port=9876` is started and must open the port and answer
/// within [`SPAWN_TIMEOUT`], or it is stopped and the command fails. (`rerun::spawn` itself first
/// runs `rerun --version` without a time limit, and does not wait for the port.)
fn spawn_viewer() -> Result<Option<String>, RecordError> {
    if !on_path("rerun") {
        eprintln!(
            "--spawn: no Rerun viewer (`rerun`) on PATH; install one with `cargo install rerun-cli --locked` or `pip install rerun-sdk`; not spawning"
        );
        return Ok(None);
    }
    let port = rerun::DEFAULT_SERVER_PORT;
    let url = format!("rerun+http://127.0.0.1:{port}/proxy");
    let uri = parse_proxy(&url)?;
    let addr = SocketAddr::new(IpAddr::from([127, 0, 0, 1]), port);
    let secs = SPAWN_TIMEOUT.as_secs();
    if TcpStream::connect_timeout(&addr, Duration::from_millis(500)).is_ok() {
        probe_viewer(&uri, Instant::now() + CONNECT_TIMEOUT).map_err(|e| {
            RecordError(format!(
                "--spawn: port {port} is taken, and not by a viewer: {e}"
            ))
        })?;
        return Ok(Some(url));
    }
    let mut cmd = std::process::Command::new("rerun");
    cmd.arg(format!("--port={port}"))
        .args([
            "--memory-limit=75%",
            "--server-memory-limit=1GiB",
            "--expect-data-soon",
        ])
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null());
    #[cfg(unix)]
    {
        // Its own process group: a Ctrl-C meant for lsms leaves the viewer open.
        use std::os::unix::process::CommandExt as _;
        cmd.process_group(0);
    }
    let mut child = cmd
        .spawn()
        .map_err(|e| RecordError(format!("--spawn: starting `rerun`: {e}")))?;
    let deadline = Instant::now() + SPAWN_TIMEOUT;
    let stop = |child: &mut std::process::Child, why: String| {
        let _ = child.kill();
        let _ = child.wait();
        RecordError(format!("--spawn: {why}; stopped it"))
    };
    let mut launcher_done = false;
    loop {
        if TcpStream::connect_timeout(&addr, Duration::from_millis(200)).is_ok() {
            break;
        }
        if !launcher_done {
            match child.try_wait() {
                // A launcher may start the viewer and exit: keep waiting for the port.
                Ok(Some(status)) if status.success() => launcher_done = true,
                Ok(Some(status)) => {
                    return Err(RecordError(format!(
                        "--spawn: `rerun` exited ({status}) without opening port {port}"
                    )))
                }
                Ok(None) | Err(_) => {}
            }
        }
        if Instant::now() >= deadline {
            return Err(stop(
                &mut child,
                format!("the viewer `rerun` did not open port {port} within {secs} s"),
            ));
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    if let Err(e) = probe_viewer(&uri, deadline.max(Instant::now() + Duration::from_secs(1))) {
        return Err(stop(
            &mut child,
            format!(
                "the viewer `rerun` opened port {port} but did not answer within {secs} s ({e})"
            ),
        ));
    }
    Ok(Some(url))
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
            let uri = parse_proxy(url)?;
            probe_viewer(&uri, Instant::now() + CONNECT_TIMEOUT).map_err(|e| {
                RecordError(format!(
                    "--connect {url}: no Rerun viewer answers within {} s ({e})",
                    CONNECT_TIMEOUT.as_secs()
                ))
            })?;
        }
        if opts.spawn {
            let spawned = spawn_viewer()?;
            if grpc.is_none() {
                grpc = spawned;
            }
        }
        // Opened last, so that a refused viewer leaves no temporary file behind.
        let (file, path) = match opts.rrd.as_deref().map(open_file).transpose()? {
            Some((f, out, tmp)) => (Some(f), Some((out, tmp))),
            None => (None, None),
        };
        if file.is_none() && grpc.is_none() {
            return Ok(None);
        }
        Ok(Some(Session {
            file,
            path,
            grpc,
            scene_hz: opts.scene_hz,
        }))
    }

    /// The `.rrd` path of this session, if it writes one.
    pub fn rrd_path(&self) -> Option<&Path> {
        self.path.as_ref().map(|(out, _)| out.path())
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
    /// finished): the one output of a command that writes nothing else.
    pub fn close(self) -> Result<(), RecordError> {
        let mut outputs = Outputs::new();
        self.close_into(&mut outputs)?;
        outputs.commit().map_err(|e| RecordError(e.to_string()))
    }

    /// Flush everything and write the file's footer, and hand the finished `.rrd` to `outputs`,
    /// which puts it in place with the command's other outputs at its commit (recorders must have
    /// finished).
    pub fn close_into(mut self, outputs: &mut Outputs) -> Result<(), RecordError> {
        let Some((out, tmp)) = self.path.take() else {
            return Ok(());
        };
        self.flush_file()?;
        outputs
            .adopt(&out, tmp)
            .map_err(|e| RecordError(e.to_string()))
    }

    /// End the session of a command that failed: the target is left as it was, and what was
    /// recorded is kept in `<stem>.failed.rrd` beside a regular-file target (returned; nothing is
    /// kept for a device or FIFO target). Nothing is printed (the caller names the file in its one
    /// error line).
    pub fn abandon(mut self) -> Result<Option<PathBuf>, RecordError> {
        self.keep_failed()
    }

    /// Flush and close the sink, then keep the temporary file as `<stem>.failed.rrd` beside a
    /// regular-file target, or remove it.
    fn keep_failed(&mut self) -> Result<Option<PathBuf>, RecordError> {
        let Some((out, tmp)) = self.path.take() else {
            return Ok(None);
        };
        self.flush_file()?;
        // A device or FIFO target keeps nothing (the temporary file goes when dropped).
        let Some(target) = out.regular_path() else {
            return Ok(None);
        };
        let failed = failed_path(target);
        tmp.persist(&failed)
            .map_err(|e| RecordError(format!("{}: {}", failed.display(), e.error)))?;
        Ok(Some(failed))
    }

    /// Flush and close the file sink (its temporary file is removed when dropped, if the flush
    /// failed).
    fn flush_file(&mut self) -> Result<(), RecordError> {
        if let Some(f) = self.file.take() {
            let flushed = LogSink::flush_blocking(&*f, Duration::from_secs(60))
                .map_err(|e| RecordError(format!("flushing the .rrd: {e}")));
            drop(f);
            flushed?;
        }
        Ok(())
    }
}

impl Drop for Session {
    /// A session dropped without [`Session::close`] belongs to a command that failed: its
    /// recording goes to `<stem>.failed.rrd`, and the target is left as it was.
    fn drop(&mut self) {
        match self.keep_failed() {
            Ok(Some(failed)) => eprintln!(
                "the recording of the failed command is in {}",
                failed.display()
            ),
            Ok(None) => {}
            Err(e) => eprintln!("error: keeping the recording of the failed command: {e}"),
        }
    }
}
