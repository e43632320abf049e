//! The firmware as the controller: `boards/qemu-m4f`'s `closed_loop` binary on QEMU's
//! `mps2-an386` (Cortex-M4F), stepped in lock-step with the plant over
//! [`fw_core::wire::link`] frames. The configuration is sent as a [`fw_core::wire::blob`] and validated
//! on the target; each tick sends the measurement + reference the in-process controller would
//! see and waits for the firmware's output, so a run through QEMU must equal the in-process
//! `f32` run bit for bit.
//!
//! Two links: named pipes read and written by the firmware with semihosting file calls
//! ([`Link::Pipe`], the default, tens of thousands of ticks per second), or the board's UART0 on
//! QEMU's `-serial stdio` ([`Link::Uart`], the drive-like path; QEMU's UART model moves ~10 kB/s).
//! QEMU runs under `timeout` (a backstop if this process dies), and every reply has a deadline:
//! a hung or dead firmware is an error, never a hang. The same plumbing drives `drive_link`
//! (the timer-driven drive; `tests/tests/qemu_link.rs`): [`QemuOptions::firmware_args`],
//! [`QemuController::send`], [`QemuController::receive`], [`QemuController::close_input`].

use fw_core::wire::link::{self, Kind, LinkError, Rejection};
use fw_core::wire::pil::{self, PilError};
use fw_core::{Config, Measurement, Output, Reference};
use plant::closed_loop::Stepper;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The byte stream between host and firmware (`host-sim run --link pipe|uart`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Link {
    /// Two named pipes in a temporary directory (QEMU's working directory), semihosting file I/O.
    #[default]
    Pipe,
    /// CMSDK UART0 of mps2-an386 on QEMU's standard input/output.
    Uart,
}

impl Link {
    fn arg(self) -> &'static str {
        match self {
            Link::Pipe => "link=pipe",
            Link::Uart => "link=uart",
        }
    }
}

/// How to start the firmware.
#[derive(Clone, Debug, PartialEq)]
pub struct QemuOptions {
    /// The `closed_loop` ELF.
    pub firmware: PathBuf,
    /// The byte stream.
    pub link: Link,
    /// Longest wait for any one reply (QEMU start-up included).
    pub reply_timeout: Duration,
    /// `timeout`'s limit on the whole QEMU process: only reached if this process stops
    /// serving it (the reply deadline catches a hung firmware first).
    pub session_limit: Duration,
    /// More words for the firmware's command line (`-append`), after the link's: e.g.
    /// `tick_ms=300` for `drive_link`.
    pub firmware_args: Vec<String>,
}

impl QemuOptions {
    /// Where `cargo build --release` in `boards/qemu-m4f` (with `--target-dir` the workspace's
    /// `target/`) puts the firmware.
    pub fn default_firmware() -> PathBuf {
        // Where `cargo xtask` builds it: `CARGO_TARGET_DIR` when set, else the workspace's target.
        let target = std::env::var_os("CARGO_TARGET_DIR")
            .map(PathBuf::from)
            .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../target"));
        target.join("thumbv7em-none-eabihf/release/closed_loop")
    }

    /// Defaults for a run of `ticks` ticks: 10 s per reply, a session limit of 60 s plus 20 ms
    /// per tick on the pipes, 200 ms per tick on the UART (some 20× the measured cost).
    pub fn for_ticks(firmware: PathBuf, link: Link, ticks: usize) -> Self {
        let per_tick_ms = match link {
            Link::Pipe => 20,
            Link::Uart => 200,
        };
        Self {
            firmware,
            link,
            reply_timeout: Duration::from_secs(10),
            session_limit: Duration::from_secs(60) + Duration::from_millis(per_tick_ms * ticks as u64),
            firmware_args: Vec::new(),
        }
    }
}

/// How QEMU ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QemuExit {
    /// Exit status (the firmware's semihosting exit: 0 after `Stop`, 2 bad command line or link,
    /// 3 link closed, 101 panic; or QEMU's own failure, e.g. 1 for a bad ELF).
    Status(i32),
    /// `timeout` stopped it (its status 124).
    SessionLimit,
    /// Killed by this signal.
    Signal(i32),
}

impl std::fmt::Display for QemuExit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            QemuExit::Status(0) => write!(f, "exited normally"),
            QemuExit::Status(2) => write!(f, "exit status 2 (firmware: bad command line or link not openable)"),
            QemuExit::Status(3) => write!(f, "exit status 3 (firmware: link closed)"),
            QemuExit::Status(101) => write!(f, "exit status 101 (firmware panic)"),
            QemuExit::Status(s) => write!(f, "exit status {s}"),
            QemuExit::SessionLimit => write!(f, "stopped by the session time limit (timeout, status 124)"),
            QemuExit::Signal(s) => write!(f, "killed by signal {s}"),
        }
    }
}

