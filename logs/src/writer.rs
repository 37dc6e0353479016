//! The MCAP log writer, on a thread of its own.
//!
//! Owns the file. The cycle thread hands each cycle's [`CycleLog`] (and each
//! event's [`EventLog`]) to a preallocated lock-free queue and never waits on
//! the logger: in real time a full queue drops the record and counts it
//! ([`LogSink::push`]); where nothing runs against a clock the caller waits
//! for room instead ([`LogSink::push_waiting`]), so nothing is lost. The
//! writer thread encodes, compresses and writes; it must not be given work
//! that can block the cycle thread, and the cycle thread must not encode.
//!
//! **Encoding: protobuf.** Foxglove's own messages (`foxglove.*`, the
//! `foxglove` crate's types and descriptors) and the project's
//! (`octohil.*`, `proto/octohil.proto`, see [`crate::schema`]), each schema
//! record holding the descriptors that define its message, so any protobuf
//! reader decodes the file with nothing else. Doubles stay 64-bit doubles, so
//! `octohil report` reproduces a run's figures exactly; `BENCHMARKS.md`
//! measures the size and the writer's time against the JSON it replaced.
//! Logs written in JSON (before issue 22) are still read.
//!
//! **Channels.** Once at the start: `/octohil/run` (what the run is) and
//! `/octorotor` (`foxglove.SceneUpdate`, the drawing, in the body frame).
//! Each cycle, one message on each of `/octohil/cycle` (errors, wrenches,
//! axis thrusts, the measured state, and what cannot be drawn again from
//! the seed: see [`CycleLog`]), `/tf` (`foxglove.FrameTransforms`: `world ->
//! body`, the true pose, and `world -> desired`, the target, in one message;
//! free flight has no target), and, for runs that measure it,
//! `/octohil/timing` (latencies and miss causes). Events go to `/events` as
//! `foxglove.Log`. `log_time` is the scheduled release, `publish_time` when
//! the cycle was recorded, and the message sequence is the cycle number.
//! The one-off messages are stamped at cycle 0's release, so every message
//! lies in the run's span (a viewer sizes its timeline from them).
//!
//! **Crash safety.** Chunks are closed at least once per second of log time,
//! so a process killed with SIGKILL loses at most the last second. The file
//! only ever grows by whole records: the MCAP writer builds each chunk in
//! memory (seeking disabled, so no length field is left to patch later) and
//! [`RecordFile`] hands the file what the writer produced only when the
//! writer flushes, after a complete chunk and its indexes, in one write. A
//! file cut between two writes therefore ends on a complete record, which
//! every streaming reader (Foxglove's too) reads to its end. The summary,
//! the indexes and the attachments are written by [`LogSink::finish`].

use std::borrow::Cow;
use std::collections::{BTreeMap, VecDeque};
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;

use ::foxglove::messages::FrameTransforms;
use crossbeam::channel::{Receiver, Sender};
use crossbeam::queue::ArrayQueue;
use mcap::records::MessageHeader;
use serde::Serialize;

use crate::foxglove;
use crate::record::{CycleLog, EventLog, RunInfo};
use crate::schema::{self, octohil, schemas, Schema};

/// A log that cannot be written.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// The file could not be created or written.
    #[error("log {path}: {error}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why (in the message, so not also a `source`: `{:#}` would say it twice).
        error: std::io::Error,
    },
    /// The MCAP writer failed.
    #[error("log {path}: MCAP: {error}")]
    Mcap {
        /// The file.
        path: PathBuf,
        /// Why (in the message, so not also a `source`: `{:#}` would say it twice).
        error: mcap::McapError,
    },
    /// The writer thread panicked.
    #[error("log {0}: the writer thread stopped unexpectedly")]
    Thread(PathBuf),
}

