//! Ctrl-C and SIGTERM: the first asks the run to checkpoint and stop at the end of
//! its current step (exit 130); a second exits at once. A second signal within
//! [`REPEAT_WINDOW_NS`] of the first is the same request delivered twice and is ignored:
//! GNU `timeout` sends its signal to the command and then to its whole process group, so
//! the command receives it twice within microseconds, and counting that as two made
//! `timeout -s INT T splat run ...` exit at once, without a checkpoint, about half the time.

use std::sync::atomic::{AtomicU64, Ordering};

/// Monotonic time of the first signal \[ns\] (+1, so that 0 means none yet).
static FIRST: AtomicU64 = AtomicU64::new(0);

/// A second signal sooner than this after the first is a duplicate \[ns\].
pub const REPEAT_WINDOW_NS: u64 = 500_000_000;

fn monotonic_ns() -> u64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime is async-signal-safe and writes only `t`.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut t) };
    (t.tv_sec as u64)
        .wrapping_mul(1_000_000_000)
        .wrapping_add(t.tv_nsec as u64)
        .wrapping_add(1)
}

/// Whether a signal at `now` \[ns\], after a first one at `first`, asks to exit at once.
fn exits_now(first: u64, now: u64) -> bool {
    now.saturating_sub(first) >= REPEAT_WINDOW_NS
}

extern "C" fn on_signal(_sig: libc::c_int) {
    // Only async-signal-safe calls here: clock_gettime, atomics and _exit.
    let now = monotonic_ns();
    if let Err(first) = FIRST.compare_exchange(0, now, Ordering::SeqCst, Ordering::SeqCst)
        && exits_now(first, now)
    {
        unsafe { libc::_exit(130) };
    }
}

/// Installs the handler for SIGINT and SIGTERM (the signal a batch system sends before it
/// kills a job).
pub fn install() {
    let handler = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
    // SAFETY: the handler only reads the clock, touches an atomic and calls _exit, all
    // async-signal-safe.
    unsafe {
        libc::signal(libc::SIGINT, handler);
        libc::signal(libc::SIGTERM, handler);
    }
}

/// Whether an interrupt has arrived.
pub fn requested() -> bool {
    FIRST.load(Ordering::SeqCst) > 0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_a_later_second_signal_exits_at_once() {
        let first = monotonic_ns();
        assert!(first > 0 && monotonic_ns() >= first);
        assert!(!exits_now(first, first));
        assert!(!exits_now(first, first + 1_000));
        assert!(!exits_now(first, first + REPEAT_WINDOW_NS - 1));
        assert!(exits_now(first, first + REPEAT_WINDOW_NS));
        assert!(exits_now(first, first + 60_000_000_000));
        assert!(
            !exits_now(first, first - 1),
            "a clock read out of order is a duplicate"
        );
    }
}