/// Why the firmware could not serve as the controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum QemuError {
    /// The firmware ELF does not exist.
    FirmwareMissing,
    /// `timeout`/`qemu-system-arm`/`mkfifo` could not be started, or the pipes not set up.
    Io(std::io::ErrorKind),
    /// No reply within the deadline (QEMU killed).
    NoReply {
        /// The reply awaited.
        waiting_for: Kind,
        /// The deadline, ms.
        after_ms: u64,
    },
    /// QEMU ended while a reply was awaited.
    Exited {
        /// The reply awaited.
        waiting_for: Kind,
        /// How it ended.
        exit: QemuExit,
    },
    /// A frame from the firmware did not decode (checksum, length, kind).
    BadFrame(LinkError),
    /// The firmware refused a frame the host sent.
    FirmwareLinkError(LinkError),
    /// The firmware answered with another message than the one awaited.
    Unexpected {
        /// Awaited.
        expected: Kind,
        /// Received.
        got: Kind,
    },
    /// The firmware speaks another protocol version.
    ProtocolVersion {
        /// The firmware's.
        found: u8,
    },
    /// The firmware has no controller for this joint count (from its `Ready` announcement).
    JointCountNotBuilt {
        /// Joints of the arm.
        joints: u8,
        /// The firmware's joint-count mask (bit `m − 1`).
        built_mask: u8,
    },
    /// The firmware refused the configuration: its decode or validation error.
    Rejected(Rejection),
    /// An output record did not decode.
    BadOutput(PilError),
    /// The configuration could not be encoded.
    Encode(fw_core::BlobError),
}

impl std::fmt::Display for QemuError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            QemuError::FirmwareMissing => write!(
                f,
                "firmware ELF not found: build it with `cd boards/qemu-m4f && cargo build --release --bin closed_loop --target-dir ../../target`"
            ),
            QemuError::Io(e) => write!(f, "cannot run QEMU: {e}"),
            QemuError::NoReply { waiting_for, after_ms } => {
                write!(f, "no {waiting_for:?} reply from the firmware within {after_ms} ms (QEMU killed)")
            }
            QemuError::Exited { waiting_for, exit } => write!(f, "QEMU {exit} while waiting for {waiting_for:?}"),
            QemuError::BadFrame(e) => write!(f, "bad frame from the firmware: {e}"),
            QemuError::FirmwareLinkError(e) => write!(f, "the firmware refused a frame: {e}"),
            QemuError::Unexpected { expected, got } => {
                write!(f, "expected {expected:?} from the firmware, got {got:?}")
            }
            QemuError::ProtocolVersion { found } => {
                write!(f, "firmware link protocol version {found}, host speaks {}", link::PROTOCOL_VERSION)
            }
            QemuError::JointCountNotBuilt { joints, built_mask } => {
                write!(f, "the firmware has no {joints}-joint controller (built: mask {built_mask:#04x})")
            }
            QemuError::Rejected(r) => write!(f, "the firmware rejected the configuration: {r}"),
            QemuError::BadOutput(e) => write!(f, "output record: {e}"),
            QemuError::Encode(e) => write!(f, "encoding the configuration: {e}"),
        }
    }
}

impl std::error::Error for QemuError {}

/// A received frame: its kind and payload, or why it was unusable.
pub type Frame = Result<(Kind, Vec<u8>), LinkError>;

/// fw-core's `f32` controller running as firmware in QEMU, configured and validated on the
/// target. Dropping it stops the firmware.
#[derive(Debug)]
pub struct QemuController<const M: usize> {
    child: Child,
    tx: Box<dyn WriteDebug>,
    rx: Receiver<Frame>,
    stderr: Arc<Mutex<String>>,
    pipes: Option<PipeDir>,
    reply_timeout: Duration,
    frame: Vec<u8>,
    finished: bool,
}

trait WriteDebug: Write + Send + std::fmt::Debug {}
impl<T: Write + Send + std::fmt::Debug> WriteDebug for T {}

/// A temporary directory holding the two named pipes; removed on drop.
#[derive(Debug)]
struct PipeDir {
    dir: PathBuf,
}

