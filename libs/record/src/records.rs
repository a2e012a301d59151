//! Bounded parsing of single MCAP records, on top of mcap's parser.
//!
//! mcap's `parse_record` reserves a string's declared length before it notices that the
//! record is too short, so every length field of the records we parse is first checked
//! against the record's real size here. Chunks are opened with mcap's linear reader fed
//! with that one chunk record, which decompresses it (validating the CRC) and hands back
//! the raw inner records, each then checked the same way.

use mcap::records::{op, Record};
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};

/// Largest record (a chunk, or a message outside chunks) the reader accepts. Our writer's
/// chunks are a few MiB; a larger length field is damage, not data.
pub const MAX_RECORD_BYTES: usize = 1 << 30;

/// Largest uncompressed chunk the reader accepts.
pub const MAX_CHUNK_UNCOMPRESSED_BYTES: u64 = 1 << 30;

/// The record types the reader parses; the others are skipped unparsed.
pub(crate) fn is_parsed(opcode: u8) -> bool {
    matches!(
        opcode,
        op::HEADER | op::FOOTER | op::SCHEMA | op::CHANNEL | op::MESSAGE | op::CHUNK | op::METADATA | op::DATA_END
    )
}

/// Checks every length inside `body` against its size, then parses it with mcap.
pub(crate) fn parse_checked(opcode: u8, body: &[u8]) -> Result<Record<'_>, String> {
    check_lengths(opcode, body)?;
    mcap::parse_record(opcode, body).map_err(|e| format!("record 0x{opcode:02x} does not parse: {e}"))
}

/// A cursor that only moves forward inside the record and fails on any overrun.
struct Fields<'a> {
    body: &'a [u8],
    at: usize,
}

impl Fields<'_> {
    fn take(&mut self, n: u64, what: &str) -> Result<&[u8], String> {
        let left = (self.body.len() - self.at) as u64;
        if n > left {
            return Err(format!("{what} claims {n} bytes but the record has {left} left"));
        }
        let start = self.at;
        self.at += n as usize;
        Ok(&self.body[start..self.at])
    }

    fn u32(&mut self, what: &str) -> Result<u32, String> {
        let b = self.take(4, what)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    fn u64(&mut self, what: &str) -> Result<u64, String> {
        let b = self.take(8, what)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(u64::from_le_bytes(a))
    }

    fn string(&mut self, what: &str) -> Result<(), String> {
        let len = self.u32(what)?;
        self.take(u64::from(len), what).map(|_| ())
    }

    fn string_map(&mut self, what: &str) -> Result<(), String> {
        let len = u64::from(self.u32(what)?);
        let left = (self.body.len() - self.at) as u64;
        if len > left {
            return Err(format!("{what} claims {len} bytes but the record has {left} left"));
        }
        let end = self.at + len as usize;
        while self.at < end {
            self.string(what)?;
            self.string(what)?;
        }
        if self.at != end {
            return Err(format!("{what} entries overrun its declared length"));
        }
        Ok(())
    }
}

fn check_lengths(opcode: u8, body: &[u8]) -> Result<(), String> {
    let mut f = Fields { body, at: 0 };
    match opcode {
        op::HEADER => {
            f.string("header profile")?;
            f.string("header library")?;
        }
        op::SCHEMA => {
            f.take(2, "schema id")?;
            f.string("schema name")?;
            f.string("schema encoding")?;
            f.string("schema data")?;
        }
        op::CHANNEL => {
            f.take(4, "channel ids")?;
            f.string("channel topic")?;
            f.string("channel message encoding")?;
            f.string_map("channel metadata")?;
        }
        op::METADATA => {
            f.string("metadata name")?;
            f.string_map("metadata map")?;
        }
        op::CHUNK => {
            f.take(16, "chunk times")?;
            let uncompressed = f.u64("chunk uncompressed size")?;
            if uncompressed > MAX_CHUNK_UNCOMPRESSED_BYTES {
                return Err(format!(
                    "chunk uncompressed size {uncompressed} is over the reader's limit {MAX_CHUNK_UNCOMPRESSED_BYTES}"
                ));
            }
            f.take(4, "chunk crc")?;
            f.string("chunk compression")?;
            let compressed = f.u64("chunk compressed size")?;
            f.take(compressed, "chunk records")?;
        }
        // Fixed-size layouts: mcap's parser reads them without allocating.
        _ => {}
    }
    Ok(())
}

/// Calls `each(opcode, body)` for every record inside the chunk whose record body is
/// `chunk_body`, after decompression and CRC check by mcap's linear reader.
pub(crate) fn for_each_chunk_record(
    chunk_body: &[u8],
    mut each: impl FnMut(u8, &[u8]) -> Result<(), String>,
) -> Result<(), String> {
    let options = LinearReaderOptions::default()
        .with_skip_start_magic(true)
        .with_skip_end_magic(true)
        .with_validate_chunk_crcs(true)
        .with_record_length_limit(MAX_RECORD_BYTES);
    let mut reader = LinearReader::new_with_options(options);
    let mut framed = Some(chunk_body);
    while let Some(event) = reader.next_event() {
        match event.map_err(|e| format!("chunk content: {e}"))? {
            LinearReadEvent::ReadRequest(_) => match framed.take() {
                Some(body) => {
                    let total = 9 + body.len();
                    let buf = reader.insert(total);
                    buf[0] = op::CHUNK;
                    buf[1..9].copy_from_slice(&(body.len() as u64).to_le_bytes());
                    buf[9..].copy_from_slice(body);
                    reader.notify_read(total);
                }
                None => reader.notify_read(0),
            },
            LinearReadEvent::Record { data, opcode } => each(opcode, data)?,
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn string(s: &[u8]) -> Vec<u8> {
        let mut v = (s.len() as u32).to_le_bytes().to_vec();
        v.extend_from_slice(s);
        v
    }

    #[test]
    fn a_string_longer_than_its_record_is_refused_before_parsing() {
        let mut body = string(b"ros2");
        body.extend_from_slice(&u32::MAX.to_le_bytes());
        body.extend_from_slice(b"lib");
        let err = parse_checked(op::HEADER, &body).unwrap_err();
        assert!(err.contains("4294967295"), "{err}");
        let mut good = string(b"ros2");
        good.extend(string(b"lib"));
        match parse_checked(op::HEADER, &good).unwrap() {
            Record::Header(h) => assert_eq!((h.profile.as_str(), h.library.as_str()), ("ros2", "lib")),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_metadata_map_is_walked_entry_by_entry() {
        let mut map = string(b"k");
        map.extend(string(b"value"));
        let mut body = string(b"name");
        body.extend_from_slice(&(map.len() as u32).to_le_bytes());
        body.extend_from_slice(&map);
        match parse_checked(op::METADATA, &body).unwrap() {
            Record::Metadata(m) => assert_eq!(m.metadata["k"], "value"),
            other => panic!("{other:?}"),
        }
        // A map whose last entry runs past the declared map length.
        let mut short = string(b"name");
        short.extend_from_slice(&((map.len() - 2) as u32).to_le_bytes());
        short.extend_from_slice(&map);
        assert!(parse_checked(op::METADATA, &short).is_err());
    }
}
