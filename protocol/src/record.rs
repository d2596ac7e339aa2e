//! The `--record FILE` format (README "Recording and replay"): every message the membrane
//! sends and receives, with its direction and time, appended to one file.
//!
//! ```text
//! magic b"CAPSREC1"; then per record: direction u8 (0 sent, 1 received), time f64 (s since
//! the recorder was opened), frame count u32, then per frame: length u64, bytes
//! ```
//! All little-endian. [`read_recording`] returns the complete records and says whether a
//! truncated one followed (a run killed mid-write).

use std::fs::File;
use std::io::{self, BufWriter, Read, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

const MAGIC: &[u8; 8] = b"CAPSREC1";

/// Which way a recorded message went, seen from the membrane.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    Sent,
    Received,
}

/// One recorded message.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    pub direction: Direction,
    /// Seconds since the recorder was opened.
    pub time: f64,
    pub frames: Vec<Vec<u8>>,
}

/// Errors reading or writing a recording; each names the file.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: io::Error },
    #[error("{path}: not a capsule recording (the file does not start with `CAPSREC1`)")]
    Magic { path: PathBuf },
    #[error("{path}: record {index} has direction byte {byte}, expected 0 (sent) or 1 (received)")]
    Direction {
        path: PathBuf,
        index: usize,
        byte: u8,
    },
}

/// Appends records to a file, flushing after each so a crash loses at most the last one.
pub struct Recorder {
    path: PathBuf,
    out: BufWriter<File>,
    opened: Instant,
}

impl Recorder {
    /// Creates (truncates) `path` and writes the magic.
    pub fn create(path: &Path) -> Result<Self, RecordError> {
        let io_err = |source| RecordError::Io {
            path: path.to_path_buf(),
            source,
        };
        let mut out = BufWriter::new(File::create(path).map_err(io_err)?);
        out.write_all(MAGIC).map_err(io_err)?;
        out.flush().map_err(io_err)?;
        Ok(Recorder {
            path: path.to_path_buf(),
            out,
            opened: Instant::now(),
        })
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Appends one message.
    pub fn record<F: AsRef<[u8]>>(
        &mut self,
        direction: Direction,
        frames: &[F],
    ) -> Result<(), RecordError> {
        let time = self.opened.elapsed().as_secs_f64();
        let mut buf = Vec::new();
        buf.push(match direction {
            Direction::Sent => 0u8,
            Direction::Received => 1u8,
        });
        buf.extend_from_slice(&time.to_le_bytes());
        buf.extend_from_slice(&(frames.len() as u32).to_le_bytes());
        for frame in frames {
            let frame = frame.as_ref();
            buf.extend_from_slice(&(frame.len() as u64).to_le_bytes());
            buf.extend_from_slice(frame);
        }
        let io_err = |source| RecordError::Io {
            path: self.path.clone(),
            source,
        };
        self.out.write_all(&buf).map_err(io_err)?;
        self.out.flush().map_err(io_err)
    }
}

/// A recording read back: its complete records, and whether a truncated record followed.
#[derive(Clone, Debug, PartialEq)]
pub struct Recording {
    pub records: Vec<Record>,
    pub truncated: bool,
}

/// Reads a whole recording. A short last record sets `truncated` instead of failing.
pub fn read_recording(path: &Path) -> Result<Recording, RecordError> {
    let mut bytes = Vec::new();
    File::open(path)
        .and_then(|mut f| f.read_to_end(&mut bytes))
        .map_err(|source| RecordError::Io {
            path: path.to_path_buf(),
            source,
        })?;
    if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
        return Err(RecordError::Magic {
            path: path.to_path_buf(),
        });
    }
    let mut cursor = Cursor {
        bytes: &bytes,
        at: MAGIC.len(),
    };
    let mut records = Vec::new();
    while cursor.at < bytes.len() {
        let start = records.len();
        match cursor.record() {
            Some(Ok(record)) => records.push(record),
            Some(Err(byte)) => {
                return Err(RecordError::Direction {
                    path: path.to_path_buf(),
                    index: start,
                    byte,
                })
            }
            None => {
                return Ok(Recording {
                    records,
                    truncated: true,
                })
            }
        }
    }
    Ok(Recording {
        records,
        truncated: false,
    })
}

struct Cursor<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Cursor<'_> {
    fn take(&mut self, n: usize) -> Option<&[u8]> {
        let end = self.at.checked_add(n)?;
        let slice = self.bytes.get(self.at..end)?;
        self.at = end;
        Some(slice)
    }

    /// `None` if the bytes end inside the record; `Some(Err(byte))` for a bad direction.
    fn record(&mut self) -> Option<Result<Record, u8>> {
        let direction = match self.take(1)?[0] {
            0 => Direction::Sent,
            1 => Direction::Received,
            byte => return Some(Err(byte)),
        };
        let time = f64::from_le_bytes(self.take(8)?.try_into().ok()?);
        let count = u32::from_le_bytes(self.take(4)?.try_into().ok()?);
        let mut frames = Vec::new();
        for _ in 0..count {
            let len = u64::from_le_bytes(self.take(8)?.try_into().ok()?);
            let len = usize::try_from(len).ok()?;
            frames.push(self.take(len)?.to_vec());
        }
        Some(Ok(Record {
            direction,
            time,
            frames,
        }))
    }
}