/// Topics of the log.
pub mod topics {
    /// What the run is (one message at the start).
    pub const RUN: &str = "/octohil/run";
    /// The per-cycle record.
    pub const CYCLE: &str = "/octohil/cycle";
    /// Per-cycle timing and miss causes (`octohil run` only).
    pub const TIMING: &str = "/octohil/timing";
    /// Motor commands, rotor speeds and sensor samples of a motor-level
    /// board (a PX4 board over MAVLink).
    pub const ACTUATORS: &str = "/octohil/actuators";
    /// The wind and each rotor's health, every cycle of a run with a fault
    /// schedule.
    pub const ENVIRONMENT: &str = "/octohil/environment";
    /// `world -> body` (the vehicle's true pose) and `world -> desired`
    /// (the target), one `foxglove.FrameTransforms` a cycle.
    pub const TF: &str = "/tf";
    /// `world -> body` alone, as logs before `/tf` have it (still read).
    pub const TF_BODY: &str = "/tf/body";
    /// `world -> desired` alone, as logs before `/tf` have it (still read).
    pub const TF_DESIRED: &str = "/tf/desired";
    /// The drawing of the vehicle.
    pub const SCENE: &str = "/octorotor";
    /// Executive events.
    pub const EVENTS: &str = "/events";
    /// The topics written once, at the start.
    pub const ONE_OFFS: [&str; 2] = [RUN, SCENE];
}

/// Records in the queue between the cycle thread and the writer: 2 s at
/// 10 kHz, so a writer stall of that long loses nothing.
pub const QUEUE_CAPACITY: usize = 20_000;
/// Events the queue holds before it drops them.
pub const EVENT_QUEUE_CAPACITY: usize = 4096;

/// The zstd level of the chunks. Level 1, not zstd's default 3: on these
/// records it is both faster and smaller (the 20-s scenario's log's
/// messages in 4-MiB pieces: 10.4 MB at level 1 against 12.3 MB at 3, and
/// `run --afap` timed to its last log byte 94x real time against 55-64x).
pub const ZSTD_LEVEL: u32 = 1;

/// How chunks are compressed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Compression {
    /// zstd at level [`ZSTD_LEVEL`]: the default (see `BENCHMARKS.md`).
    Zstd,
    /// lz4.
    Lz4,
    /// None.
    None,
}

impl Compression {
    /// Its name.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Zstd => "zstd",
            Self::Lz4 => "lz4",
            Self::None => "none",
        }
    }

    fn mcap(self) -> Option<mcap::Compression> {
        match self {
            Self::Zstd => Some(mcap::Compression::Zstd),
            Self::Lz4 => Some(mcap::Compression::Lz4),
            Self::None => None,
        }
    }
}

/// How the file is written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LogOptions {
    /// Chunk compression.
    pub compression: Compression,
    /// Uncompressed bytes a chunk holds before it is closed.
    pub chunk_size: u64,
    /// Log time after which a chunk is closed whatever its size [ns]: the
    /// most a SIGKILL can lose.
    pub flush_interval_ns: u64,
    /// Cycle records the queue holds (see [`QUEUE_CAPACITY`]).
    pub queue_capacity: usize,
}

impl Default for LogOptions {
    fn default() -> Self {
        Self {
            compression: Compression::Zstd,
            // A chunk costs the summary's index one entry, held in memory
            // until the file is finished (about 240 bytes): at 4 MiB a run
            // at up to a few kHz closes a chunk a second, by the flush
            // interval, so the index grows by under 1 MB an hour.
            chunk_size: 4 << 20,
            flush_interval_ns: 1_000_000_000,
            queue_capacity: QUEUE_CAPACITY,
        }
    }
}

/// A file attached at the end of the log.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LogAttachment {
    /// Its name.
    pub name: String,
    /// Its media type.
    pub media_type: String,
    /// Its content.
    pub data: Vec<u8>,
}

/// What the writer reports when it is done.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct LogStats {
    /// Cycle records written.
    pub records: u64,
    /// Cycle records dropped because the queue was full (real time only).
    pub dropped: u64,
    /// Events dropped because their queue was full.
    pub events_dropped: u64,
    /// Bytes in the file.
    pub bytes: u64,
}

/// What the writer thread is told besides records.
enum Control {
    Metadata(String, BTreeMap<String, String>),
    /// Cycle 0's scheduled release is known: the one-off messages go in.
    Begin(u64),
    Finish(Vec<LogAttachment>),
}

