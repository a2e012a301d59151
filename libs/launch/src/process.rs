//! One node process: started in its own process group (so a terminal's Ctrl-C reaches only the launcher, and a
//! stop reaches the node's own children too), with its output relayed, and ended without leaving a zombie or
//! an orphan.

use std::fmt;
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::error::LaunchError;
use crate::output::{relay, OutputSink, Stream};
use crate::signals::signal_name;

/// How a node process ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NodeExit {
    Code(i32),
    Signal(i32),
    /// Still there after SIGKILL and the reaping timeout (a process stuck in the kernel); left behind.
    NotReaped,
}

impl NodeExit {
    pub fn is_clean(self) -> bool {
        self == NodeExit::Code(0)
    }
}

impl fmt::Display for NodeExit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            NodeExit::Code(code) => write!(f, "exit code {code}"),
            NodeExit::Signal(signal) => write!(f, "killed by {}", signal_name(*signal)),
            NodeExit::NotReaped => f.write_str("still running after SIGKILL"),
        }
    }
}

/// A started node process.
pub(crate) struct Running {
    child: Child,
    relays: Vec<JoinHandle<()>>,
}

impl Running {
    pub(crate) fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Sends `signal` to the node's whole process group (the node and whatever it started).
    pub(crate) fn signal_group(&self, signal: i32) {
        // The leader is not reaped yet, so its pid (the group id) cannot have been reused.
        // SAFETY: kill has no memory effects.
        unsafe { libc::kill(-(self.pid() as libc::pid_t), signal) };
    }

    /// Whether the node has ended, without reaping it (the group id stays valid until `reap`).
    pub(crate) fn has_exited(&self) -> bool {
        // SAFETY: a zeroed siginfo_t is valid for waitid to fill.
        let mut info: libc::siginfo_t = unsafe { std::mem::zeroed() };
        let flags = libc::WEXITED | libc::WNOHANG | libc::WNOWAIT;
        let result = unsafe { libc::waitid(libc::P_PID, self.pid() as libc::id_t, &mut info, flags) };
        if result != 0 {
            // ECHILD: someone else in this process reaped it already; it has ended either way.
            return std::io::Error::last_os_error().raw_os_error() == Some(libc::ECHILD);
        }
        // SAFETY: si_pid is set by waitid when a child changed state, and left 0 otherwise (WNOHANG).
        unsafe { info.si_pid() != 0 }
    }

    /// After the node has exited: kills what remains of its group, reaps it, and waits (bounded) for its output
    /// to be relayed to the end.
    pub(crate) fn reap(mut self) -> NodeExit {
        self.signal_group(libc::SIGKILL);
        let exit = match self.child.wait() {
            Ok(status) => match (status.code(), status.signal()) {
                (Some(code), _) => NodeExit::Code(code),
                (None, Some(signal)) => NodeExit::Signal(signal),
                (None, None) => NodeExit::NotReaped,
            },
            Err(_) => NodeExit::NotReaped,
        };
        reap_group_members(self.pid(), Duration::from_secs(1));
        finish_relays(std::mem::take(&mut self.relays), Duration::from_secs(2));
        exit
    }

    /// Kills the group and reaps the node, waiting at most `timeout` for it to go.
    pub(crate) fn kill_and_reap(self, timeout: Duration) -> NodeExit {
        self.signal_group(libc::SIGKILL);
        let deadline = Instant::now() + timeout;
        while !self.has_exited() {
            if Instant::now() >= deadline {
                return NodeExit::NotReaped;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        self.reap()
    }
}

/// Makes this process the reaper of its orphaned descendants, so the children a node leaves behind (already
/// SIGKILLed with its group) become ours to reap instead of zombies waiting for init.
pub(crate) fn become_subreaper() -> Result<(), LaunchError> {
    // SAFETY: prctl with an integer argument has no memory effects.
    if unsafe { libc::prctl(libc::PR_SET_CHILD_SUBREAPER, 1 as libc::c_ulong) } == 0 {
        Ok(())
    } else {
        Err(LaunchError::System {
            what: "become the subreaper of the node processes".to_string(),
            source: std::io::Error::last_os_error(),
        })
    }
}

/// Reaps what is left of group `pgid` once its leader is gone: each member has been reparented to this
/// process (the subreaper) and SIGKILLed. Stops when no child of ours is in the group, or at `timeout`.
fn reap_group_members(pgid: u32, timeout: Duration) {
    let deadline = Instant::now() + timeout;
    loop {
        let mut status = 0;
        // SAFETY: waitpid writes only the status integer.
        let reaped = unsafe { libc::waitpid(-(pgid as libc::pid_t), &mut status, libc::WNOHANG) };
        match reaped {
            -1 => return, // ECHILD: none left
            0 if Instant::now() >= deadline => return,
            0 => std::thread::sleep(Duration::from_millis(2)),
            _ => {}
        }
    }
}

/// Joins the relay threads that end within `timeout`; the others (a pipe some escaped process still holds) are
/// left to end on their own.
fn finish_relays(relays: Vec<JoinHandle<()>>, timeout: Duration) {
    let deadline = Instant::now() + timeout;
    while relays.iter().any(|r| !r.is_finished()) && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(2));
    }
    for relay in relays.into_iter().filter(|r| r.is_finished()) {
        let _ = relay.join();
    }
}

/// Starts `binary ARGS` with `env` added to the launcher's environment, in a new process group, with stdout and
/// stderr relayed to `sink` under `[name] `. The node gets SIGTERM should the launcher die without stopping it.
pub(crate) fn spawn(
    name: &str,
    binary: &Path,
    args: &[String],
    env: &[(String, String)],
    sink: &Arc<dyn OutputSink>,
) -> Result<Running, LaunchError> {
    let mut command = Command::new(binary);
    command.args(args).envs(env.iter().map(|(k, v)| (k, v)));
    command.stdin(Stdio::null()).stdout(Stdio::piped()).stderr(Stdio::piped());
    command.process_group(0);
    // SAFETY: getpid has no memory effects.
    let launcher = unsafe { libc::getpid() };
    // SAFETY: only async-signal-safe calls (prctl, getppid) run between fork and exec.
    unsafe {
        command.pre_exec(move || {
            if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM as libc::c_ulong) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            if libc::getppid() != launcher {
                return Err(std::io::Error::other("the launcher ended before the node started"));
            }
            Ok(())
        });
    }
    let mut child = command.spawn().map_err(|source| LaunchError::Spawn {
        node: name.to_string(),
        binary: binary.to_path_buf(),
        source,
    })?;
    let mut relays = Vec::with_capacity(2);
    let outputs = (child.stdout.take(), child.stderr.take());
    let started = (|| {
        if let Some(out) = outputs.0 {
            relays.push(relay(out, name, Stream::Stdout, sink.clone())?);
        }
        if let Some(err) = outputs.1 {
            relays.push(relay(err, name, Stream::Stderr, sink.clone())?);
        }
        Ok(())
    })();
    let running = Running { child, relays };
    match started {
        Ok(()) => Ok(running),
        Err(e) => {
            running.kill_and_reap(Duration::from_secs(10));
            Err(e)
        }
    }
}
