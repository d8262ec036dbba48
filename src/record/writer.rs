//! The MCAP file format written by the recorder: header, schemas and channels in the data
//! section, zstd chunks of messages each followed by its message indexes, data end, then a
//! summary (schemas, channels, statistics, chunk indexes, summary offsets) and the footer, as
//! the MCAP specification (format version 0) lays them out.
//!
//! Chunks are compressed on worker threads while the writing thread fills the next one, and
//! written out in order; [`McapWriter::flush`] waits for every chunk handed over so far, so
//! after it returns the file on disk is readable up to that point. A message's payload can
//! also be handed over as a function that encodes it ([`McapWriter::write_later`]), which then
//! runs on the worker that compresses its chunk.

use std::collections::{BTreeMap, VecDeque};
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::panic::{self, AssertUnwindSafe};
use std::sync::mpsc;
use std::thread::JoinHandle;

/// Opcodes of the records this writer emits.
mod op {
    pub const HEADER: u8 = 0x01;
    pub const FOOTER: u8 = 0x02;
    pub const SCHEMA: u8 = 0x03;
    pub const CHANNEL: u8 = 0x04;
    pub const MESSAGE: u8 = 0x05;
    pub const CHUNK: u8 = 0x06;
    pub const MESSAGE_INDEX: u8 = 0x07;
    pub const CHUNK_INDEX: u8 = 0x08;
    pub const STATISTICS: u8 = 0x0B;
    pub const SUMMARY_OFFSET: u8 = 0x0E;
    pub const DATA_END: u8 = 0x0F;
}

/// Bytes of a message record before its payload: opcode, length, channel, sequence, two times.
const MESSAGE_HEAD: usize = 1 + 8 + 2 + 4 + 8 + 8;

/// How an [`McapWriter`] compresses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WriterOptions {
    /// zstd level of the chunks (negative: zstd's fast levels).
    pub zstd_level: i32,
    /// Threads compressing chunks beside the writing thread (0: compress in it).
    pub threads: u32,
    /// A chunk is closed once its uncompressed records reach this many bytes.
    pub chunk_bytes: usize,
}

fn put_u16(b: &mut Vec<u8>, v: u16) {
    b.extend_from_slice(&v.to_le_bytes());
}

fn put_u32(b: &mut Vec<u8>, v: u32) {
    b.extend_from_slice(&v.to_le_bytes());
}

fn put_u64(b: &mut Vec<u8>, v: u64) {
    b.extend_from_slice(&v.to_le_bytes());
}

fn put_len32(b: &mut Vec<u8>, len: usize) -> io::Result<()> {
    let len = u32::try_from(len)
        .map_err(|_| io::Error::new(io::ErrorKind::InvalidInput, "MCAP field over 4 GiB"))?;
    put_u32(b, len);
    Ok(())
}

fn put_str(b: &mut Vec<u8>, s: &str) -> io::Result<()> {
    put_len32(b, s.len())?;
    b.extend_from_slice(s.as_bytes());
    Ok(())
}

/// Appends record `opcode` whose content `body` writes.
fn put_record(
    b: &mut Vec<u8>,
    opcode: u8,
    body: impl FnOnce(&mut Vec<u8>) -> io::Result<()>,
) -> io::Result<()> {
    b.push(opcode);
    let at = b.len();
    put_u64(b, 0);
    body(b)?;
    let len = (b.len() - at - 8) as u64;
    b[at..at + 8].copy_from_slice(&len.to_le_bytes());
    Ok(())
}

/// Appends a message's payload to the buffer it is given.
pub type Encode = Box<dyn FnOnce(&mut Vec<u8>) + Send>;

/// Where a message's payload comes from.
enum Payload {
    /// These bytes of the chunk's `bytes`.
    Bytes(std::ops::Range<usize>),
    /// Encoded when the chunk is.
    Later(Encode),
}

/// The fields of a message record before its payload.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Header {
    /// The channel (from [`McapWriter::add_channel`]).
    pub channel: u16,
    /// Sequence number of the message on its channel.
    pub sequence: u32,
    /// When it was logged, ns since the Unix epoch.
    pub log_time: u64,
    /// When it was published, ns since the Unix epoch.
    pub publish_time: u64,
}

/// One message of a chunk being filled.
struct Pending {
    header: Header,
    payload: Payload,
}

/// A chunk being filled: its messages (payloads given as bytes are copied into `bytes`), their
/// time bounds and an estimate of the records' uncompressed size.
#[derive(Default)]
struct OpenChunk {
    messages: Vec<Pending>,
    bytes: Vec<u8>,
    bounds: Option<(u64, u64)>,
    size: usize,
}

