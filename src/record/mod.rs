//! MCAP recording of a node session: ROS 2 profile, `ros2msg` schemas (the `.msg` text with its
//! dependencies), `cdr` messages, zstd chunks.
//!
//! A [`Recorder`] writes `DIR/STEM_NNNN.mcap.part` and renames it to `DIR/STEM_NNNN.mcap` when
//! the file is finished (on [`Recorder::finish`] or when it rotates by size or duration), so a
//! file without `.part` is always complete. Chunks are closed and written out at least every
//! flush interval (default 1 s) as long as the owner calls [`Recorder::flush_if_due`] that
//! often (every write does too): a process killed with SIGKILL leaves a `.part` file that is
//! readable up to the last flush, and [`recover`] turns it into a valid file.
//! [`info`] summarises a file, complete or damaged.

pub mod scene;
mod writer;

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::fs::{self, File};
use std::io;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use mcap::read::{ChannelAccumulator, ChunkReader, LinearReader};
use mcap::records::Record;
use mcap::{McapError, Message};

use crate::config::check_zstd;
use crate::msgs::RosMessage;
use crate::validate::ParamError;
use writer::{Header, McapWriter, WriterOptions};

/// Why recording, reading or recovering failed.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// A file or directory could not be created, written, read or renamed.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The I/O error.
        source: io::Error,
    },
    /// The MCAP library refused a record.
    #[error("MCAP: {0}")]
    Mcap(#[from] McapError),
    /// The file does not start like an MCAP file.
    #[error("{path} is not an MCAP file: {reason}")]
    NotMcap {
        /// The file read.
        path: PathBuf,
        /// What the reader found.
        reason: String,
    },
    /// A bad recorder setting.
    #[error(transparent)]
    Config(#[from] ParamError),
}

fn io_err(path: &Path) -> impl FnOnce(io::Error) -> RecordError + '_ {
    move |source| RecordError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Where and how a [`Recorder`] writes.
#[derive(Debug, Clone, PartialEq)]
pub struct RecorderConfig {
    /// Directory of the files (created if missing).
    pub dir: PathBuf,
    /// File name stem: files are `STEM_0000.mcap`, `STEM_0001.mcap`, … Letters, digits, `-`,
    /// `_` and `.` only.
    pub stem: String,
    /// Longest time an unflushed chunk stays in memory, > 0 (default 1 s).
    pub flush_interval: Duration,
    /// Start a new file once this many bytes are on disk (≥ 4096); `None`: no size limit.
    /// Checked before each message, counting the messages not yet written out at the
    /// compression ratio seen so far, so a file ends within about a chunk of the limit (chunks
    /// are at most 1 MiB and a quarter of the limit, before compression). A file holds at
    /// least one message, so with limits below the size of the declarations (≈ 10 kB for the
    /// node's topics) every file holds one.
    pub max_file_bytes: Option<u64>,
    /// Start a new file after this long (> 0); `None`: no time limit.
    pub max_file_duration: Option<Duration>,
    /// zstd level of the chunks, in [-10, 19] other than 0 (default [`DEFAULT_ZSTD_LEVEL`]);
    /// negative levels are zstd's fast levels. Higher levels make smaller files and cost more
    /// time.
    pub zstd_level: i32,
    /// Threads compressing chunks while the writing thread fills the next ones, in [0, 8]
    /// (default [`DEFAULT_ZSTD_THREADS`]); 0 compresses in the thread that writes the
    /// messages.
    pub zstd_threads: u32,
}

pub use crate::config::{DEFAULT_ZSTD_LEVEL, DEFAULT_ZSTD_THREADS};

/// Uncompressed size at which a chunk is closed (and a quarter of `max_file_bytes` at most).
const CHUNK_BYTES: usize = 1 << 20;

/// The `library` string in each file's header.
const LIBRARY: &str = concat!("polypack ", env!("CARGO_PKG_VERSION"));

impl RecorderConfig {
    /// Files `dir/stem_NNNN.mcap`, flushed every second, no rotation.
    pub fn new(dir: impl Into<PathBuf>, stem: impl Into<String>) -> Self {
        Self {
            dir: dir.into(),
            stem: stem.into(),
            flush_interval: Duration::from_secs(1),
            max_file_bytes: None,
            max_file_duration: None,
            zstd_level: DEFAULT_ZSTD_LEVEL,
            zstd_threads: DEFAULT_ZSTD_THREADS,
        }
    }

    fn validate(&self) -> Result<(), ParamError> {
        let stem_ok = !self.stem.is_empty()
            && !self.stem.starts_with('.')
            && self
                .stem
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'));
        if !stem_ok {
            return Err(ParamError::new(
                "stem",
                &self.stem,
                "a non-empty name of letters, digits, '-', '_', '.' not starting with '.'",
            ));
        }
        if self.flush_interval.is_zero() {
            return Err(ParamError::new("flush_interval", "0 s", "> 0 s"));
        }
        if let Some(b) = self.max_file_bytes.filter(|&b| b < 4096) {
            return Err(ParamError::new("max_file_bytes", b, ">= 4096"));
        }
        check_zstd("", self.zstd_level, self.zstd_threads)?;
        if let Some(d) = self.max_file_duration.filter(|d| d.is_zero()) {
            return Err(ParamError::new(
                "max_file_duration",
                format!("{d:?}"),
                "> 0 s",
            ));
        }
        Ok(())
    }
}

/// A topic registered with [`Recorder::add_topic`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TopicId(usize);

#[derive(Debug)]
struct Topic {
    name: String,
    schema_name: String,
    schema_text: String,
}

struct OpenFile {
    writer: McapWriter,
    part: PathBuf,
    path: PathBuf,
    channels: Vec<u16>,
    sequences: Vec<u32>,
    opened: Instant,
    last_flush: Instant,
}

/// Writes the messages of a session to rotating MCAP files (see the [module](self) docs).
pub struct Recorder {
    config: RecorderConfig,
    topics: Vec<Topic>,
    file: OpenFile,
    next_index: u32,
    done: Vec<PathBuf>,
    buf: Vec<u8>,
    /// Uncompressed bytes of the chunks of the finished files, and their bytes on disk.
    written: (u64, u64),
}

impl Recorder {
    /// Checks the configuration, creates the directory and opens the first file.
    pub fn create(config: RecorderConfig) -> Result<Self, RecordError> {
        config.validate()?;
        fs::create_dir_all(&config.dir).map_err(io_err(&config.dir))?;
        let file = open(&config, &[], 0)?;
        Ok(Self {
            config,
            topics: Vec::new(),
            file,
            next_index: 1,
            done: Vec::new(),
            buf: Vec::new(),
            written: (0, 0),
        })
    }

    /// Declares a topic carrying messages of type `M` (schema `M::ROS_TYPE_NAME`).
    pub fn add_topic_for<M: RosMessage>(&mut self, topic: &str) -> Result<TopicId, RecordError> {
        self.add_topic(topic, M::ROS_TYPE_NAME, M::MSG_DEFINITION)
    }

    /// Declares a topic with a `ros2msg` schema given by name (`pkg/msg/Type`) and text; every
    /// file of the session declares it.
    pub fn add_topic(
        &mut self,
        topic: &str,
        schema_name: &str,
        schema_text: &str,
    ) -> Result<TopicId, RecordError> {
        self.topics.push(Topic {
            name: topic.to_string(),
            schema_name: schema_name.to_string(),
            schema_text: schema_text.to_string(),
        });
        let id = self.topics.len() - 1;
        let ch =
            declare(&mut self.file.writer, &self.topics[id]).map_err(io_err(&self.file.part))?;
        self.file.channels.push(ch);
        self.file.sequences.push(0);
        Ok(TopicId(id))
    }

    /// Records `msg` on `topic`, logged at `log_time_ns` (ns since the Unix epoch).
    pub fn write<M: RosMessage>(
        &mut self,
        topic: TopicId,
        log_time_ns: u64,
        msg: &M,
    ) -> Result<(), RecordError> {
        let mut buf = std::mem::take(&mut self.buf);
        msg.encode_into(&mut buf);
        let r = self.write_cdr(topic, log_time_ns, log_time_ns, &buf);
        self.buf = buf;
        r
    }

    /// Records an already encoded CDR payload (header included) on `topic`.
    pub fn write_cdr(
        &mut self,
        topic: TopicId,
        log_time_ns: u64,
        publish_time_ns: u64,
        cdr: &[u8],
    ) -> Result<(), RecordError> {
        let header = self.next_message(topic, log_time_ns, publish_time_ns)?;
        let f = &mut self.file;
        f.writer.write(header, cdr).map_err(io_err(&f.part))?;
        self.flush_if_due()
    }

    /// Records on `topic` the message that `make` builds, logged at `log_time_ns`; `make`
    /// runs, and the message is encoded, when its chunk is compressed (on a compression thread
    /// if there is one). `size` estimates the encoded size in bytes.
    pub fn write_later<M: RosMessage>(
        &mut self,
        topic: TopicId,
        log_time_ns: u64,
        size: usize,
        make: impl FnOnce() -> M + Send + 'static,
    ) -> Result<(), RecordError> {
        let header = self.next_message(topic, log_time_ns, log_time_ns)?;
        let f = &mut self.file;
        let encode = Box::new(move |buf: &mut Vec<u8>| make().append_encoded(buf));
        f.writer
            .write_later(header, size, encode)
            .map_err(io_err(&f.part))?;
        self.flush_if_due()
    }

    /// Rotates the file if due and returns the header of the next message on `topic`.
    fn next_message(
        &mut self,
        topic: TopicId,
        log_time: u64,
        publish_time: u64,
    ) -> Result<Header, RecordError> {
        self.rotate_if_due()?;
        let f = &mut self.file;
        let sequence = f.sequences[topic.0];
        f.sequences[topic.0] = sequence.wrapping_add(1);
        Ok(Header {
            channel: f.channels[topic.0],
            sequence,
            log_time,
            publish_time,
        })
    }

    /// Writes out the open chunk if the flush interval has passed since the last flush. Call
    /// it at least every flush interval while no messages arrive.
    pub fn flush_if_due(&mut self) -> Result<(), RecordError> {
        if self.file.last_flush.elapsed() >= self.config.flush_interval {
            self.flush()?;
        }
        Ok(())
    }

    /// Writes out the open chunk now.
    pub fn flush(&mut self) -> Result<(), RecordError> {
        let f = &mut self.file;
        f.writer.flush().map_err(io_err(&f.part))?;
        f.last_flush = Instant::now();
        Ok(())
    }

    /// The file being written (its final name, without `.part`).
    pub fn current_path(&self) -> &Path {
        &self.file.path
    }

    /// Finishes the open file and returns every file of the session, oldest first.
    pub fn finish(self) -> Result<Vec<PathBuf>, RecordError> {
        let mut done = self.done;
        done.push(close(self.file)?.0);
        Ok(done)
    }

    /// Bytes on disk per uncompressed byte of the chunks written in this session, if any.
    fn ratio(&self) -> Option<f64> {
        let (raw, packed) = self.file.writer.written();
        let (raw, packed) = (raw + self.written.0, packed + self.written.1);
        (raw > 0).then(|| packed as f64 / raw as f64)
    }

    /// Whether the open file has reached `max_file_bytes`, counting the messages not yet
    /// written out at the session's compression ratio (learnt, the first time, by writing
    /// them out).
    fn full(&mut self) -> Result<bool, RecordError> {
        let Some(max) = self.config.max_file_bytes else {
            return Ok(false);
        };
        let ratio = match self.ratio() {
            Some(r) => r,
            None if self.file.writer.len_estimate(1.0) >= max => {
                self.flush()?;
                self.ratio().unwrap_or(1.0)
            }
            None => return Ok(false),
        };
        Ok(self.file.writer.len_estimate(ratio) >= max)
    }

    fn rotate_if_due(&mut self) -> Result<(), RecordError> {
        // A file holds at least one message, however small the limits.
        if !self.file.sequences.iter().any(|&n| n > 0) {
            return Ok(());
        }
        let by_time = self
            .config
            .max_file_duration
            .is_some_and(|max| self.file.opened.elapsed() >= max);
        if by_time || self.full()? {
            let next = open(&self.config, &self.topics, self.next_index)?;
            self.next_index += 1;
            let old = std::mem::replace(&mut self.file, next);
            let (path, (raw, packed)) = close(old)?;
            self.written = (self.written.0 + raw, self.written.1 + packed);
            self.done.push(path);
        }
        Ok(())
    }
}

/// Creates `STEM_index.mcap.part` and declares every topic in it.
fn open(config: &RecorderConfig, topics: &[Topic], index: u32) -> Result<OpenFile, RecordError> {
    let name = format!("{}_{index:04}.mcap", config.stem);
    let path = config.dir.join(&name);
    let part = config.dir.join(format!("{name}.part"));
    if path.exists() {
        return Err(RecordError::Io {
            path,
            source: io::ErrorKind::AlreadyExists.into(),
        });
    }
    let file = File::options()
        .write(true)
        .create_new(true)
        .open(&part)
        .map_err(io_err(&part))?;
    let options = WriterOptions {
        zstd_level: config.zstd_level,
        threads: config.zstd_threads,
        chunk_bytes: config
            .max_file_bytes
            .map_or(CHUNK_BYTES, |m| (m / 4).min(CHUNK_BYTES as u64) as usize),
    };
    let mut writer = McapWriter::create(file, "ros2", LIBRARY, options).map_err(io_err(&part))?;
    let mut channels = Vec::with_capacity(topics.len());
    for t in topics {
        channels.push(declare(&mut writer, t).map_err(io_err(&part))?);
    }
    tracing::debug!(file = %part.display(), "recording");
    let now = Instant::now();
    Ok(OpenFile {
        writer,
        part,
        path,
        sequences: vec![0; channels.len()],
        channels,
        opened: now,
        last_flush: now,
    })
}

fn declare(writer: &mut McapWriter, t: &Topic) -> io::Result<u16> {
    let schema = writer.add_schema(&t.schema_name, "ros2msg", t.schema_text.as_bytes())?;
    writer.add_channel(schema, &t.name, "cdr", &BTreeMap::new())
}

/// Finishes a file, syncs it and renames it to its final name.
/// Also returns the uncompressed bytes of its chunks and their bytes on disk.
fn close(mut f: OpenFile) -> Result<(PathBuf, (u64, u64)), RecordError> {
    f.writer.flush().map_err(io_err(&f.part))?;
    let written = f.writer.written();
    let file = f.writer.finish().map_err(io_err(&f.part))?;
    file.sync_all().map_err(io_err(&f.part))?;
    fs::rename(&f.part, &f.path).map_err(io_err(&f.path))?;
    tracing::info!(file = %f.path.display(), "recording finished");
    Ok((f.path, written))
}

/// One topic of a recording.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct TopicInfo {
    /// Topic name, e.g. `/polypack/particles`.
    pub topic: String,
    /// Schema name, e.g. `polypack_msgs/msg/ParticleBatch` (empty if none).
    pub schema_name: String,
    /// Message encoding, `cdr` for this crate's files.
    pub message_encoding: String,
    /// Messages read on this topic.
    pub count: u64,
}

