//! SIGINT and SIGTERM sent to the launcher: recorded by a handler (an atomic store, async-signal-safe) and
//! picked up by the supervisor, which forwards them to the nodes.

use std::sync::atomic::{AtomicI32, Ordering};
use std::sync::Mutex;

use crate::error::LaunchError;

static PENDING: AtomicI32 = AtomicI32::new(0);
/// How many running graphs want the handler; it is in place while this is above 0.
static USERS: Mutex<usize> = Mutex::new(0);

extern "C" fn record_signal(signal: libc::c_int) {
    PENDING.store(signal, Ordering::SeqCst);
}

/// Sets the disposition of SIGINT and SIGTERM to `handler`.
fn set_handler(handler: libc::sighandler_t) -> Result<(), LaunchError> {
    for signal in [libc::SIGINT, libc::SIGTERM] {
        // SAFETY: a zeroed sigaction is valid; the handler only stores to an atomic.
        let result = unsafe {
            let mut action: libc::sigaction = std::mem::zeroed();
            action.sa_sigaction = handler;
            action.sa_flags = libc::SA_RESTART;
            libc::sigemptyset(&mut action.sa_mask);
            libc::sigaction(signal, &action, std::ptr::null_mut())
        };
        if result != 0 {
            return Err(LaunchError::System {
                what: format!("set the handler of {}", signal_name(signal)),
                source: std::io::Error::last_os_error(),
            });
        }
    }
    Ok(())
}

/// Catches SIGINT and SIGTERM in this process until the matching [`release`].
pub(crate) fn install() -> Result<(), LaunchError> {
    let mut users = USERS.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    if *users == 0 {
        PENDING.store(0, Ordering::SeqCst);
        set_handler(record_signal as extern "C" fn(libc::c_int) as libc::sighandler_t)?;
    }
    *users += 1;
    Ok(())
}

/// Gives SIGINT and SIGTERM their default action back once no graph needs the handler (Ctrl-C works again).
pub(crate) fn release() {
    let mut users = USERS.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    *users = users.saturating_sub(1);
    if *users == 0 {
        // Restoring the default cannot fail for these two signals; nothing to report if it did.
        let _ = set_handler(libc::SIG_DFL);
    }
}

/// The signal received since the last call, if any.
pub(crate) fn take_pending() -> Option<i32> {
    match PENDING.swap(0, Ordering::SeqCst) {
        0 => None,
        signal => Some(signal),
    }
}

/// `SIGTERM`, `SIGKILL`, … for messages.
pub fn signal_name(signal: i32) -> String {
    match signal {
        libc::SIGHUP => "SIGHUP".into(),
        libc::SIGINT => "SIGINT".into(),
        libc::SIGQUIT => "SIGQUIT".into(),
        libc::SIGILL => "SIGILL".into(),
        libc::SIGABRT => "SIGABRT".into(),
        libc::SIGBUS => "SIGBUS".into(),
        libc::SIGFPE => "SIGFPE".into(),
        libc::SIGKILL => "SIGKILL".into(),
        libc::SIGSEGV => "SIGSEGV".into(),
        libc::SIGPIPE => "SIGPIPE".into(),
        libc::SIGTERM => "SIGTERM".into(),
        other => format!("signal {other}"),
    }
}