/// A compressed chunk ready to be written: the chunk record's fields and its message index
/// records (offsets relative to the chunk's uncompressed records).
struct Encoded {
    /// The chunk's payload buffer, emptied, for reuse.
    bytes: Vec<u8>,
    bounds: (u64, u64),
    uncompressed: Vec<u8>,
    crc: u32,
    compressed: Vec<u8>,
    /// Message index records, one per channel in id order, with each one's offset in it.
    indexes: Vec<u8>,
    index_offsets: Vec<(u16, u64)>,
}

/// Per channel, the (log time, offset in the chunk's records) of each of its messages.
type MessageIndexes = BTreeMap<u16, Vec<(u64, u64)>>;

/// Lays out the message records of `chunk` in `records` (cleared first) and returns, per
/// channel, the (log time, offset) of each message, and the chunk's emptied payload buffer.
fn lay_out(chunk: OpenChunk, records: &mut Vec<u8>) -> (MessageIndexes, Vec<u8>) {
    records.clear();
    records.reserve(chunk.size);
    let mut index = MessageIndexes::new();
    for Pending { header: h, payload } in chunk.messages {
        let offset = records.len();
        index
            .entry(h.channel)
            .or_default()
            .push((h.log_time, offset as u64));
        records.push(op::MESSAGE);
        put_u64(records, 0);
        put_u16(records, h.channel);
        put_u32(records, h.sequence);
        put_u64(records, h.log_time);
        put_u64(records, h.publish_time);
        match payload {
            Payload::Bytes(r) => records.extend_from_slice(&chunk.bytes[r]),
            Payload::Later(encode) => encode(records),
        }
        let len = (records.len() - offset - 9) as u64;
        records[offset + 1..offset + 9].copy_from_slice(&len.to_le_bytes());
    }
    let mut bytes = chunk.bytes;
    bytes.clear();
    (index, bytes)
}

/// [`encode`], with a panic of a deferred payload's function turned into an error.
fn encode_caught(
    chunk: OpenChunk,
    zstd: &mut zstd::bulk::Compressor<'static>,
    spare: (Vec<u8>, Vec<u8>),
) -> io::Result<Encoded> {
    panic::catch_unwind(AssertUnwindSafe(|| encode(chunk, zstd, spare)))
        .unwrap_or_else(|_| Err(io::Error::other("encoding a message payload panicked")))
}

/// Lays out and compresses `chunk` with `zstd` (a context reused across chunks), reusing the
/// buffers `records` and `compressed`.
fn encode(
    chunk: OpenChunk,
    zstd: &mut zstd::bulk::Compressor<'static>,
    (mut records, mut compressed): (Vec<u8>, Vec<u8>),
) -> io::Result<Encoded> {
    let bounds = chunk.bounds;
    let (index, bytes) = lay_out(chunk, &mut records);
    compressed.clear();
    compressed.reserve(zstd::zstd_safe::compress_bound(records.len()));
    zstd.compress_to_buffer(&records[..], &mut compressed)?;
    let mut indexes = Vec::new();
    let mut index_offsets = Vec::with_capacity(index.len());
    for (channel, entries) in &index {
        index_offsets.push((*channel, indexes.len() as u64));
        put_record(&mut indexes, op::MESSAGE_INDEX, |b| {
            put_u16(b, *channel);
            put_len32(b, entries.len() * 16)?;
            for &(t, off) in entries {
                put_u64(b, t);
                put_u64(b, off);
            }
            Ok(())
        })?;
    }
    Ok(Encoded {
        bytes,
        bounds: bounds.unwrap_or_default(),
        crc: crc32fast::hash(&records),
        uncompressed: records,
        compressed,
        indexes,
        index_offsets,
    })
}

/// Work for a compression thread: a chunk, spare buffers, where to send the result.
struct Job {
    chunk: OpenChunk,
    spare: (Vec<u8>, Vec<u8>),
    done: mpsc::SyncSender<io::Result<Encoded>>,
}

/// Threads that compress chunks, each with its own zstd context; jobs go round robin.
struct Pool {
    jobs: Vec<mpsc::Sender<Job>>,
    threads: Vec<JoinHandle<()>>,
    next: usize,
}

impl Pool {
    fn new(threads: u32, level: i32) -> io::Result<Self> {
        let mut jobs = Vec::new();
        let mut handles = Vec::new();
        for i in 0..threads {
            let (tx, rx) = mpsc::channel::<Job>();
            let mut zstd = zstd::bulk::Compressor::new(level)?;
            let handle = std::thread::Builder::new()
                .name(format!("mcap-zstd-{i}"))
                .spawn(move || {
                    for job in rx {
                        // The writer may have gone (dropped on an error); nothing to report.
                        let _ = job
                            .done
                            .send(encode_caught(job.chunk, &mut zstd, job.spare));
                    }
                })?;
            jobs.push(tx);
            handles.push(handle);
        }
        Ok(Self {
            jobs,
            threads: handles,
            next: 0,
        })
    }
}