/// What [`info`] read from a file.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct BagInfo {
    /// Topics that hold at least one message, by name.
    pub topics: Vec<TopicInfo>,
    /// Messages read in all.
    pub messages: u64,
    /// Log time of the earliest message, ns since the Unix epoch.
    pub start_ns: Option<u64>,
    /// Log time of the latest message, ns since the Unix epoch.
    pub end_ns: Option<u64>,
    /// Why reading stopped before the end of a complete file (`None`: the file is complete).
    pub damage: Option<String>,
}

impl BagInfo {
    /// Time between the earliest and the latest message.
    pub fn duration(&self) -> Duration {
        match (self.start_ns, self.end_ns) {
            (Some(a), Some(b)) => Duration::from_nanos(b.saturating_sub(a)),
            _ => Duration::ZERO,
        }
    }
}

fn read_all(path: &Path) -> Result<Vec<u8>, RecordError> {
    fs::read(path).map_err(io_err(path))
}

/// Calls `each` for every message of `bytes` (the contents of `path`) in file order, up to
/// the end of the data section or the first damage, and returns what the damage was. A chunk
/// counts only when all of it decompresses and its CRC matches, so no message of a damaged
/// chunk is passed on.
fn scan(
    path: &Path,
    bytes: &[u8],
    mut each: impl FnMut(Message<'_>) -> Result<(), RecordError>,
) -> Result<Option<String>, RecordError> {
    let not_mcap = |reason: String| RecordError::NotMcap {
        path: path.to_path_buf(),
        reason,
    };
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(not_mcap("no MCAP magic at the start".to_string()));
    }
    let mut channels = ChannelAccumulator::default();
    for record in LinearReader::new(bytes).map_err(|e| not_mcap(e.to_string()))? {
        let record = match record {
            Ok(r) => r,
            Err(e) => return Ok(Some(e.to_string())),
        };
        match record {
            Record::Chunk { header, data } => {
                let inner: Result<Vec<Record<'_>>, McapError> =
                    ChunkReader::new(header, &data).and_then(Iterator::collect);
                let inner = match inner {
                    Ok(v) => v,
                    Err(e) => return Ok(Some(e.to_string())),
                };
                for r in inner {
                    if let Some(damage) = take(&mut channels, r, &mut each)? {
                        return Ok(Some(damage));
                    }
                }
            }
            // The summary section only repeats what the data section declared.
            Record::DataEnd(_) => return Ok(None),
            r => {
                if let Some(damage) = take(&mut channels, r, &mut each)? {
                    return Ok(Some(damage));
                }
            }
        }
    }
    Ok(Some("the file ends before its data end record".to_string()))
}