/// The cycle thread's end of the log.
pub struct LogSink {
    queue: Arc<ArrayQueue<CycleLog>>,
    events: Arc<ArrayQueue<EventLog>>,
    control: Sender<Control>,
    dropped: AtomicU64,
    events_dropped: AtomicU64,
    path: PathBuf,
    thread: Option<JoinHandle<Result<u64, LogError>>>,
}

/// The channel ids of one file.
struct Channels {
    cycle: u16,
    timing: Option<u16>,
    actuators: Option<u16>,
    environment: Option<u16>,
    tf: u16,
    events: u16,
}

/// The file's schemas and channels: the one-off `/octohil/run` and
/// `/octorotor`, and the per-cycle ones (`/octohil/timing` for a run that
/// measured timing, `/octohil/actuators` for a motor-level board).
fn add_channels(
    mcap: &mut McapFile,
    info: &RunInfo,
    topics: &mut BTreeMap<u16, &'static str>,
    mut tap: Option<&mut Box<dyn MessageTap>>,
) -> Result<(u16, u16, Channels), mcap::McapError> {
    let no_meta = BTreeMap::new();
    let mut channel = |topic: &'static str, schema: Schema| {
        let id = mcap.add_schema(schema.name, schema::SCHEMA_ENCODING, schema.data)?;
        let channel = mcap.add_channel(id, topic, schema::MESSAGE_ENCODING, &no_meta)?;
        topics.insert(channel, topic);
        if let Some(t) = tap.as_mut() {
            t.channel(topic, schema);
        }
        Ok::<u16, mcap::McapError>(channel)
    };
    let run = channel(topics::RUN, schemas::RUN_INFO)?;
    let scene = channel(topics::SCENE, schemas::scene_update())?;
    let channels = Channels {
        cycle: channel(topics::CYCLE, schemas::CYCLE)?,
        timing: if info.has_timing() {
            Some(channel(topics::TIMING, schemas::TIMING)?)
        } else {
            None
        },
        actuators: if info.motor_level {
            Some(channel(topics::ACTUATORS, schemas::ACTUATORS)?)
        } else {
            None
        },
        environment: if info.faults {
            Some(channel(topics::ENVIRONMENT, schemas::ENVIRONMENT)?)
        } else {
            None
        },
        tf: channel(topics::TF, schemas::frame_transforms())?,
        events: channel(topics::EVENTS, schemas::log())?,
    };
    Ok((run, scene, channels))
}

/// Whatever else wants each message as the log writes it (the live view):
/// told of each channel once, on the thread that creates the log, then
/// handed each message's encoded bytes on the writer thread. It must not
/// block: the writer's queue is behind it.
pub trait MessageTap: Send {
    /// A channel of the log: its topic and its schema (every channel's
    /// messages are [`schema::MESSAGE_ENCODING`]).
    fn channel(&mut self, topic: &'static str, schema: Schema);
    /// A message on `topic`, logged at `log_time_ns`, as the log has it.
    fn message(&mut self, topic: &'static str, log_time_ns: u64, data: &[u8]);
}

/// The file under the MCAP writer: what the writer writes is held here and
/// goes to the file only when the writer flushes, which it does after a
/// complete chunk with its message indexes, and at the end of the file. So
/// the file grows by whole records, each flush in one `write_all`.
struct RecordFile {
    /// `None` for a stream with no file ([`LogSink::stream`]): what the
    /// writer produces is let go at each flush.
    file: Option<File>,
    pending: Vec<u8>,
}

impl RecordFile {
    /// Over `file`, with room for a chunk and its indexes.
    fn new(file: Option<File>, capacity: usize) -> Self {
        Self {
            file,
            pending: Vec::with_capacity(capacity),
        }
    }
}

impl Write for RecordFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.pending.extend_from_slice(buf);
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        let Some(file) = self.file.as_mut() else {
            self.pending.clear();
            return Ok(());
        };
        if !self.pending.is_empty() {
            file.write_all(&self.pending)?;
            self.pending.clear();
        }
        file.flush()
    }
}

/// The MCAP writer over the log file.
type McapFile = mcap::Writer<mcap::write::NoSeek<RecordFile>>;