impl Drop for Pool {
    fn drop(&mut self) {
        self.jobs.clear();
        for t in self.threads.drain(..) {
            // Workers catch panics (see `encode_caught`); one that still died has nothing left.
            let _ = t.join();
        }
    }
}

/// The chunk index and statistics the summary needs about each chunk written.
struct ChunkIndex {
    bounds: (u64, u64),
    start: u64,
    length: u64,
    index_offsets: Vec<(u16, u64)>,
    index_length: u64,
    compressed: u64,
    uncompressed: u64,
}

/// Bytes written between two requests to the kernel to start writing them to disk.
const WRITEBACK_BYTES: u64 = 8 << 20;

/// The file under the writer: position and CRCs of everything written.
struct Out {
    file: BufWriter<File>,
    pos: u64,
    /// Where the bytes not yet handed to [`Out::start_writeback`] begin.
    unsynced: u64,
    /// CRC of every byte from the start of the file.
    data_crc: crc32fast::Hasher,
    /// CRC of every byte from the start of the summary (started when it starts).
    summary_crc: Option<crc32fast::Hasher>,
}

impl Out {
    fn write(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.file.write_all(bytes)?;
        self.pos += bytes.len() as u64;
        match &mut self.summary_crc {
            Some(h) => h.update(bytes),
            None => self.data_crc.update(bytes),
        }
        Ok(())
    }

    /// Once [`WRITEBACK_BYTES`] have been written since the last time, hands them to the
    /// operating system and asks it to start writing them to disk without waiting (Linux
    /// `sync_file_range`), so that dirty pages do not pile up for the final sync: closing a
    /// large recording then waits only for its last few megabytes. The request is advice; if
    /// the kernel refuses it, the final sync does the work.
    fn start_writeback(&mut self) -> io::Result<()> {
        if self.pos - self.unsynced < WRITEBACK_BYTES {
            return Ok(());
        }
        self.file.flush()?;
        #[cfg(target_os = "linux")]
        {
            use std::os::fd::AsRawFd;
            let fd = self.file.get_ref().as_raw_fd();
            let (start, len) = (self.unsynced, self.pos - self.unsynced);
            // An offset past `off64_t` cannot occur (files stay far below 2^63 bytes); a length
            // of 0 would ask for everything from `start` to the end of the file.
            // SAFETY: `fd` is the open descriptor of the borrowed file; the call only reads its
            // arguments and touches no memory of this process.
            let r = unsafe {
                libc::sync_file_range(
                    fd,
                    start.try_into().unwrap_or(0),
                    len.try_into().unwrap_or(0),
                    libc::SYNC_FILE_RANGE_WRITE,
                )
            };
            if r != 0 {
                tracing::debug!(error = %io::Error::last_os_error(), "sync_file_range refused");
            }
        }
        self.unsynced = self.pos;
        Ok(())
    }
}

/// Writes one MCAP file (see the [module](self) docs). Dropped without [`finish`](Self::finish)
/// (an error path), the file holds the chunks written out so far (at least up to the last
/// [`flush`](Self::flush)), as after a kill.
pub struct McapWriter {
    out: Out,
    options: WriterOptions,
    /// Schema records, repeated in the summary.
    schemas: Vec<Vec<u8>>,
    /// Channel records, repeated in the summary.
    channels: Vec<Vec<u8>>,
    chunk: OpenChunk,
    /// Compression in this thread when there is no pool.
    local: Option<zstd::bulk::Compressor<'static>>,
    pool: Option<Pool>,
    /// Chunks handed to the pool, oldest first, with their uncompressed sizes.
    in_flight: VecDeque<(mpsc::Receiver<io::Result<Encoded>>, u64)>,
    /// Buffers of written chunks, reused: (records, compressed).
    spare: Vec<(Vec<u8>, Vec<u8>)>,
    /// Payload buffers of chunks laid out, reused.
    spare_bytes: Vec<Vec<u8>>,
    chunk_indexes: Vec<ChunkIndex>,
    /// Uncompressed bytes of the chunks written, and their bytes on disk.
    written: (u64, u64),
    message_counts: BTreeMap<u16, u64>,
    scratch: Vec<u8>,
    /// The first error (or panic) of any call; every later call returns it again, so a file
    /// that lost data is never finished as if complete.
    failed: Option<(io::ErrorKind, String)>,
}

fn gone() -> io::Error {
    io::Error::other("an MCAP compression thread stopped")
}

fn widen(bounds: Option<(u64, u64)>, t: (u64, u64)) -> Option<(u64, u64)> {
    Some(bounds.map_or(t, |(a, b)| (a.min(t.0), b.max(t.1))))
}