impl PipeDir {
    fn create() -> Result<Self, QemuError> {
        static COUNTER: AtomicU32 = AtomicU32::new(0);
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("fw-closed-loop-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).map_err(|e| QemuError::Io(e.kind()))?;
        let pipes = Self { dir };
        let status = Command::new("mkfifo")
            .arg(pipes.host_to_firmware())
            .arg(pipes.firmware_to_host())
            .status()
            .map_err(|e| QemuError::Io(e.kind()))?;
        if !status.success() {
            return Err(QemuError::Io(std::io::ErrorKind::Other));
        }
        Ok(pipes)
    }
    fn host_to_firmware(&self) -> PathBuf {
        self.dir.join("to_firmware")
    }
    fn firmware_to_host(&self) -> PathBuf {
        self.dir.join("from_firmware")
    }
}

impl Drop for PipeDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// TERM to `timeout`, which passes it on to QEMU (and KILLs it 2 s later if need be); a KILL
/// to `timeout` itself would orphan QEMU.
fn stop_timeout_process(child: &mut Child) {
    let _ = Command::new("kill").args(["-TERM", &child.id().to_string()]).status();
    let _ = child.wait();
}

/// Decode frames from `input` until it ends, sending each to `out`.
fn pump(mut input: impl Read, out: mpsc::Sender<Frame>) {
    let mut buf = Box::new([0u8; link::MAX_PAYLOAD]);
    while let Ok(frame) = link::read_frame(|b| input.read_exact(b), &mut buf) {
        let frame = frame.map(|h| (h.kind, buf[..h.len].to_vec()));
        if out.send(frame).is_err() {
            return;
        }
    }
}

impl<const M: usize> QemuController<M> {
    /// [`Self::launch`], then [`Self::configure`].
    pub fn start(options: &QemuOptions, config: &Config<M>) -> Result<Self, QemuError> {
        let mut c = Self::launch(options)?;
        c.configure(config)?;
        Ok(c)
    }

    /// Start QEMU with the firmware and check its announcement (protocol version, a controller
    /// built for `M` joints).
    pub fn launch(options: &QemuOptions) -> Result<Self, QemuError> {
        let mut c = Self::spawn(options)?;
        let ready = c.expect(Kind::Ready)?;
        match ready[..] {
            [version, _] if version != link::PROTOCOL_VERSION => Err(QemuError::ProtocolVersion { found: version }),
            [_, mask] if mask & (1 << (M - 1)) == 0 => {
                Err(QemuError::JointCountNotBuilt { joints: M as u8, built_mask: mask })
            }
            [_, _] => Ok(c),
            _ => Err(QemuError::BadFrame(LinkError::BadLength)),
        }
    }

    /// Send `config` as a [`fw_core::wire::blob`] and wait until the target has decoded and
    /// validated it (a refusal is [`QemuError::Rejected`] with the target's error).
    pub fn configure(&mut self, config: &Config<M>) -> Result<(), QemuError> {
        let mut blob = vec![0u8; fw_core::wire::blob::config_blob_len(M)];
        config.to_blob(&mut blob).map_err(QemuError::Encode)?;
        self.send_config_blob(&blob)
    }

    /// Send a configuration blob as it is (for testing the target's decoder on corrupt blobs).
    pub fn send_config_blob(&mut self, blob: &[u8]) -> Result<(), QemuError> {
        self.send(Kind::Config, blob)?;
        match self.expect(Kind::Accepted)?[..] {
            [m] if usize::from(m) == M => Ok(()),
            _ => Err(QemuError::BadFrame(LinkError::BadPayload)),
        }
    }

