//! Binary DataArrays of VTK XML files: inline base64 or appended (raw or base64),
//! uncompressed or zlib-compressed in VTK's block layout ([nblocks, block size, last
//! block size, compressed sizes…] then the blocks). Every size read from a header is
//! checked against the bytes present before anything is allocated or sliced.

use std::path::Path;

use base64::Engine;

use super::file_error;
use super::values::Scalar;
use super::vtp_read::{Appended, Ctx, Node};
use crate::MeshError;

pub(super) fn decode_binary(ctx: &Ctx, a: &Node, ty: Scalar) -> Result<Vec<f64>, MeshError> {
    let b64: Vec<u8> = a.text.bytes().filter(|c| !c.is_ascii_whitespace()).collect();
    let payload = block_from_base64(ctx, a.line, &b64)?;
    typed(ctx, a.line, &payload, ty)
}

pub(super) fn decode_appended(ctx: &Ctx, a: &Node, ty: Scalar) -> Result<Vec<f64>, MeshError> {
    let app = ctx
        .appended
        .as_ref()
        .ok_or_else(|| ctx.err(a.line, "format=\"appended\" but the file has no <AppendedData>"))?;
    let offset: usize = a
        .attr("offset")
        .and_then(|o| o.trim().parse().ok())
        .ok_or_else(|| ctx.err(a.line, "appended DataArray without a valid offset"))?;
    let data = app.data.get(offset..).ok_or_else(|| {
        ctx.err(a.line, format!("offset {offset} is beyond the appended data ({} bytes)", app.data.len()))
    })?;
    let payload = if app.base64 { block_from_base64(ctx, a.line, data)? } else { block_from_raw(ctx, a.line, data)? };
    typed(ctx, a.line, &payload, ty)
}

fn typed(ctx: &Ctx, line: usize, payload: &[u8], ty: Scalar) -> Result<Vec<f64>, MeshError> {
    if !payload.len().is_multiple_of(ty.size()) {
        return Err(ctx.err(line, format!("{} bytes of data are not a whole number of {ty:?} values", payload.len())));
    }
    Ok(ty.decode_all(payload, ctx.big_endian))
}

fn zlib(ctx: &Ctx, line: usize) -> Result<bool, MeshError> {
    match ctx.compressor.as_deref() {
        None => Ok(false),
        Some("vtkZLibDataCompressor") => Ok(true),
        Some(other) => {
            Err(ctx.err(line, format!("compressor {other} is not supported (only vtkZLibDataCompressor or none)")))
        }
    }
}

fn b64_decode(ctx: &Ctx, line: usize, chars: &[u8]) -> Result<Vec<u8>, MeshError> {
    base64::engine::general_purpose::STANDARD
        .decode(chars)
        .map_err(|e| ctx.err(line, format!("invalid base64 data: {e}")))
}

/// The first `n` characters of `chars`, or a truncation error.
fn take<'b>(ctx: &Ctx, line: usize, chars: &'b [u8], n: usize) -> Result<&'b [u8], MeshError> {
    chars.get(..n).ok_or_else(|| {
        ctx.err(line, format!("binary data end after {} of {n} expected base64 characters (truncated?)", chars.len()))
    })
}

fn b64_len(bytes: usize) -> usize {
    4 * bytes.div_ceil(3)
}

/// One block from base64 text: uncompressed as one stream (header + data) or as two
/// (header padded on its own); compressed always as two (header, then blocks).
fn block_from_base64(ctx: &Ctx, line: usize, chars: &[u8]) -> Result<Vec<u8>, MeshError> {
    let h = ctx.header.size();
    if zlib(ctx, line)? {
        let first = b64_decode(ctx, line, take(ctx, line, chars, b64_len(3 * h))?)?;
        let nblocks = header_value(ctx, line, &first, 0)?;
        let header_bytes = (3 + nblocks).checked_mul(h).ok_or_else(|| ctx.err(line, "block count too large"))?;
        let header_chars = b64_len(header_bytes);
        let header = b64_decode(ctx, line, take(ctx, line, chars, header_chars)?)?;
        let sizes = compressed_sizes(ctx, line, &header, (chars.len() - header_chars) / 4 * 3 + 3)?;
        let total: usize = sizes.iter().sum();
        let body = b64_decode(ctx, line, take(ctx, line, &chars[header_chars..], b64_len(total))?)?;
        return inflate(ctx, line, &header, &sizes, &body);
    }
    let head_chars = take(ctx, line, chars, b64_len(h))?;
    let head = b64_decode(ctx, line, head_chars)?;
    let n = header_value(ctx, line, &head, 0)?;
    if head_chars.contains(&b'=') {
        let rest = &chars[head_chars.len()..];
        b64_decode(ctx, line, take(ctx, line, rest, b64_len(n))?)
    } else {
        let total = n.checked_add(h).ok_or_else(|| ctx.err(line, "byte count too large"))?;
        let mut all = b64_decode(ctx, line, take(ctx, line, chars, b64_len(total))?)?;
        all.drain(..h.min(all.len()));
        all.truncate(n);
        Ok(all)
    }
}