impl McapWriter {
    /// Starts an MCAP file in `file` (magic and header with `profile` and `library`).
    pub fn create(
        file: File,
        profile: &str,
        library: &str,
        options: WriterOptions,
    ) -> io::Result<Self> {
        let (local, pool) = if options.threads == 0 {
            (Some(zstd::bulk::Compressor::new(options.zstd_level)?), None)
        } else {
            (None, Some(Pool::new(options.threads, options.zstd_level)?))
        };
        let mut w = Self {
            out: Out {
                file: BufWriter::with_capacity(1 << 16, file),
                pos: 0,
                unsynced: 0,
                data_crc: crc32fast::Hasher::new(),
                summary_crc: None,
            },
            options,
            schemas: Vec::new(),
            channels: Vec::new(),
            chunk: OpenChunk::default(),
            local,
            pool,
            in_flight: VecDeque::new(),
            spare: Vec::new(),
            spare_bytes: Vec::new(),
            chunk_indexes: Vec::new(),
            written: (0, 0),
            message_counts: BTreeMap::new(),
            scratch: Vec::new(),
            failed: None,
        };
        let mut b = mcap::MAGIC.to_vec();
        put_record(&mut b, op::HEADER, |b| {
            put_str(b, profile)?;
            put_str(b, library)
        })?;
        w.out.write(&b)?;
        Ok(w)
    }

    /// Bytes on disk plus the messages not yet written out (chunks being compressed and the
    /// open one) at `ratio` bytes on disk per uncompressed byte: about the file's size once
    /// they are written.
    pub fn len_estimate(&self, ratio: f64) -> u64 {
        let in_flight: u64 = self.in_flight.iter().map(|&(_, raw)| raw).sum();
        let pending = (in_flight + self.chunk.size as u64) as f64;
        self.out.pos + (pending * ratio) as u64
    }

    /// Uncompressed bytes of the chunks written so far, and the bytes they took on disk
    /// (chunk and message index records).
    pub fn written(&self) -> (u64, u64) {
        self.written
    }

    /// Runs `op` unless an earlier call failed; keeps its error (or panic) for every later call.
    fn guarded<T>(&mut self, op: impl FnOnce(&mut Self) -> io::Result<T>) -> io::Result<T> {
        if let Some((kind, what)) = &self.failed {
            return Err(io::Error::new(
                *kind,
                format!("the MCAP file failed earlier: {what}"),
            ));
        }
        let r = panic::catch_unwind(AssertUnwindSafe(|| op(self)))
            .unwrap_or_else(|_| Err(io::Error::other("writing the MCAP file panicked")));
        if let Err(e) = &r {
            self.failed = Some((e.kind(), e.to_string()));
        }
        r
    }

    /// Declares a schema (`encoding` e.g. `ros2msg`) and returns its id (from 1).
    pub fn add_schema(&mut self, name: &str, encoding: &str, data: &[u8]) -> io::Result<u16> {
        self.guarded(|w| {
            let id = u16::try_from(w.schemas.len() + 1)
                .map_err(|_| io::Error::new(io::ErrorKind::InvalidInput, "over 65535 schemas"))?;
            let record = w.declare(op::SCHEMA, |b| {
                put_u16(b, id);
                put_str(b, name)?;
                put_str(b, encoding)?;
                put_len32(b, data.len())?;
                b.extend_from_slice(data);
                Ok(())
            })?;
            w.schemas.push(record);
            Ok(id)
        })
    }

    /// Declares a channel on `topic` with schema `schema` (0: none) and returns its id (from 0).
    pub fn add_channel(
        &mut self,
        schema: u16,
        topic: &str,
        message_encoding: &str,
        metadata: &BTreeMap<String, String>,
    ) -> io::Result<u16> {
        self.guarded(|w| {
            let id = u16::try_from(w.channels.len())
                .map_err(|_| io::Error::new(io::ErrorKind::InvalidInput, "over 65536 channels"))?;
            let record = w.declare(op::CHANNEL, |b| {
                put_u16(b, id);
                put_u16(b, schema);
                put_str(b, topic)?;
                put_str(b, message_encoding)?;
                let mut map = Vec::new();
                for (k, v) in metadata {
                    put_str(&mut map, k)?;
                    put_str(&mut map, v)?;
                }
                put_len32(b, map.len())?;
                b.extend_from_slice(&map);
                Ok(())
            })?;
            w.channels.push(record);
            Ok(id)
        })
    }

    /// Writes the schema or channel record that `body` fills and returns it (for the summary).
    fn declare(
        &mut self,
        opcode: u8,
        body: impl FnOnce(&mut Vec<u8>) -> io::Result<()>,
    ) -> io::Result<Vec<u8>> {
        let mut b = Vec::new();
        put_record(&mut b, opcode, body)?;
        self.out.write(&b)?;
        Ok(b)
    }