    fn spawn(options: &QemuOptions) -> Result<Self, QemuError> {
        let firmware = options.firmware.canonicalize().map_err(|_| QemuError::FirmwareMissing)?;
        let pipes = match options.link {
            Link::Pipe => Some(PipeDir::create()?),
            Link::Uart => None,
        };
        let mut cmd = Command::new("timeout");
        // `-k`: KILL two seconds after the TERM, should QEMU not end.
        cmd.args(["-k", "2", &format!("{}", options.session_limit.as_secs().max(1))]);
        cmd.args(["qemu-system-arm", "-machine", "mps2-an386", "-cpu", "cortex-m4"]);
        // No -nographic: it multiplexes the monitor into stdio, which eats Ctrl-A bytes.
        cmd.args(["-display", "none", "-monitor", "none", "-semihosting-config", "enable=on,target=native"]);
        cmd.arg("-serial").arg(if options.link == Link::Uart { "stdio" } else { "null" });
        let append = std::iter::once(options.link.arg()).chain(options.firmware_args.iter().map(String::as_str));
        cmd.arg("-kernel").arg(&firmware).arg("-append").arg(append.collect::<Vec<_>>().join(" "));
        cmd.stderr(Stdio::piped());
        if let Some(p) = &pipes {
            cmd.current_dir(&p.dir).stdin(Stdio::null()).stdout(Stdio::null());
        } else {
            cmd.stdin(Stdio::piped()).stdout(Stdio::piped());
        }
        let mut child = cmd.spawn().map_err(|e| QemuError::Io(e.kind()))?;
        let stderr = Arc::new(Mutex::new(String::new()));
        if let Some(mut err) = child.stderr.take() {
            let sink = Arc::clone(&stderr);
            std::thread::spawn(move || {
                let mut chunk = [0u8; 512];
                while let Ok(n @ 1..) = err.read(&mut chunk) {
                    if let Ok(mut s) = sink.lock() {
                        s.push_str(&String::from_utf8_lossy(&chunk[..n]));
                    }
                }
            });
        }
        let (frames, rx) = mpsc::channel();
        let tx: Box<dyn WriteDebug> = match &pipes {
            Some(p) => {
                // Read + write: opening never blocks, whether or not QEMU got as far as its open.
                let to_fw = std::fs::OpenOptions::new().read(true).write(true).open(p.host_to_firmware());
                let to_fw = to_fw.map_err(|e| QemuError::Io(e.kind()));
                let from_fw = p.firmware_to_host();
                std::thread::spawn(move || {
                    // Blocks until the firmware opens its end (or `Drop` unblocks it).
                    if let Ok(f) = std::fs::File::open(from_fw) {
                        pump(std::io::BufReader::new(f), frames);
                    }
                });
                match to_fw {
                    Ok(f) => Box::new(f),
                    Err(e) => {
                        stop_timeout_process(&mut child);
                        return Err(e);
                    }
                }
            }
            None => {
                let (Some(stdin), Some(stdout)) = (child.stdin.take(), child.stdout.take()) else {
                    stop_timeout_process(&mut child);
                    return Err(QemuError::Io(std::io::ErrorKind::BrokenPipe));
                };
                std::thread::spawn(move || pump(std::io::BufReader::new(stdout), frames));
                Box::new(stdin)
            }
        };
        Ok(Self {
            child,
            tx,
            rx,
            stderr,
            pipes,
            reply_timeout: options.reply_timeout,
            frame: vec![0u8; link::MAX_FRAME],
            finished: false,
        })
    }

    /// What QEMU and the firmware wrote to standard error so far (for diagnosing a failure).
    pub fn stderr_text(&self) -> String {
        self.stderr.lock().map(|s| s.clone()).unwrap_or_default()
    }

    /// Send one frame (any kind: e.g. `Feedforward` or `Watchdog` to `drive_link`).
    pub fn send(&mut self, kind: Kind, payload: &[u8]) -> Result<(), QemuError> {
        let n = link::encode_frame(kind, payload, &mut self.frame).map_err(QemuError::BadFrame)?;
        let frame = &self.frame[..n];
        self.tx.write_all(frame).and_then(|()| self.tx.flush()).map_err(|e| QemuError::Io(e.kind()))
    }

    /// Send bytes as they are, not framed: for testing how the firmware handles corrupt input.
    pub fn send_raw(&mut self, bytes: &[u8]) -> Result<(), QemuError> {
        self.tx.write_all(bytes).and_then(|()| self.tx.flush()).map_err(|e| QemuError::Io(e.kind()))
    }

    /// Close the host → firmware stream (a host that died: the firmware sees no more bytes).
    pub fn close_input(&mut self) {
        self.tx = Box::new(std::io::sink());
    }

    /// Stop QEMU now, without `Stop`.
    pub fn kill(mut self) {
        self.terminate();
    }

    /// Wait for the next frame, which must be `want` (a `Rejected` or `LinkError` becomes its
    /// typed error); returns its payload.
    pub fn expect(&mut self, want: Kind) -> Result<Vec<u8>, QemuError> {
        let frame = self.receive(want)?;
        Self::interpret(frame, want)
    }

    /// Wait for the next frame, whatever it is (`waiting_for` only names it in an error).
    pub fn receive(&mut self, waiting_for: Kind) -> Result<Frame, QemuError> {
        let want = waiting_for;
        let deadline = Instant::now() + self.reply_timeout;
        loop {
            // Short slices, so a QEMU that ended is noticed even if its pipe never opened.
            let slice = deadline.saturating_duration_since(Instant::now()).min(Duration::from_millis(100));
            match self.rx.recv_timeout(slice) {
                Ok(frame) => return Ok(frame),
                Err(RecvTimeoutError::Disconnected) => {
                    return Err(QemuError::Exited { waiting_for: want, exit: self.wait_exit() });
                }
                Err(RecvTimeoutError::Timeout) => {
                    if matches!(self.child.try_wait(), Ok(Some(_))) {
                        // A last frame may still be in flight from the reader thread.
                        if let Ok(frame) = self.rx.recv_timeout(Duration::from_millis(100)) {
                            return Ok(frame);
                        }
                        return Err(QemuError::Exited { waiting_for: want, exit: self.wait_exit() });
                    }
                    if Instant::now() >= deadline {
                        self.terminate();
                        let after_ms = self.reply_timeout.as_millis() as u64;
                        return Err(QemuError::NoReply { waiting_for: want, after_ms });
                    }
                }
            }
        }
    }

