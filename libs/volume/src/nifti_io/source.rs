//! Where the bytes of a NIfTI file come from: a file on disk, or memory (tests, fuzzing,
//! bytes received from elsewhere). Both go through the same checked reading path; the
//! name is what error messages show.

use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::path::Path;

use flate2::bufread::MultiGzDecoder;

use crate::VolumeError;

/// The origin of a NIfTI file's bytes.
#[derive(Clone, Copy)]
pub(crate) enum Source<'a> {
    File(&'a Path),
    Bytes { name: &'a Path, bytes: &'a [u8] },
}

/// An opened source: its stored (possibly compressed) length, whether it is gzip, and the
/// decompressed byte stream from its first byte.
pub(crate) struct Opened<'a> {
    pub stored_len: u64,
    pub gzip: bool,
    pub stream: Box<dyn Read + 'a>,
}

impl<'a> Source<'a> {
    /// The path error messages name.
    pub fn name(&self) -> &'a Path {
        match *self {
            Source::File(path) => path,
            Source::Bytes { name, .. } => name,
        }
    }

    pub fn open(&self) -> Result<Opened<'a>, VolumeError> {
        match *self {
            Source::File(path) => {
                let io = |source| VolumeError::Io { path: path.to_path_buf(), source };
                let file = File::open(path).map_err(io)?;
                let stored_len = file.metadata().map_err(io)?.len();
                decompressing(BufReader::new(file), stored_len).map_err(io)
            }
            Source::Bytes { name, bytes } => decompressing(bytes, bytes.len() as u64)
                .map_err(|source| VolumeError::Io { path: name.to_path_buf(), source }),
        }
    }
}

/// Wraps a buffered reader in a gzip decoder when it starts with the gzip magic.
fn decompressing<'a, R: BufRead + 'a>(mut reader: R, stored_len: u64) -> std::io::Result<Opened<'a>> {
    let gzip = reader.fill_buf()?.starts_with(&[0x1f, 0x8b]);
    let stream: Box<dyn Read + 'a> = if gzip { Box::new(MultiGzDecoder::new(reader)) } else { Box::new(reader) };
    Ok(Opened { stored_len, gzip, stream })
}
