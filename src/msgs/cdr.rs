//! CDR as ROS 2 puts it on the wire: XCDR1 (plain CDR), little-endian, after the 4-byte
//! RTPS encapsulation header `00 01 00 00`. Every primitive is aligned to its own size
//! (8-byte types to 8) relative to the first byte after the header; a string is a `u32`
//! length that counts the terminating NUL, the bytes and the NUL; a sequence is a `u32`
//! element count followed by the elements; a fixed array is its elements.
//!
//! Decoding never panics: truncated or malformed input gives a [`CdrError`], and a sequence
//! length is checked against the bytes left before anything is allocated.

/// The encapsulation header of a little-endian XCDR1 payload (`CDR_LE`, options 0).
pub const ENCAPSULATION_CDR_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Why a payload could not be decoded. Offsets count bytes after the encapsulation header.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CdrError {
    /// The payload ends before the value at `offset`.
    #[error("CDR payload truncated: {needed} bytes needed at offset {offset}, {available} left")]
    Truncated {
        /// Where the value starts.
        offset: usize,
        /// Bytes the value needs (with its alignment padding).
        needed: usize,
        /// Bytes left in the payload.
        available: usize,
    },
    /// The payload is shorter than the encapsulation header or not `CDR_LE`.
    #[error("unsupported CDR encapsulation {0:02x?} (expected 00 01 = XCDR1 little-endian)")]
    Encapsulation(Vec<u8>),
    /// A `bool` byte other than 0 or 1.
    #[error("invalid bool byte {value} at offset {offset}")]
    Bool {
        /// Where the byte is.
        offset: usize,
        /// The byte found.
        value: u8,
    },
    /// A string whose last byte is not NUL, or which is not UTF-8.
    #[error("invalid string at offset {offset}: {reason}")]
    String {
        /// Where the string's length field is.
        offset: usize,
        /// What is wrong.
        reason: &'static str,
    },
    /// A sequence whose element count cannot fit in the bytes left.
    #[error("sequence of {count} elements at offset {offset} needs at least {needed} bytes, {available} left")]
    SequenceTooLong {
        /// Where the count is.
        offset: usize,
        /// The count read.
        count: u32,
        /// Lower bound of the bytes the elements need.
        needed: u128,
        /// Bytes left.
        available: usize,
    },
    /// More bytes follow the message than the up to 3 bytes of padding RTPS allows.
    #[error("{0} unexpected bytes after the message")]
    TrailingBytes(usize),
}

/// A ROS 2 message type generated from a `.msg` file (see [`crate::msgs`]).
pub trait RosMessage: Sized {
    /// ROS type name, e.g. `polypack_msgs/msg/Particle` (also the MCAP schema name).
    const ROS_TYPE_NAME: &'static str;
    /// DDS type name, e.g. `polypack_msgs::msg::dds_::Particle_`.
    const DDS_TYPE_NAME: &'static str;
    /// The `.msg` text with every dependency appended as the MCAP `ros2msg` schema encoding
    /// says (each once, after a line of 80 `=` and `MSG: pkg/Type`).
    const MSG_DEFINITION: &'static str;
    /// Lower bound of the encoded size in bytes after the header (padding not counted).
    const CDR_MIN_SIZE: usize;

    /// Appends the fields to `w` (no encapsulation header).
    fn write_cdr(&self, w: &mut CdrWriter<'_>);

    /// Reads the fields from `r` (no encapsulation header).
    fn read_cdr(r: &mut CdrReader<'_>) -> Result<Self, CdrError>;

    /// The full payload: encapsulation header then the fields.
    fn encode(&self) -> Vec<u8> {
        let mut buf = Vec::with_capacity(4 + Self::CDR_MIN_SIZE);
        self.encode_into(&mut buf);
        buf
    }

    /// Like [`encode`](Self::encode), reusing `buf` (cleared first).
    fn encode_into(&self, buf: &mut Vec<u8>) {
        buf.clear();
        self.append_encoded(buf);
    }

    /// Appends the full payload (encapsulation header, then the fields) to `buf`.
    fn append_encoded(&self, buf: &mut Vec<u8>) {
        buf.extend_from_slice(&ENCAPSULATION_CDR_LE);
        self.write_cdr(&mut CdrWriter::new(buf));
    }

    /// Decodes a full payload (header included). The header's options bytes are ignored; at
    /// most 3 bytes of end padding may follow the message.
    fn decode(bytes: &[u8]) -> Result<Self, CdrError> {
        match bytes {
            [0x00, 0x01, _, _, body @ ..] => {
                let mut r = CdrReader::new(body);
                let msg = Self::read_cdr(&mut r)?;
                match r.remaining() {
                    0..=3 => Ok(msg),
                    n => Err(CdrError::TrailingBytes(n)),
                }
            }
            _ => Err(CdrError::Encapsulation(
                bytes[..bytes.len().min(4)].to_vec(),
            )),
        }
    }
}

/// Appends CDR values to a buffer, aligning relative to `origin` (the first byte after the
/// encapsulation header).
#[derive(Debug)]
pub struct CdrWriter<'a> {
    buf: &'a mut Vec<u8>,
    origin: usize,
}

macro_rules! write_num {
    ($($name:ident: $t:ty),*) => {$(
        #[doc = concat!("Appends a `", stringify!($t), "`, aligned to its size.")]
        pub fn $name(&mut self, v: $t) {
            self.align(std::mem::size_of::<$t>());
            self.buf.extend_from_slice(&v.to_le_bytes());
        }
    )*};
}

impl<'a> CdrWriter<'a> {
    /// A writer whose alignment origin is the current end of `buf`.
    pub fn new(buf: &'a mut Vec<u8>) -> Self {
        let origin = buf.len();
        Self { buf, origin }
    }