    /// A received frame as [`Self::expect`] judges it: `want`'s payload, or the typed error.
    pub fn interpret(frame: Frame, want: Kind) -> Result<Vec<u8>, QemuError> {
        match frame {
            Ok((kind, payload)) if kind == want => Ok(payload),
            Ok((Kind::Rejected, payload)) => {
                Err(Rejection::decode(&payload).map_or_else(QemuError::BadFrame, QemuError::Rejected))
            }
            Ok((Kind::LinkError, payload)) => Err(match payload[..] {
                [code] => LinkError::from_code(code)
                    .map_or(QemuError::BadFrame(LinkError::BadPayload), QemuError::FirmwareLinkError),
                _ => QemuError::BadFrame(LinkError::BadLength),
            }),
            Ok((got, _)) => Err(QemuError::Unexpected { expected: want, got }),
            Err(e) => Err(QemuError::BadFrame(e)),
        }
    }

    /// Wait (bounded) for QEMU to end and say how it did.
    fn wait_exit(&mut self) -> QemuExit {
        let deadline = Instant::now() + Duration::from_secs(5);
        loop {
            match self.child.try_wait() {
                Ok(Some(status)) => {
                    self.finished = true;
                    use std::os::unix::process::ExitStatusExt;
                    return match (status.code(), status.signal()) {
                        (Some(124), _) => QemuExit::SessionLimit,
                        (Some(c), _) => QemuExit::Status(c),
                        (None, Some(s)) => QemuExit::Signal(s),
                        (None, None) => QemuExit::Status(-1),
                    };
                }
                Ok(None) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(5)),
                _ => {
                    self.terminate();
                    return QemuExit::Signal(15);
                }
            }
        }
    }

    /// Stop QEMU now.
    fn terminate(&mut self) {
        if self.finished {
            return;
        }
        stop_timeout_process(&mut self.child);
        self.finished = true;
        self.unblock_reader();
    }

    /// A pipe reader still blocked in `open` (firmware never opened its end) is released by
    /// opening and closing the other end.
    fn unblock_reader(&self) {
        if let Some(p) = &self.pipes {
            let _ = std::fs::OpenOptions::new().read(true).write(true).open(p.firmware_to_host());
        }
    }

    /// End the session: `Stop`, then QEMU must exit with status 0.
    pub fn stop(self) -> Result<(), QemuError> {
        self.stop_with_stderr().map(|_| ())
    }

    /// [`Self::stop`], returning what the firmware wrote to standard error (e.g. its counters).
    pub fn stop_with_stderr(mut self) -> Result<String, QemuError> {
        self.send(Kind::Stop, &[])?;
        match self.wait_exit() {
            // The stderr reader ends with QEMU; give it a moment to take the last bytes.
            QemuExit::Status(0) => {
                std::thread::sleep(Duration::from_millis(50));
                Ok(self.stderr_text())
            }
            exit => Err(QemuError::Exited { waiting_for: Kind::Stop, exit }),
        }
    }
}

impl<const M: usize> Drop for QemuController<M> {
    fn drop(&mut self) {
        if !self.finished {
            let _ = self.send(Kind::Stop, &[]);
            let _ = self.wait_exit();
        }
        self.unblock_reader();
    }
}

impl<const M: usize> Stepper<M> for QemuController<M> {
    type Scalar = f32;
    type Error = QemuError;
    fn step(
        &mut self,
        measurement: &Measurement<f32, M>,
        reference: &Reference<f32, M>,
    ) -> Result<Output<f32, M>, QemuError> {
        let mut tick = [0u8; pil::tick_len(7)];
        let tick = &mut tick[..pil::tick_len(M)];
        pil::encode_tick(measurement, reference, tick);
        self.send(Kind::Tick, tick)?;
        let out = self.expect(Kind::Output)?;
        if out.len() != pil::output_len(M) {
            return Err(QemuError::BadFrame(LinkError::BadLength));
        }
        pil::decode_output(&out).map_err(QemuError::BadOutput)
    }
}