/// Handles one data record for [`scan`]; returns the damage if the record is inconsistent.
fn take(
    channels: &mut ChannelAccumulator<'static>,
    record: Record<'_>,
    each: &mut impl FnMut(Message<'_>) -> Result<(), RecordError>,
) -> Result<Option<String>, RecordError> {
    let bad = match record {
        Record::Schema { header, data } => channels
            .add_schema(header, Cow::Owned(data.into_owned()))
            .err(),
        Record::Channel(c) => channels.add_channel(c).err(),
        Record::Message { header, data } => match channels.get(header.channel_id) {
            Some(channel) => {
                each(Message {
                    channel,
                    sequence: header.sequence,
                    log_time: header.log_time,
                    publish_time: header.publish_time,
                    data,
                })?;
                None
            }
            None => Some(McapError::UnknownChannel(
                header.sequence,
                header.channel_id,
            )),
        },
        _ => None,
    };
    Ok(bad.map(|e| e.to_string()))
}

/// Reads every message of `path` up to its end or its first damage and summarises them.
pub fn info(path: &Path) -> Result<BagInfo, RecordError> {
    let bytes = read_all(path)?;
    let mut topics: BTreeMap<String, TopicInfo> = BTreeMap::new();
    let mut out = BagInfo {
        topics: Vec::new(),
        messages: 0,
        start_ns: None,
        end_ns: None,
        damage: None,
    };
    out.damage = scan(path, &bytes, |m| {
        out.messages += 1;
        out.start_ns = Some(out.start_ns.map_or(m.log_time, |t| t.min(m.log_time)));
        out.end_ns = Some(out.end_ns.map_or(m.log_time, |t| t.max(m.log_time)));
        topics
            .entry(m.channel.topic.clone())
            .or_insert_with(|| TopicInfo {
                topic: m.channel.topic.clone(),
                schema_name: m
                    .channel
                    .schema
                    .as_ref()
                    .map_or_else(String::new, |s| s.name.clone()),
                message_encoding: m.channel.message_encoding.clone(),
                count: 0,
            })
            .count += 1;
        Ok(())
    })?;
    out.topics = topics.into_values().collect();
    Ok(out)
}

/// What [`recover`] kept.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Recovered {
    /// Messages copied to the output.
    pub messages: u64,
    /// Why reading the input stopped (`None`: it was complete).
    pub damage: Option<String>,
}