    /// Adds a message with payload `data` to the open chunk, closing the chunk once it is
    /// full.
    pub fn write(&mut self, header: Header, data: &[u8]) -> io::Result<()> {
        self.guarded(|w| {
            let c = &mut w.chunk;
            if c.bytes.capacity() == 0 {
                c.bytes = w.spare_bytes.pop().unwrap_or_default();
            }
            let start = c.bytes.len();
            c.bytes.extend_from_slice(data);
            let payload = Payload::Bytes(start..c.bytes.len());
            w.push(header, data.len(), payload)
        })
    }

    /// Adds a message whose payload `encode` appends (about `size` bytes), run when the chunk
    /// is compressed, on a worker if there are any.
    pub fn write_later(&mut self, header: Header, size: usize, encode: Encode) -> io::Result<()> {
        self.guarded(|w| w.push(header, size, Payload::Later(encode)))
    }

    fn push(&mut self, header: Header, size: usize, payload: Payload) -> io::Result<()> {
        let c = &mut self.chunk;
        c.messages.push(Pending { header, payload });
        c.size += MESSAGE_HEAD + size;
        c.bounds = widen(c.bounds, (header.log_time, header.log_time));
        *self.message_counts.entry(header.channel).or_default() += 1;
        if c.size >= self.options.chunk_bytes {
            self.close_chunk()?;
        }
        Ok(())
    }

    /// Hands the open chunk over for compression (or compresses it here without a pool) and
    /// writes out every chunk already compressed, waiting when too many are in flight.
    fn close_chunk(&mut self) -> io::Result<()> {
        if self.chunk.bounds.is_none() {
            return Ok(());
        }
        let chunk = std::mem::take(&mut self.chunk);
        let spare = self.spare.pop().unwrap_or_default();
        let Some(pool) = &mut self.pool else {
            let zstd = self.local.as_mut().ok_or_else(gone)?;
            let encoded = encode_caught(chunk, zstd, spare)?;
            return self.put_chunk(encoded);
        };
        let raw = chunk.size as u64;
        let (done, result) = mpsc::sync_channel(1);
        let worker = pool.next;
        pool.next = (pool.next + 1) % pool.jobs.len();
        pool.jobs[worker]
            .send(Job { chunk, spare, done })
            .map_err(|_| gone())?;
        self.in_flight.push_back((result, raw));
        let most = 2 * pool.jobs.len();
        while self.in_flight.len() > most {
            self.put_oldest(true)?;
        }
        while self.put_oldest(false)? {}
        Ok(())
    }

    /// Writes the oldest chunk in flight, waiting for it if `wait`; whether one was written.
    fn put_oldest(&mut self, wait: bool) -> io::Result<bool> {
        let Some((rx, _)) = self.in_flight.front() else {
            return Ok(false);
        };
        let encoded = if wait {
            rx.recv().map_err(|_| gone())?
        } else {
            match rx.try_recv() {
                Ok(e) => e,
                Err(mpsc::TryRecvError::Empty) => return Ok(false),
                Err(mpsc::TryRecvError::Disconnected) => return Err(gone()),
            }
        };
        self.in_flight.pop_front();
        self.put_chunk(encoded?)?;
        Ok(true)
    }

    /// Writes a compressed chunk and its message indexes.
    fn put_chunk(&mut self, e: Encoded) -> io::Result<()> {
        let start = self.out.pos;
        let b = &mut self.scratch;
        b.clear();
        b.push(op::CHUNK);
        let content = 8 + 8 + 8 + 4 + 4 + 4 + 8 + e.compressed.len();
        put_u64(b, content as u64);
        put_u64(b, e.bounds.0);
        put_u64(b, e.bounds.1);
        put_u64(b, e.uncompressed.len() as u64);
        put_u32(b, e.crc);
        put_str(b, "zstd")?;
        put_u64(b, e.compressed.len() as u64);
        self.out.write(b)?;
        self.out.write(&e.compressed)?;
        let length = self.out.pos - start;
        let index_start = self.out.pos;
        self.out.write(&e.indexes)?;
        self.chunk_indexes.push(ChunkIndex {
            bounds: e.bounds,
            start,
            length,
            index_offsets: e
                .index_offsets
                .iter()
                .map(|&(c, off)| (c, index_start + off))
                .collect(),
            index_length: e.indexes.len() as u64,
            compressed: e.compressed.len() as u64,
            uncompressed: e.uncompressed.len() as u64,
        });
        self.written.0 += e.uncompressed.len() as u64;
        self.written.1 += self.out.pos - start;
        self.spare.push((e.uncompressed, e.compressed));
        self.spare_bytes.push(e.bytes);
        self.out.start_writeback()
    }