/// The messages written once, held until the run's first time is known
/// (see [`FileWriter::begin`]).
struct OneOffs {
    info: RunInfo,
    run: u16,
    scene: u16,
    /// Metadata records to write after them: one written earlier would
    /// close the first chunk with no message in it (see `begin`).
    metadata: Vec<mcap::records::Metadata>,
}

/// The writer thread's state.
struct FileWriter {
    mcap: McapFile,
    /// Not yet written: the one-off messages.
    one_offs: Option<OneOffs>,
    /// The log time of the latest message, for the attachments.
    last_log_time_ns: u64,
    /// Each channel's topic, by id.
    topics: BTreeMap<u16, &'static str>,
    tap: Option<Box<dyn MessageTap>>,
    channels: Channels,
    /// Free flight: no desired pose, no tracking errors.
    free_flight: bool,
    /// The per-cycle messages, refilled each cycle (no allocation).
    cycle_message: octohil::Cycle,
    actuators_message: octohil::Actuators,
    transforms: FrameTransforms,
    path: PathBuf,
    buf: Vec<u8>,
    flush_interval_ns: u64,
    last_flush_ns: Option<u64>,
}

impl FileWriter {
    fn mcap_error(&self, source: mcap::McapError) -> LogError {
        LogError::Mcap {
            path: self.path.clone(),
            error: source,
        }
    }

    fn write(
        &mut self,
        channel_id: u16,
        sequence: u64,
        log_time: u64,
        publish_time: u64,
        message: &impl prost::Message,
    ) -> Result<(), LogError> {
        schema::encode(message, &mut self.buf);
        self.write_encoded(channel_id, sequence, log_time, publish_time)
    }

    /// Writes the message already encoded in `buf` (and hands it to the tap).
    fn write_encoded(
        &mut self,
        channel_id: u16,
        sequence: u64,
        log_time: u64,
        publish_time: u64,
    ) -> Result<(), LogError> {
        let header = MessageHeader {
            channel_id,
            sequence: u32::try_from(sequence).unwrap_or(u32::MAX),
            log_time,
            publish_time,
        };
        self.mcap
            .write_to_known_channel(&header, &self.buf)
            .map_err(|e| LogError::Mcap {
                path: self.path.clone(),
                error: e,
            })?;
        if let (Some(tap), Some(topic)) = (self.tap.as_mut(), self.topics.get(&channel_id)) {
            tap.message(topic, log_time, &self.buf);
        }
        Ok(())
    }

    /// Writes the one-off messages, stamped at `time_ns` (cycle 0's
    /// scheduled release), and puts them on disk, if not done yet. A viewer
    /// sizes its timeline from the first message to the last, so a one-off
    /// at time 0 would stretch a 20-s run over 56 years.
    fn begin(&mut self, time_ns: u64) -> Result<(), LogError> {
        let Some(o) = self.one_offs.take() else {
            return Ok(());
        };
        self.write(
            o.run,
            0,
            time_ns,
            time_ns,
            &schema::run_info_message(&o.info),
        )?;
        let scene = foxglove::octorotor(o.info.arm_length_m, time_ns);
        self.write(o.scene, 0, time_ns, time_ns, &scene)?;
        self.mcap.flush().map_err(|e| self.mcap_error(e))?;
        for m in &o.metadata {
            self.mcap
                .write_metadata(m)
                .map_err(|e| self.mcap_error(e))?;
        }
        Ok(())
    }

    /// A metadata record: written now, or after the one-off messages when
    /// they are still to come (see [`OneOffs::metadata`]).
    fn metadata(&mut self, m: mcap::records::Metadata) -> Result<(), LogError> {
        match self.one_offs.as_mut() {
            Some(o) => o.metadata.push(m),
            None => self
                .mcap
                .write_metadata(&m)
                .map_err(|e| self.mcap_error(e))?,
        }
        Ok(())
    }

