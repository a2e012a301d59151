//! The byte sink under the mcap writer: what makes a killed recorder leave a valid file.
//!
//! Everything the mcap writer emits stays in memory until a flush (the writer flushes after
//! each completed chunk). A flush writes those bytes, followed by an *interim tail* — a
//! DataEnd record without CRC and a Footer that points at no summary, then the end magic —
//! in one write at the end of the committed data. So between flushes the file on disk is a
//! complete MCAP file without a summary section, which every reader (even one that insists
//! on the end magic, like rosbags) opens; the next flush overwrites the tail with the next
//! chunk and a new tail. Only a kill inside that one write leaves a torn tail.
//!
//! At `finish` the sink switches to [`SinkMode::Final`]: the flush writes the real DataEnd,
//! summary and footer over the tail and cuts the file there.

use std::fs::File;
use std::io::{self, Seek, SeekFrom, Write};
use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::Arc;

/// What a flush does with the bytes held in memory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub(crate) enum SinkMode {
    /// Write them, then an interim tail (the recording is still growing).
    Interim = 0,
    /// Write them and cut the file after them (the summary and footer are in them).
    Final = 1,
    /// Drop them: the writer is being abandoned, the file keeps its last flushed state.
    Discard = 2,
}

/// Shared switch between the `RecordingWriter` and its sink inside the mcap writer.
#[derive(Debug, Clone, Default)]
pub(crate) struct ModeSwitch(Arc<AtomicU8>);

impl ModeSwitch {
    pub fn set(&self, mode: SinkMode) {
        self.0.store(mode as u8, Ordering::SeqCst);
    }

    fn get(&self) -> SinkMode {
        match self.0.load(Ordering::SeqCst) {
            0 => SinkMode::Interim,
            1 => SinkMode::Final,
            _ => SinkMode::Discard,
        }
    }
}

/// DataEnd (CRC 0 = not computed), Footer (no summary, no summary offsets, CRC 0), end magic.
fn interim_tail() -> Vec<u8> {
    let mut tail = Vec::with_capacity(50);
    tail.push(mcap::records::op::DATA_END);
    tail.extend_from_slice(&4u64.to_le_bytes());
    tail.extend_from_slice(&0u32.to_le_bytes());
    tail.push(mcap::records::op::FOOTER);
    tail.extend_from_slice(&20u64.to_le_bytes());
    tail.extend_from_slice(&0u64.to_le_bytes());
    tail.extend_from_slice(&0u64.to_le_bytes());
    tail.extend_from_slice(&0u32.to_le_bytes());
    tail.extend_from_slice(mcap::MAGIC);
    tail
}

/// A sequential writer over `file` that commits only on flush (see the module doc).
pub(crate) struct CommitSink {
    file: File,
    /// Bytes of the MCAP stream already on disk (the interim tail, if any, starts here).
    committed: u64,
    pending: Vec<u8>,
    mode: ModeSwitch,
}

impl CommitSink {
    pub fn new(file: File, mode: ModeSwitch) -> Self {
        CommitSink { file, committed: 0, pending: Vec::new(), mode }
    }

    /// Bytes of the MCAP stream committed to the file so far.
    pub fn committed(&self) -> u64 {
        self.committed
    }

    /// Makes the committed bytes durable.
    pub fn sync(&self) -> io::Result<()> {
        self.file.sync_all()
    }

    fn position(&self) -> u64 {
        self.committed + self.pending.len() as u64
    }

    fn commit(&mut self, mode: SinkMode) -> io::Result<()> {
        if mode == SinkMode::Discard {
            self.pending.clear();
            return Ok(());
        }
        let stream_len = self.pending.len() as u64;
        if mode == SinkMode::Interim {
            self.pending.extend_from_slice(&interim_tail());
        }
        self.file.seek(SeekFrom::Start(self.committed))?;
        self.file.write_all(&self.pending)?;
        self.committed += stream_len;
        self.pending.clear();
        if mode == SinkMode::Final {
            // The summary is longer than the tail it replaced, but cut anyway: a file must
            // never end in stale bytes.
            self.file.set_len(self.committed)?;
        }
        Ok(())
    }
}

impl Write for CommitSink {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.pending.extend_from_slice(buf);
        Ok(buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        let mode = self.mode.get();
        self.commit(mode)
    }
}

/// The mcap writer runs with seeking disabled, so it only asks for the position.
impl Seek for CommitSink {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        let here = self.position();
        match pos {
            SeekFrom::Current(0) | SeekFrom::End(0) => Ok(here),
            SeekFrom::Start(p) if p == here => Ok(here),
            _ => Err(io::Error::new(io::ErrorKind::Unsupported, "the recording sink only appends")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interim_tail_is_replaced_by_the_next_commit_and_final_cuts_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.bin");
        let switch = ModeSwitch::default();
        let mut sink = CommitSink::new(File::create(&path).unwrap(), switch.clone());
        sink.write_all(b"abc").unwrap();
        assert_eq!(std::fs::read(&path).unwrap().len(), 0, "nothing reaches the file before a flush");
        sink.flush().unwrap();
        let on_disk = std::fs::read(&path).unwrap();
        assert_eq!(on_disk.len(), 3 + 50);
        assert_eq!(&on_disk[..3], b"abc");
        assert_eq!(&on_disk[on_disk.len() - 8..], mcap::MAGIC);
        sink.write_all(b"defg").unwrap();
        sink.flush().unwrap();
        let on_disk = std::fs::read(&path).unwrap();
        assert_eq!(&on_disk[..7], b"abcdefg");
        assert_eq!(on_disk.len(), 7 + 50);
        switch.set(SinkMode::Discard);
        sink.write_all(b"lost").unwrap();
        sink.flush().unwrap();
        assert_eq!(std::fs::read(&path).unwrap().len(), 57);
        switch.set(SinkMode::Final);
        sink.write_all(b"h").unwrap();
        sink.flush().unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"abcdefgh");
        assert_eq!(sink.committed(), 8);
    }
}