    /// Closes the open chunk, writes every chunk handed over so far and hands the bytes to
    /// the operating system.
    pub fn flush(&mut self) -> io::Result<()> {
        self.guarded(Self::write_out)
    }

    fn write_out(&mut self) -> io::Result<()> {
        self.close_chunk()?;
        while self.put_oldest(true)? {}
        self.out.file.flush()
    }

    /// Writes the remaining chunks, the data end, the summary and the footer, and returns the
    /// file (flushed to the operating system, not synced). Fails if any earlier call failed.
    pub fn finish(mut self) -> io::Result<File> {
        self.guarded(Self::write_summary)?;
        let McapWriter { out, .. } = self;
        out.file
            .into_inner()
            .map_err(io::IntoInnerError::into_error)
    }

    /// Everything after the last message: see [`Self::finish`].
    fn write_summary(&mut self) -> io::Result<()> {
        self.write_out()?;
        let mut b = Vec::new();
        let data_crc = std::mem::take(&mut self.out.data_crc).finalize();
        put_record(&mut b, op::DATA_END, |b| {
            put_u32(b, data_crc);
            Ok(())
        })?;
        self.out.write(&b)?;
        let summary_start = self.out.pos;
        self.out.summary_crc = Some(crc32fast::Hasher::new());
        let mut groups = Vec::new();
        for (opcode, records) in [(op::SCHEMA, &self.schemas), (op::CHANNEL, &self.channels)] {
            if records.is_empty() {
                continue;
            }
            let start = self.out.pos;
            for r in records {
                self.out.write(r)?;
            }
            groups.push((opcode, start, self.out.pos - start));
        }
        let start = self.out.pos;
        b.clear();
        self.statistics(&mut b)?;
        self.out.write(&b)?;
        groups.push((op::STATISTICS, start, self.out.pos - start));
        if !self.chunk_indexes.is_empty() {
            b.clear();
            for c in &self.chunk_indexes {
                put_chunk_index(&mut b, c)?;
            }
            let start = self.out.pos;
            self.out.write(&b)?;
            groups.push((op::CHUNK_INDEX, start, self.out.pos - start));
        }
        let summary_offset_start = self.out.pos;
        b.clear();
        for (opcode, start, length) in groups {
            put_record(&mut b, op::SUMMARY_OFFSET, |b| {
                b.push(opcode);
                put_u64(b, start);
                put_u64(b, length);
                Ok(())
            })?;
        }
        b.push(op::FOOTER);
        put_u64(&mut b, 20);
        put_u64(&mut b, summary_start);
        put_u64(&mut b, summary_offset_start);
        self.out.write(&b)?;
        let crc = self.out.summary_crc.take().map_or(0, |h| h.finalize());
        let mut tail = crc.to_le_bytes().to_vec();
        tail.extend_from_slice(mcap::MAGIC);
        self.out.write(&tail)?;
        self.out.file.flush()
    }

    /// The statistics record of the whole file.
    fn statistics(&self, b: &mut Vec<u8>) -> io::Result<()> {
        let (start, end) = self
            .chunk_indexes
            .iter()
            .fold(None, |b, c| widen(b, c.bounds))
            .unwrap_or_default();
        put_record(b, op::STATISTICS, |b| {
            put_u64(b, self.message_counts.values().sum());
            put_u16(b, self.schemas.len() as u16);
            put_u32(b, self.channels.len() as u32);
            put_u32(b, 0);
            put_u32(b, 0);
            put_u32(b, self.chunk_indexes.len() as u32);
            put_u64(b, start);
            put_u64(b, end);
            put_len32(b, self.message_counts.len() * 10)?;
            for (&c, &n) in &self.message_counts {
                put_u16(b, c);
                put_u64(b, n);
            }
            Ok(())
        })
    }
}

