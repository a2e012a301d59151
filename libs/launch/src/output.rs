//! Where the graph's output goes: every line a node prints, prefixed with `[name] `, and the launcher's own
//! `[launch] ` lines. Relaying the children's output is the supervisor's job, so the default sink prints it;
//! tests capture it instead.

use std::io::{BufRead, BufReader, Read, Write};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

use crate::error::LaunchError;

/// Which stream a line came from (and goes to).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stream {
    Stdout,
    Stderr,
}

/// Receives whole lines, already prefixed, without the line end. Called from several threads.
pub trait OutputSink: Send + Sync {
    fn line(&self, stream: Stream, line: &str);
}

/// Writes each line to this process's stdout or stderr, one locked write per line (lines never interleave).
#[derive(Clone, Copy, Debug, Default)]
pub struct StdioSink;

impl OutputSink for StdioSink {
    fn line(&self, stream: Stream, line: &str) {
        // A closed stdout (a pipe whose reader went away) must not stop the graph: write errors are dropped.
        let _ = match stream {
            Stream::Stdout => writeln!(std::io::stdout().lock(), "{line}"),
            Stream::Stderr => writeln!(std::io::stderr().lock(), "{line}"),
        };
    }
}

/// Keeps every line in memory, in arrival order.
#[derive(Debug, Default)]
pub struct CaptureSink {
    lines: Mutex<Vec<(Stream, String)>>,
}

impl CaptureSink {
    pub fn new() -> Arc<CaptureSink> {
        Arc::new(CaptureSink::default())
    }

    pub fn lines(&self) -> Vec<(Stream, String)> {
        self.lines.lock().map(|l| l.clone()).unwrap_or_default()
    }

    /// The lines of one stream, in order.
    pub fn stream(&self, stream: Stream) -> Vec<String> {
        self.lines().into_iter().filter(|(s, _)| *s == stream).map(|(_, l)| l).collect()
    }
}

impl OutputSink for CaptureSink {
    fn line(&self, stream: Stream, line: &str) {
        if let Ok(mut lines) = self.lines.lock() {
            lines.push((stream, line.to_string()));
        }
    }
}

/// A thread that reads `reader` to its end and hands each line to `sink` as `[name] line`.
pub(crate) fn relay(
    reader: impl Read + Send + 'static,
    name: &str,
    stream: Stream,
    sink: Arc<dyn OutputSink>,
) -> Result<JoinHandle<()>, LaunchError> {
    let prefix = format!("[{name}] ");
    std::thread::Builder::new()
        .name(format!("relay-{name}"))
        .spawn(move || {
            let mut reader = BufReader::new(reader);
            let mut buf = Vec::new();
            loop {
                buf.clear();
                match reader.read_until(b'\n', &mut buf) {
                    Ok(0) | Err(_) => break,
                    Ok(_) => {
                        while buf.last().is_some_and(|b| *b == b'\n' || *b == b'\r') {
                            buf.pop();
                        }
                        sink.line(stream, &format!("{prefix}{}", String::from_utf8_lossy(&buf)));
                    }
                }
            }
        })
        .map_err(|source| LaunchError::System { what: format!("start the output relay of node `{name}`"), source })
}