/// One block of raw appended bytes: header then data (compressed or not).
fn block_from_raw(ctx: &Ctx, line: usize, bytes: &[u8]) -> Result<Vec<u8>, MeshError> {
    let h = ctx.header.size();
    if zlib(ctx, line)? {
        let nblocks = header_value(ctx, line, bytes, 0)?;
        let header_bytes = (3 + nblocks).checked_mul(h).filter(|&n| n <= bytes.len());
        let header =
            &bytes[..header_bytes.ok_or_else(|| ctx.err(line, "compression header runs past the end of the file"))?];
        let sizes = compressed_sizes(ctx, line, header, bytes.len() - header.len())?;
        let total: usize = sizes.iter().sum();
        let body = bytes
            .get(header.len()..header.len() + total)
            .ok_or_else(|| ctx.err(line, "compressed blocks run past the end of the file"))?;
        return inflate(ctx, line, header, &sizes, body);
    }
    let n = header_value(ctx, line, bytes, 0)?;
    let end = n.checked_add(h).filter(|&e| e <= bytes.len());
    let end = end.ok_or_else(|| {
        ctx.err(line, format!("header says {n} bytes, only {} are left (truncated?)", bytes.len().saturating_sub(h)))
    })?;
    Ok(bytes[h..end].to_vec())
}

fn header_value(ctx: &Ctx, line: usize, bytes: &[u8], index: usize) -> Result<usize, MeshError> {
    let h = ctx.header.size();
    let b = bytes
        .get(index * h..(index + 1) * h)
        .ok_or_else(|| ctx.err(line, "binary DataArray shorter than its header"))?;
    let v = ctx.header.decode(b, ctx.big_endian);
    if v > (1u64 << 48) as f64 {
        return Err(ctx.err(line, format!("binary header value {v} is not a plausible size")));
    }
    Ok(v as usize)
}

/// Compressed sizes from a header [nblocks, block size, last block size, sizes…],
/// each checked against the `available` bytes.
fn compressed_sizes(ctx: &Ctx, line: usize, header: &[u8], available: usize) -> Result<Vec<usize>, MeshError> {
    let nblocks = header_value(ctx, line, header, 0)?;
    let mut sizes = Vec::new();
    let mut total = 0usize;
    for i in 0..nblocks {
        let s = header_value(ctx, line, header, 3 + i)?;
        total = total.saturating_add(s);
        if total > available {
            return Err(ctx.err(
                line,
                format!("compressed sizes add up to more than the {available} bytes present (truncated?)"),
            ));
        }
        sizes.push(s);
    }
    Ok(sizes)
}

fn inflate(ctx: &Ctx, line: usize, header: &[u8], sizes: &[usize], body: &[u8]) -> Result<Vec<u8>, MeshError> {
    use std::io::Read;
    let block = header_value(ctx, line, header, 1)?;
    let last = header_value(ctx, line, header, 2)?;
    let mut out = Vec::new();
    let mut at = 0;
    for (i, &size) in sizes.iter().enumerate() {
        let expected = if i + 1 == sizes.len() && last > 0 { last } else { block };
        let before = out.len();
        flate2::read::ZlibDecoder::new(&body[at..at + size])
            .take(expected as u64 + 1)
            .read_to_end(&mut out)
            .map_err(|e| ctx.err(line, format!("zlib block {i}: {e}")))?;
        if out.len() - before != expected {
            return Err(ctx.err(
                line,
                format!("zlib block {i} inflates to {} bytes, header says {expected}", out.len() - before),
            ));
        }
        at += size;
    }
    Ok(out)
}

/// Splits off `<AppendedData encoding=...>_DATA</AppendedData>`: raw data are not XML.
pub(super) fn split_appended<'a>(bytes: &'a [u8], path: &Path) -> Result<(&'a [u8], Option<Appended<'a>>), MeshError> {
    let tag = b"<AppendedData";
    let Some(start) = bytes.windows(tag.len()).position(|w| w == tag) else {
        return Ok((bytes, None));
    };
    let open_end = bytes[start..].iter().position(|&b| b == b'>').map(|p| start + p);
    let open_end = open_end.ok_or_else(|| file_error(path, "VTP: unterminated <AppendedData> tag"))?;
    let open = String::from_utf8_lossy(&bytes[start..open_end]);
    let base64 = if open.contains("\"base64\"") {
        true
    } else if open.contains("\"raw\"") {
        false
    } else {
        return Err(file_error(path, format!("VTP: {open}>: expected encoding=\"raw\" or \"base64\"")));
    };
    let underscore = bytes[open_end..].iter().position(|&b| b == b'_').map(|p| open_end + p + 1);
    let data_start =
        underscore.ok_or_else(|| file_error(path, "VTP: <AppendedData> lacks the '_' that starts its data"))?;
    let close = b"</AppendedData>";
    let data_end =
        bytes.windows(close.len()).rposition(|w| w == close).filter(|&e| e >= data_start).unwrap_or(bytes.len());
    Ok((&bytes[..start], Some(Appended { base64, data: &bytes[data_start..data_end] })))
}