    /// Pads with zeros to a multiple of `n` (a power of two) from the origin.
    fn align(&mut self, n: usize) {
        let pad = self.origin.wrapping_sub(self.buf.len()) & (n - 1);
        if pad != 0 {
            self.buf.resize(self.buf.len() + pad, 0);
        }
    }

    write_num!(write_u8: u8, write_i8: i8, write_u16: u16, write_i16: i16, write_u32: u32,
        write_i32: i32, write_u64: u64, write_i64: i64, write_f32: f32, write_f64: f64);

    /// Appends 8-byte values (already little-endian) back to back after one alignment to 8:
    /// the CDR of consecutive `float64`, `int64` and `uint64` fields, which never need padding
    /// between them.
    pub fn write_words(&mut self, words: &[[u8; 8]]) {
        self.align(8);
        self.buf.extend_from_slice(words.as_flattened());
    }

    /// Appends a `bool` as one byte, 0 or 1.
    pub fn write_bool(&mut self, v: bool) {
        self.buf.push(u8::from(v));
    }

    /// Appends raw bytes (a `uint8` array's elements).
    pub fn write_bytes(&mut self, v: &[u8]) {
        self.buf.extend_from_slice(v);
    }

    /// Appends a sequence's element count.
    ///
    /// # Panics
    /// If `n` exceeds `u32::MAX`, which CDR cannot represent.
    pub fn write_len(&mut self, n: usize) {
        let n = u32::try_from(n).expect("CDR sequences hold at most u32::MAX elements");
        self.write_u32(n);
    }

    /// Appends a string: length including the NUL, bytes, NUL.
    ///
    /// # Panics
    /// If the string is longer than `u32::MAX - 1` bytes.
    pub fn write_str(&mut self, s: &str) {
        self.write_len(s.len() + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
    }
}

/// Reads CDR values from the bytes after the encapsulation header.
#[derive(Debug, Clone)]
pub struct CdrReader<'a> {
    buf: &'a [u8],
    pos: usize,
}

macro_rules! read_num {
    ($($name:ident: $t:ty),*) => {$(
        #[doc = concat!("Reads a `", stringify!($t), "`, aligned to its size.")]
        pub fn $name(&mut self) -> Result<$t, CdrError> {
            const N: usize = std::mem::size_of::<$t>();
            self.align(N)?;
            let b = self.read_bytes(N)?;
            let mut a = [0u8; N];
            a.copy_from_slice(b);
            Ok(<$t>::from_le_bytes(a))
        }
    )*};
}

impl<'a> CdrReader<'a> {
    /// A reader over `body`, the payload without its encapsulation header.
    pub fn new(body: &'a [u8]) -> Self {
        Self { buf: body, pos: 0 }
    }

    /// Bytes not yet read.
    pub fn remaining(&self) -> usize {
        self.buf.len() - self.pos
    }

    fn truncated(&self, needed: usize) -> CdrError {
        CdrError::Truncated {
            offset: self.pos,
            needed,
            available: self.remaining(),
        }
    }

    fn align(&mut self, n: usize) -> Result<(), CdrError> {
        let pad = (n - self.pos % n) % n;
        if pad > self.remaining() {
            return Err(self.truncated(pad));
        }
        self.pos += pad;
        Ok(())
    }

    /// The next `n` raw bytes.
    pub fn read_bytes(&mut self, n: usize) -> Result<&'a [u8], CdrError> {
        if n > self.remaining() {
            return Err(self.truncated(n));
        }
        let b = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(b)
    }

    read_num!(read_u8: u8, read_i8: i8, read_u16: u16, read_i16: i16, read_u32: u32,
        read_i32: i32, read_u64: u64, read_i64: i64, read_f32: f32, read_f64: f64);

    /// Reads a `bool`; bytes other than 0 and 1 are an error.
    pub fn read_bool(&mut self) -> Result<bool, CdrError> {
        let offset = self.pos;
        match self.read_u8()? {
            0 => Ok(false),
            1 => Ok(true),
            value => Err(CdrError::Bool { offset, value }),
        }
    }

    /// Reads a sequence's element count, refusing one whose elements (each at least
    /// `min_elem` bytes) cannot fit in the bytes left.
    pub fn read_len(&mut self, min_elem: usize) -> Result<usize, CdrError> {
        let count = self.read_u32()?;
        let needed = u128::from(count) * min_elem as u128;
        if needed > self.remaining() as u128 {
            return Err(CdrError::SequenceTooLong {
                offset: self.pos - 4,
                count,
                needed,
                available: self.remaining(),
            });
        }
        Ok(count as usize)
    }

    /// Reads a string (length with NUL, bytes, NUL). A length of 0 reads as the empty string.
    pub fn read_string(&mut self) -> Result<String, CdrError> {
        let offset = self.pos;
        let n = self.read_u32()? as usize;
        if n == 0 {
            return Ok(String::new());
        }
        let b = self.read_bytes(n)?;
        let (text, nul) = b.split_at(n - 1);
        if nul != [0] {
            return Err(CdrError::String {
                offset,
                reason: "not NUL-terminated",
            });
        }
        let s = std::str::from_utf8(text).map_err(|_| CdrError::String {
            offset,
            reason: "not UTF-8",
        })?;
        Ok(s.to_string())
    }
}