/// Copies messages into another file, declaring each schema and channel on first use.
struct Rewrite {
    writer: McapWriter,
    /// Schema ids: input file's → output file's.
    schemas: BTreeMap<u16, u16>,
    /// Channel ids: input file's → output file's.
    channels: BTreeMap<u16, u16>,
}

impl Rewrite {
    /// This file's id of the input's schema `s` (0: none), declared on first use.
    fn schema(&mut self, s: Option<&mcap::Schema<'_>>) -> io::Result<u16> {
        let Some(s) = s else {
            return Ok(0);
        };
        if let Some(&id) = self.schemas.get(&s.id) {
            return Ok(id);
        }
        let id = self.writer.add_schema(&s.name, &s.encoding, &s.data)?;
        self.schemas.insert(s.id, id);
        Ok(id)
    }

    /// This file's id of the input's channel `c`, declared (with its schema) on first use.
    fn channel(&mut self, c: &mcap::Channel<'_>) -> io::Result<u16> {
        if let Some(&id) = self.channels.get(&c.id) {
            return Ok(id);
        }
        let schema = self.schema(c.schema.as_deref())?;
        let id = self
            .writer
            .add_channel(schema, &c.topic, &c.message_encoding, &c.metadata)?;
        self.channels.insert(c.id, id);
        Ok(id)
    }