    fn cycle(&mut self, rec: &CycleLog) -> Result<(), LogError> {
        let (k, t, p) = (rec.cycle, rec.log_time_ns, rec.publish_time_ns);
        // Cycles come in order: the first is cycle 0's release, if no
        // `begin` said so earlier.
        self.begin(t)?;
        self.last_log_time_ns = t;
        let Channels {
            cycle, timing, tf, ..
        } = self.channels;
        schema::fill_cycle(&mut self.cycle_message, rec, self.free_flight);
        schema::encode(&self.cycle_message, &mut self.buf);
        self.write_encoded(cycle, k, t, p)?;
        if let Some(id) = timing {
            let m = schema::timing_message(k, &rec.timing, &rec.status);
            self.write(id, k, t, p, &m)?;
        }
        if let (Some(id), Some(a)) = (self.channels.actuators, &rec.actuators) {
            schema::fill_actuators(&mut self.actuators_message, k, a);
            schema::encode(&self.actuators_message, &mut self.buf);
            self.write_encoded(id, k, t, p)?;
        }
        if let (Some(id), Some(e)) = (self.channels.environment, &rec.environment) {
            let m = schema::environment_message(k, e);
            self.write(id, k, t, p, &m)?;
        }
        foxglove::set_poses(&mut self.transforms, t, &rec.vehicle, &rec.desired);
        schema::encode(&self.transforms, &mut self.buf);
        self.write_encoded(tf, k, t, p)?;
        // Close the chunk once a second of log time, so a kill loses little.
        match self.last_flush_ns {
            None => self.last_flush_ns = Some(t),
            Some(last) if t.saturating_sub(last) >= self.flush_interval_ns => {
                self.mcap.flush().map_err(|e| self.mcap_error(e))?;
                self.last_flush_ns = Some(t);
            }
            Some(_) => {}
        }
        Ok(())
    }

    fn event(&mut self, e: &EventLog) -> Result<(), LogError> {
        // Only a run that never started has an event before its first cycle.
        self.begin(e.log_time_ns)?;
        self.last_log_time_ns = self.last_log_time_ns.max(e.log_time_ns);
        let m = foxglove::log(e.log_time_ns, e.level, format!("{}: {}", e.kind, e.detail));
        let id = self.channels.events;
        self.write(id, e.cycle, e.log_time_ns, e.log_time_ns, &m)
    }

    fn finish(mut self, attachments: Vec<LogAttachment>) -> Result<(), LogError> {
        // A log with no cycle and no event still says what the run was.
        self.begin(self.last_log_time_ns)?;
        let end = self.last_log_time_ns;
        for a in attachments {
            self.mcap
                .attach(&mcap::Attachment {
                    log_time: end,
                    create_time: end,
                    name: a.name,
                    media_type: a.media_type,
                    data: Cow::Owned(a.data),
                })
                .map_err(|e| self.mcap_error(e))?;
        }
        self.mcap.finish().map_err(|e| self.mcap_error(e))?;
        Ok(())
    }
}

impl LogSink {
    /// Creates the file, writes what the run is and the drawing of the
    /// vehicle, and starts the writer thread. `metadata` goes into an MCAP
    /// metadata record named `octohil` (the resolved configuration, versions);
    /// more can follow with [`LogSink::add_metadata`].
    pub fn create(
        path: &Path,
        info: &RunInfo,
        metadata: BTreeMap<String, String>,
        options: &LogOptions,
    ) -> Result<Self, LogError> {
        Self::create_tapped(path, info, metadata, options, None)
    }