/// Appends the chunk index record of `c`.
fn put_chunk_index(b: &mut Vec<u8>, c: &ChunkIndex) -> io::Result<()> {
    put_record(b, op::CHUNK_INDEX, |b| {
        put_u64(b, c.bounds.0);
        put_u64(b, c.bounds.1);
        put_u64(b, c.start);
        put_u64(b, c.length);
        put_len32(b, c.index_offsets.len() * 10)?;
        for &(channel, offset) in &c.index_offsets {
            put_u16(b, channel);
            put_u64(b, offset);
        }
        put_u64(b, c.index_length);
        put_str(b, "zstd")?;
        put_u64(b, c.compressed);
        put_u64(b, c.uncompressed);
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};

    /// (channel, sequence, log time, payload) of the messages [`session`] writes.
    type Expected = Vec<(u16, u32, u64, Vec<u8>)>;

    /// A writer into a temporary file.
    fn temp_writer(zstd_level: i32, threads: u32, chunk_bytes: usize) -> McapWriter {
        let options = WriterOptions {
            zstd_level,
            threads,
            chunk_bytes,
        };
        McapWriter::create(tempfile::tempfile().unwrap(), "ros2", "test", options).unwrap()
    }

    /// The finished file's bytes.
    fn finished_bytes(w: McapWriter) -> Vec<u8> {
        let mut file = w.finish().unwrap();
        let mut bytes = Vec::new();
        io::Seek::rewind(&mut file).unwrap();
        io::Read::read_to_end(&mut file, &mut bytes).unwrap();
        bytes
    }

    fn payload(i: u32) -> Vec<u8> {
        (0..(i * 37 % 300)).map(|k| (k * 7 + i) as u8).collect()
    }

    /// Writes 600 messages on three channels (one schemaless, one with metadata), every third
    /// payload encoded later, flushing now and then, into a file of `threads` workers.
    fn session(threads: u32, chunk_bytes: usize) -> (Vec<u8>, Expected) {
        let mut w = temp_writer(1, threads, chunk_bytes);
        let s = w.add_schema("pkg/msg/A", "ros2msg", b"int32 a").unwrap();
        let meta = BTreeMap::from([("k".to_string(), "v".to_string())]);
        let ids = [
            w.add_channel(s, "/a", "cdr", &BTreeMap::new()).unwrap(),
            w.add_channel(s, "/b", "cdr", &meta).unwrap(),
            w.add_channel(0, "/c", "raw", &BTreeMap::new()).unwrap(),
        ];
        let mut expected = Vec::new();
        for i in 0..600u32 {
            let c = ids[(i % 3) as usize];
            let t = 1_000 + u64::from(i / 2);
            let data = payload(i);
            let header = Header {
                channel: c,
                sequence: i,
                log_time: t,
                publish_time: t + 1,
            };
            if i % 3 == 1 {
                let d = data.clone();
                let encode: Encode = Box::new(move |b| b.extend_from_slice(&d));
                w.write_later(header, data.len(), encode).unwrap();
            } else {
                w.write(header, &data).unwrap();
            }
            if i % 97 == 0 {
                w.flush().unwrap();
            }
            expected.push((c, i, t, data));
        }
        (finished_bytes(w), expected)
    }

    /// Reads `bytes` with the sans-io reader checking every CRC; returns the records read.
    fn validated_records(bytes: &[u8]) -> mcap::McapResult<usize> {
        let mut r = LinearReader::new_with_options(
            LinearReaderOptions::default()
                .with_validate_chunk_crcs(true)
                .with_validate_data_section_crc(true)
                .with_validate_summary_section_crc(true),
        );
        let (mut at, mut records) = (0, 0);
        while let Some(event) = r.next_event() {
            match event? {
                LinearReadEvent::ReadRequest(n) => {
                    let n = n.min(bytes.len() - at);
                    r.insert(n).copy_from_slice(&bytes[at..at + n]);
                    r.notify_read(n);
                    at += n;
                }
                LinearReadEvent::Record { .. } => records += 1,
            }
        }
        Ok(records)
    }

    /// `bytes` with bit 0 of byte `at` flipped.
    fn flipped(bytes: &[u8], at: usize) -> Vec<u8> {
        let mut b = bytes.to_vec();
        b[at] ^= 1;
        b
    }

    #[test]
    fn worker_threads_write_the_same_bytes() {
        let (one, _) = session(0, 2_000);
        for threads in [1, 3] {
            assert!(session(threads, 2_000).0 == one, "{threads} threads");
        }
    }

    #[test]
    fn files_read_back_with_crcs_indexes_and_summary() {
        let (bytes, expected) = session(2, 2_000);
        assert!(validated_records(&bytes).unwrap() > 600);
        // The CRCs are checked: of the data section (in the data end record, just before the
        // summary), of the summary (last field of the footer) and of a chunk.
        let footer = mcap::read::footer(&bytes).unwrap();
        let data_crc = footer.summary_start as usize - 4;
        let summary_crc = bytes.len() - 8 - 4;
        let first_chunk = mcap::Summary::read(&bytes).unwrap().unwrap().chunk_indexes[0]
            .compressed_data_offset()
            .unwrap() as usize;
        let chunk_crc = first_chunk - 8 - 4 - 4 - 4;
        for at in [data_crc, summary_crc, chunk_crc] {
            assert!(validated_records(&flipped(&bytes, at)).is_err(), "{at}");
        }

        let read: Expected = mcap::MessageStream::new(&bytes)
            .unwrap()
            .map(|m| {
                let m = m.unwrap();
                (m.channel.id, m.sequence, m.log_time, m.data.into_owned())
            })
            .collect();
        assert!(read == expected);

        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        let stats = summary.stats.clone().unwrap();
        assert_eq!(stats.message_count, 600);
        assert_eq!((stats.schema_count, stats.channel_count), (1, 3));
        assert_eq!(stats.chunk_count as usize, summary.chunk_indexes.len());
        assert!(summary.chunk_indexes.len() > 10);
        assert_eq!(
            (stats.message_start_time, stats.message_end_time),
            (1_000, 1_299)
        );
        assert_eq!(stats.channel_message_counts.values().sum::<u64>(), 600);
        assert_eq!(summary.channels[&1].metadata["k"], "v");
        assert!(summary.channels[&2].schema.is_none());

        let mut seen = Vec::new();
        for chunk in &summary.chunk_indexes {
            let in_chunk: Vec<_> = summary.stream_chunk(&bytes, chunk).unwrap().collect();
            for (channel, entries) in summary.read_message_indexes(&bytes, chunk).unwrap() {
                for e in entries {
                    let m = summary.seek_message(&bytes, chunk, &e).unwrap();
                    assert_eq!((m.channel.id, m.log_time), (channel.id, e.log_time));
                    assert!(in_chunk
                        .iter()
                        .any(|c| c.as_ref().unwrap().sequence == m.sequence));
                    assert!(chunk.message_start_time <= e.log_time);
                    assert!(e.log_time <= chunk.message_end_time);
                    seen.push(m.sequence);
                }
            }
        }
        seen.sort_unstable();
        assert!(seen == (0..600).collect::<Vec<_>>());
    }

    /// A payload function that panics (on a worker or in the writing thread) fails the call
    /// that meets it and every later one, `finish` included: the file is never completed.
    #[test]
    fn a_failed_payload_fails_the_file_for_good() {
        for threads in [0, 2] {
            let mut w = temp_writer(1, threads, 1000);
            let c = w.add_channel(0, "/c", "raw", &BTreeMap::new()).unwrap();
            let header = Header {
                channel: c,
                sequence: 0,
                log_time: 1,
                publish_time: 1,
            };
            w.write(header, &[1; 10]).unwrap();
            let bad: Encode = Box::new(|_| panic!("bad payload"));
            // The chunk is full after this message: without threads it is encoded at once.
            let first = w.write_later(header, 2000, bad);
            let e = first.err().or_else(|| w.flush().err()).unwrap();
            assert!(e.to_string().contains("panicked"), "{threads}: {e}");
            assert!(w.write(header, &[2; 10]).is_err(), "{threads}");
            assert!(w.flush().is_err(), "{threads}");
            let e = w.finish().unwrap_err();
            assert!(e.to_string().contains("failed earlier"), "{threads}: {e}");
        }
    }

    /// A file of a few times [`WRITEBACK_BYTES`] asks for writeback as it grows (the buffered
    /// bytes are handed over first) and still reads back whole.
    #[test]
    fn writeback_requests_keep_the_file_whole() {
        let mut w = temp_writer(-1, 2, 1 << 20);
        let c = w.add_channel(0, "/c", "raw", &BTreeMap::new()).unwrap();
        // Incompressible payloads (a xorshift stream), 64 KiB each: 24 MiB in all.
        let mut x = 0x9E37_79B9_7F4A_7C15_u64;
        let mut expected = Vec::new();
        for i in 0..384u32 {
            let data: Vec<u8> = (0..1 << 13)
                .flat_map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    x.to_le_bytes()
                })
                .collect();
            let header = Header {
                channel: c,
                sequence: i,
                log_time: u64::from(i),
                publish_time: u64::from(i),
            };
            w.write(header, &data).unwrap();
            expected.push(data);
        }
        w.flush().unwrap();
        assert!(w.out.unsynced >= 2 * WRITEBACK_BYTES, "{}", w.out.unsynced);
        assert!(w.out.pos - w.out.unsynced < WRITEBACK_BYTES + (2 << 20));
        let bytes = finished_bytes(w);
        assert!(validated_records(&bytes).unwrap() > 384);
        let read: Vec<Vec<u8>> = mcap::MessageStream::new(&bytes)
            .unwrap()
            .map(|m| m.unwrap().data.into_owned())
            .collect();
        assert!(read == expected);
    }

    #[test]
    fn a_file_without_messages_is_valid() {
        let mut w = temp_writer(-1, 1, 1 << 20);
        w.flush().unwrap();
        let bytes = finished_bytes(w);
        // Magic, header, data end, statistics, one summary offset, footer, magic.
        assert_eq!(validated_records(&bytes).unwrap(), 5);
        let stats = mcap::Summary::read(&bytes).unwrap().unwrap().stats.unwrap();
        assert_eq!((stats.message_count, stats.chunk_count), (0, 0));
        assert_eq!(mcap::MessageStream::new(&bytes).unwrap().count(), 0);
    }
}