    fn message(&mut self, m: &Message<'_>) -> io::Result<()> {
        let channel = self.channel(&m.channel)?;
        let header = Header {
            channel,
            sequence: m.sequence,
            log_time: m.log_time,
            publish_time: m.publish_time,
        };
        self.writer.write(header, &m.data)
    }
}

/// Rewrites `input` (e.g. the `.part` file of a killed recording, or a truncated copy) into
/// a valid MCAP file `output`: every message up to the first damage (a truncated or corrupt
/// record or chunk), in order, with its channel and schema. `output` is written to a
/// temporary name beside it and renamed when complete.
pub fn recover(input: &Path, output: &Path) -> Result<Recovered, RecordError> {
    let bytes = read_all(input)?;
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(RecordError::NotMcap {
            path: input.to_path_buf(),
            reason: "no MCAP magic at the start".to_string(),
        });
    }
    let dir = match output.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let tmp = tempfile::NamedTempFile::new_in(dir).map_err(io_err(dir))?;
    let file = tmp.reopen().map_err(io_err(tmp.path()))?;
    let options = WriterOptions {
        zstd_level: DEFAULT_ZSTD_LEVEL,
        threads: 0,
        chunk_bytes: CHUNK_BYTES,
    };
    let writer = McapWriter::create(file, "ros2", LIBRARY, options).map_err(io_err(tmp.path()))?;
    let mut copy = Rewrite {
        writer,
        schemas: BTreeMap::new(),
        channels: BTreeMap::new(),
    };
    let mut messages = 0;
    let damage = scan(input, &bytes, |m| {
        copy.message(&m).map_err(io_err(tmp.path()))?;
        messages += 1;
        Ok(())
    })?;
    let out = Recovered { messages, damage };
    copy.writer
        .finish()
        .map_err(io_err(tmp.path()))?
        .sync_all()
        .map_err(io_err(tmp.path()))?;
    tmp.persist(output).map_err(|e| RecordError::Io {
        path: output.to_path_buf(),
        source: e.error,
    })?;
    if let Some(d) = &out.damage {
        tracing::warn!(input = %input.display(), kept = out.messages, damage = %d, "recovered");
    }
    Ok(out)
}
