//! A byte cursor over a file mixing text lines and raw binary blocks (VTK legacy, PLY),
//! tracking the line number for error messages.

use std::path::Path;

use super::file_error;
use super::values::Scalar;
use crate::MeshError;

pub(crate) struct Cursor<'a> {
    data: &'a [u8],
    pos: usize,
    line: usize,
    path: &'a Path,
    what: &'static str,
    /// `rest_of_line` stops before the newline so errors about a header line name it;
    /// the newline is taken by the next read.
    pending_newline: bool,
}

impl<'a> Cursor<'a> {
    pub fn new(data: &'a [u8], path: &'a Path, what: &'static str) -> Self {
        Cursor { data, pos: 0, line: 1, path, what, pending_newline: false }
    }

    /// An error at the current line.
    pub fn error(&self, message: impl AsRef<str>) -> MeshError {
        file_error(self.path, format!("{} line {}: {}", self.what, self.line, message.as_ref()))
    }

    pub fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }

    /// True when only whitespace is left.
    pub fn at_end(&self) -> bool {
        self.data[self.pos..].iter().all(|b| b.is_ascii_whitespace())
    }

    fn take_pending_newline(&mut self) {
        if self.pending_newline && self.data.get(self.pos) == Some(&b'\n') {
            self.pos += 1;
            self.line += 1;
        }
        self.pending_newline = false;
    }

    fn skip_whitespace(&mut self) {
        self.pending_newline = false;
        while let Some(&b) = self.data.get(self.pos) {
            if !b.is_ascii_whitespace() {
                break;
            }
            if b == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
    }

    /// Next whitespace-separated token, or None at the end.
    pub fn token(&mut self) -> Result<Option<&'a str>, MeshError> {
        self.skip_whitespace();
        let start = self.pos;
        while self.pos < self.data.len() && !self.data[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        if start == self.pos {
            return Ok(None);
        }
        std::str::from_utf8(&self.data[start..self.pos])
            .map(Some)
            .map_err(|_| self.error("expected text, found non-UTF-8 bytes"))
    }

    /// Next token, which must exist; `expected` says what it should be.
    pub fn expect_token(&mut self, expected: &str) -> Result<&'a str, MeshError> {
        self.token()?.ok_or_else(|| self.error(format!("file ends where {expected} was expected")))
    }

    /// True (and consumed) when the next token is `word`; otherwise nothing is consumed.
    pub fn peek_keyword(&mut self, word: &str) -> bool {
        let (pos, line, pending) = (self.pos, self.line, self.pending_newline);
        match self.token() {
            Ok(Some(t)) if t.eq_ignore_ascii_case(word) => true,
            _ => {
                self.pos = pos;
                self.line = line;
                self.pending_newline = pending;
                false
            }
        }
    }

    /// The rest of the current line (without the newline), consuming the newline.
    pub fn rest_of_line(&mut self) -> &'a str {
        self.take_pending_newline();
        let start = self.pos;
        while self.pos < self.data.len() && self.data[self.pos] != b'\n' {
            self.pos += 1;
        }
        let text = &self.data[start..self.pos];
        self.pending_newline = true;
        std::str::from_utf8(text).unwrap_or("").trim_end_matches('\r')
    }

    /// `n` values of `ty`: raw bytes when `binary`, else text tokens. The count is
    /// checked against the bytes left before anything is allocated.
    pub fn values(
        &mut self,
        n: usize,
        ty: Scalar,
        binary: bool,
        big_endian: bool,
        what: &str,
    ) -> Result<Vec<f64>, MeshError> {
        if binary {
            self.take_pending_newline();
        }
        let min_bytes = if binary { ty.size() } else { 2 };
        let needed = n.checked_mul(min_bytes).ok_or_else(|| self.error(format!("{what}: count {n} is too large")))?;
        if needed > self.remaining() + usize::from(!binary) {
            return Err(self.error(format!(
                "{what}: expected {n} values of {} bytes{}, but only {} bytes are left (truncated file?)",
                if binary { ty.size() } else { 2 },
                if binary { "" } else { " or more as text" },
                self.remaining()
            )));
        }
        if binary {
            let bytes = &self.data[self.pos..self.pos + needed];
            self.pos += needed;
            return Ok(ty.decode_all(bytes, big_endian));
        }
        let mut out = Vec::with_capacity(n);
        for i in 0..n {
            let t = self.token()?.ok_or_else(|| self.error(format!("{what}: file ends after {i} of {n} values")))?;
            let v = parse_number(t, ty)
                .ok_or_else(|| self.error(format!("{what}: value {i} is '{t}', expected a number of type {ty:?}")))?;
            out.push(v);
        }
        Ok(out)
    }

    /// One binary value (PLY list counts).
    pub fn binary_value(&mut self, ty: Scalar, big_endian: bool, what: &str) -> Result<f64, MeshError> {
        self.take_pending_newline();
        if self.remaining() < ty.size() {
            return Err(self.error(format!("{what}: file ends inside a binary value (truncated file?)")));
        }
        let v = ty.decode(&self.data[self.pos..self.pos + ty.size()], big_endian);
        self.pos += ty.size();
        Ok(v)
    }
}

/// Parses a text number: integers exactly for integer types, floats in any Rust/C form.
pub(crate) fn parse_number(t: &str, ty: Scalar) -> Option<f64> {
    if ty.is_integer() {
        if let Ok(i) = t.parse::<i64>() {
            return Some(i as f64);
        }
        if let Ok(u) = t.parse::<u64>() {
            return Some(u as f64);
        }
    }
    t.parse::<f64>().ok()
}