    /// [`Self::create`], with `tap` handed every message as it is written.
    pub fn create_tapped(
        path: &Path,
        info: &RunInfo,
        metadata: BTreeMap<String, String>,
        options: &LogOptions,
        tap: Option<Box<dyn MessageTap>>,
    ) -> Result<Self, LogError> {
        let io_error = |error| LogError::Io {
            path: path.to_path_buf(),
            error,
        };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(io_error)?;
        }
        let file = File::create(path).map_err(io_error)?;
        Self::start(path, Some(file), info, metadata, options, tap)
    }

    /// The messages of a log handed to `tap` alone, with no file: for a
    /// live view of what is not logged (`octohil board --live`). Every
    /// message is encoded as a log's is; the chunks are let go uncompressed.
    pub fn stream(
        info: &RunInfo,
        options: &LogOptions,
        tap: Box<dyn MessageTap>,
    ) -> Result<Self, LogError> {
        let options = LogOptions {
            compression: Compression::None,
            ..*options
        };
        let path = Path::new("(live view)");
        Self::start(path, None, info, BTreeMap::new(), &options, Some(tap))
    }

    /// The writer over `file` (none: a stream), started.
    fn start(
        path: &Path,
        file: Option<File>,
        info: &RunInfo,
        metadata: BTreeMap<String, String>,
        options: &LogOptions,
        mut tap: Option<Box<dyn MessageTap>>,
    ) -> Result<Self, LogError> {
        let io_error = |error| LogError::Io {
            path: path.to_path_buf(),
            error,
        };
        let mcap_err = |error| LogError::Mcap {
            path: path.to_path_buf(),
            error,
        };
        let mut mcap = mcap::WriteOptions::new()
            .compression(options.compression.mcap())
            .chunk_size(Some(options.chunk_size))
            // Compress on the writer thread itself: no pool of threads
            // competing with the cycle threads for the CPUs.
            .compression_threads(0)
            .compression_level(ZSTD_LEVEL)
            // Each chunk built in memory and written whole (see the module
            // docs, "Crash safety").
            .disable_seeking(true)
            .profile("")
            .library(concat!("octohil-logs ", env!("CARGO_PKG_VERSION")))
            .create(mcap::write::NoSeek::new(RecordFile::new(
                file,
                // A compressed chunk and its indexes: well under the
                // chunk's own size, which the buffer grows past if need be.
                usize::try_from(options.chunk_size).unwrap_or(4 << 20),
            )))
            .map_err(mcap_err)?;
        let mut topics = BTreeMap::new();
        let (run, scene, channels) =
            add_channels(&mut mcap, info, &mut topics, tap.as_mut()).map_err(mcap_err)?;
        // Nothing goes to disk before the run's first time: the schemas and
        // channels sit in the first chunk, and a chunk flushed with no
        // message in it is indexed at time 0, which a viewer reads as the
        // start of the log. `begin` writes the one-offs into that chunk and
        // flushes it (a run killed before then leaves an empty file).
        let file = FileWriter {
            mcap,
            one_offs: Some(OneOffs {
                info: info.clone(),
                run,
                scene,
                metadata: vec![mcap::records::Metadata {
                    name: "octohil".to_string(),
                    metadata,
                }],
            }),
            last_log_time_ns: 0,
            free_flight: info.scenario == "free",
            cycle_message: octohil::Cycle::default(),
            actuators_message: octohil::Actuators::default(),
            transforms: foxglove::transforms(info.scenario != "free"),
            topics,
            tap,
            channels,
            path: path.to_path_buf(),
            buf: Vec::with_capacity(4096),
            flush_interval_ns: options.flush_interval_ns.max(1),
            last_flush_ns: None,
        };

        let queue = Arc::new(ArrayQueue::<CycleLog>::new(options.queue_capacity.max(1)));
        let events = Arc::new(ArrayQueue::<EventLog>::new(EVENT_QUEUE_CAPACITY));
        let (control, control_rx) = crossbeam::channel::unbounded();
        let thread = {
            let (queue, events) = (Arc::clone(&queue), Arc::clone(&events));
            std::thread::Builder::new()
                .name("mcap-writer".to_string())
                .spawn(move || writer_loop(file, &queue, &events, &control_rx))
                .map_err(io_error)?
        };
        Ok(Self {
            queue,
            events,
            control,
            dropped: AtomicU64::new(0),
            events_dropped: AtomicU64::new(0),
            path: path.to_path_buf(),
            thread: Some(thread),
        })
    }

    /// Hands a record to the logger without waiting; false (and counted)
    /// when the queue is full. For the real-time cycle thread.
    #[inline]
    pub fn push(&self, record: &CycleLog) -> bool {
        offer(&self.queue, &self.dropped, *record)
    }

    /// Hands a record to the logger, waiting for room: for loops that run
    /// against no clock (`sim`, `run --afap`), where nothing may be lost.
    pub fn push_waiting(&self, record: &CycleLog) {
        let mut r = *record;
        while let Err(back) = self.queue.push(r) {
            r = back;
            std::thread::yield_now();
        }
    }

    /// Hands an event to the logger without waiting; false (and counted)
    /// when its queue is full.
    #[inline]
    pub fn push_event(&self, event: &EventLog) -> bool {
        offer(&self.events, &self.events_dropped, *event)
    }

    /// Adds a metadata record (it allocates: not for the cycle loop).
    pub fn add_metadata(&self, name: &str, metadata: BTreeMap<String, String>) {
        // The writer thread ends only after `finish`, so the send succeeds.
        let _ = self
            .control
            .send(Control::Metadata(name.to_string(), metadata));
    }

    /// Cycle 0's scheduled release, once the run has fixed it: the one-off
    /// messages (what the run is, the drawing) are stamped with it. Without
    /// this they take the first cycle's (or, in a run that never started,
    /// the first event's) log time.
    pub fn begin(&self, start_unix_ns: u64) {
        // The writer thread ends only after `finish`, so the send succeeds.
        let _ = self.control.send(Control::Begin(start_unix_ns));
    }

    /// The file.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes the remaining records, the attachments, the summary and the
    /// indexes, and closes the file.
    pub fn finish(mut self, attachments: Vec<LogAttachment>) -> Result<LogStats, LogError> {
        let _ = self.control.send(Control::Finish(attachments));
        let written = match self.thread.take().map(JoinHandle::join) {
            Some(Ok(result)) => result?,
            _ => return Err(LogError::Thread(self.path.clone())),
        };
        let bytes = std::fs::metadata(&self.path).map_or(0, |m| m.len());
        Ok(LogStats {
            records: written,
            dropped: self.dropped.load(Ordering::Relaxed),
            events_dropped: self.events_dropped.load(Ordering::Relaxed),
            bytes,
        })
    }
}

/// `item` into `queue` without waiting; false, and counted in `dropped`,
/// when the queue is full.
#[inline]
fn offer<T>(queue: &ArrayQueue<T>, dropped: &AtomicU64, item: T) -> bool {
    if queue.push(item).is_ok() {
        true
    } else {
        dropped.fetch_add(1, Ordering::Relaxed);
        false
    }
}

/// The writer thread: records until told to finish, then the rest.
///
/// An event is written after the records of the cycles up to its own that
/// are queued with it, so the file is in time order and a file cut short
/// holds no event later than its last cycle.
fn writer_loop(
    mut file: FileWriter,
    queue: &ArrayQueue<CycleLog>,
    events: &ArrayQueue<EventLog>,
    control: &Receiver<Control>,
) -> Result<u64, LogError> {
    let mut written = 0u64;
    let mut finish: Option<Vec<LogAttachment>> = None;
    let mut pending: VecDeque<EventLog> = VecDeque::with_capacity(EVENT_QUEUE_CAPACITY);
    loop {
        while let Ok(c) = control.try_recv() {
            match c {
                Control::Metadata(name, metadata) => {
                    file.metadata(mcap::records::Metadata { name, metadata })?;
                }
                Control::Begin(t) => file.begin(t)?,
                Control::Finish(a) => finish = Some(a),
            }
        }
        let mut idle = true;
        while let Some(e) = events.pop() {
            pending.push_back(e);
            idle = false;
        }
        // A bounded batch, so events and control are not starved.
        let mut cycles = 0;
        for _ in 0..1024 {
            let Some(rec) = queue.pop() else { break };
            while pending.front().is_some_and(|e| e.cycle < rec.cycle) {
                if let Some(e) = pending.pop_front() {
                    file.event(&e)?;
                }
            }
            file.cycle(&rec)?;
            written += 1;
            cycles += 1;
        }
        // No cycle record is queued behind the events that are left.
        if cycles == 0 {
            while let Some(e) = pending.pop_front() {
                file.event(&e)?;
            }
        }
        if idle && cycles == 0 {
            if finish.is_some() {
                break;
            }
            std::thread::sleep(std::time::Duration::from_micros(500));
        }
    }
    file.finish(finish.unwrap_or_default())?;
    Ok(written)
}

impl Drop for LogSink {
    fn drop(&mut self) {
        // A sink dropped without `finish` (an error path): still close the
        // file properly, with what was queued.
        if let Some(t) = self.thread.take() {
            let _ = self.control.send(Control::Finish(Vec::new()));
            let _ = t.join();
        }
    }
}
