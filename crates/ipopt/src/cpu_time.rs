//! IPOPT's CPU clock, answered per thread during a solve, without a system
//! call per reading.
//!
//! IPOPT 3.11.9 times its parts with `getrusage(RUSAGE_SELF)`, four calls per
//! timed task and no option to turn them off (3.12 added one): about 8000
//! calls in the paper task's 11-iteration solve. `RUSAGE_SELF` is a system
//! call that sums every thread of the process under a lock (about 1 µs or
//! more each on a shared virtual machine); even the thread's own
//! `RUSAGE_THREAD` costs about 1 µs, milliseconds of a paper-task solve. This module
//! defines `getrusage` in the program, which the dynamic linker binds
//! libipopt's calls to (the executable comes first in the symbol lookup). On
//! a thread inside a solve it answers `RUSAGE_SELF` with that thread's usage,
//! which is also the right clock for IPOPT's `max_cpu_time` and timing
//! statistics when solves run in parallel threads (the process's usage
//! counts the other solves too).
//!
//! The kernel is asked at most once per [`REFRESH`]: in between, the answer
//! is the last measurement plus the wall time since (added to the user
//! time), as if the thread had run all along. An answer is never below an
//! earlier one. So IPOPT's CPU times run ahead of the thread's by at most
//! the time it waited within one [`REFRESH`] window, and never further: the
//! next measurement catches up (tested below; the kernel's own account of a
//! running thread lags by up to a scheduler tick). Every other
//! call, and every call outside a solve, is passed to the kernel unchanged.

use std::cell::Cell;
use std::os::raw::c_int;
use std::time::{Duration, Instant};

/// How often the kernel is asked during a solve: a system call per
/// [`REFRESH`] costs 0.2 % of the thread's time, and bounds how far IPOPT's
/// CPU clock may run ahead of the thread's (see the module docs).
pub(crate) const REFRESH: Duration = Duration::from_micros(500);

thread_local! {
    /// Set while this thread runs IPOPT.
    static PER_THREAD: Cell<bool> = const { Cell::new(false) };
    /// This thread's last measurement inside a solve, and when it was taken.
    static LAST: Cell<Option<(Instant, libc::rusage)>> = const { Cell::new(None) };
    /// The last answer's user and system times (µs): answers never go back.
    static FLOOR: Cell<(i64, i64)> = const { Cell::new((0, 0)) };
}

/// A `timeval` in microseconds.
fn micros(t: libc::timeval) -> i64 {
    t.tv_sec * 1_000_000 + t.tv_usec
}

/// Microseconds as a `timeval`.
fn timeval(us: i64) -> libc::timeval {
    libc::timeval {
        tv_sec: us.div_euclid(1_000_000),
        tv_usec: us.rem_euclid(1_000_000),
    }
}

/// Answers `RUSAGE_SELF` with this thread's usage until dropped.
pub(crate) struct ThreadClock {
    was: bool,
}

impl ThreadClock {
    pub(crate) fn enter() -> ThreadClock {
        // Keeps the interposer linked into every program that solves (the
        // linker would otherwise drop an unreferenced object).
        std::hint::black_box(getrusage as unsafe extern "C" fn(c_int, *mut libc::rusage) -> c_int);
        ThreadClock {
            was: PER_THREAD.with(|f| f.replace(true)),
        }
    }
}

impl Drop for ThreadClock {
    fn drop(&mut self) {
        PER_THREAD.with(|f| f.set(self.was));
    }
}

/// Whether IPOPT's clock calls reach this module: the first `getrusage` in
/// the program's symbol lookup, which libipopt's reference binds to, is
/// ours. When not (a program that loads libipopt some other way), IPOPT
/// still works, with the process clock and its cost.
pub fn cpu_clock_is_per_thread() -> bool {
    // SAFETY: a NUL-terminated name; RTLD_DEFAULT searches the global scope.
    let found = unsafe { libc::dlsym(libc::RTLD_DEFAULT, c"getrusage".as_ptr()) };
    let ours = getrusage as unsafe extern "C" fn(c_int, *mut libc::rusage) -> c_int;
    found as usize == ours as usize
}

/// The C library's `getrusage`, as IPOPT calls it (see the module docs).
///
/// # Safety
///
/// As for `getrusage(2)`: `usage` must point to writable memory for one
/// `struct rusage`; the kernel checks it and returns `EFAULT` otherwise.
#[no_mangle]
pub unsafe extern "C" fn getrusage(who: c_int, usage: *mut libc::rusage) -> c_int {
    // `try_with`: a thread-local is gone while its thread exits; answer as
    // the kernel would then.
    let per_thread = PER_THREAD.try_with(|f| f.get()).unwrap_or(false);
    // A null `usage` gets the kernel's answer too (EFAULT, errno included).
    if !(per_thread && who == libc::RUSAGE_SELF) || usage.is_null() {
        return unsafe { kernel_getrusage(who, usage) };
    }
    let now = Instant::now();
    let last = LAST.try_with(|l| l.get()).ok().flatten();
    let (taken, measured) = match last {
        Some((taken, measured)) if now.duration_since(taken) < REFRESH => (taken, measured),
        _ => {
            let r = unsafe { kernel_getrusage(libc::RUSAGE_THREAD, usage) };
            if r != 0 {
                return r;
            }
            // SAFETY: the kernel has just filled it.
            let measured = unsafe { usage.read() };
            let _ = LAST.try_with(|l| l.set(Some((now, measured))));
            (now, measured)
        }
    };
    let ran = now.duration_since(taken).as_micros() as i64;
    let floor = FLOOR.try_with(|f| f.get()).unwrap_or((0, 0));
    let user = (micros(measured.ru_utime) + ran).max(floor.0);
    let system = micros(measured.ru_stime).max(floor.1);
    let _ = FLOOR.try_with(|f| f.set((user, system)));
    let mut answer = measured;
    answer.ru_utime = timeval(user);
    answer.ru_stime = timeval(system);
    // SAFETY: non-null, and the caller provides room for one rusage.
    unsafe { usage.write(answer) };
    0
}

/// CPU time (s) the calling thread has used so far, by the kernel's
/// per-thread clock: against the wall time of a stretch of work it tells
/// computing from waiting (a thread the scheduler did not run).
pub fn thread_cpu_seconds() -> f64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: a valid timespec to write into; the clock exists on Linux.
    let r = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    if r != 0 {
        return f64::NAN;
    }
    t.tv_sec as f64 + 1e-9 * t.tv_nsec as f64
}

/// The system call itself (what the C library's `getrusage` does).
///
/// # Safety
///
/// As for `getrusage(2)`; the kernel checks `usage` (EFAULT).
unsafe fn kernel_getrusage(who: c_int, usage: *mut libc::rusage) -> c_int {
    // SAFETY: the system call checks `usage` itself, as the C library does.
    let r = unsafe { libc::syscall(libc::SYS_getrusage, who, usage) };
    if r < 0 {
        // `syscall` has set errno, as getrusage would.
        -1
    } else {
        0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// User plus system time. Not user time alone: when a thread exits, the
    /// kernel re-splits its total between the two for the process's account,
    /// so only the sum is the same on both sides (a user-time check failed
    /// with 47.8 ms seen of a thread's 50 ms).
    fn cpu_seconds(who: c_int) -> f64 {
        let mut u = std::mem::MaybeUninit::<libc::rusage>::zeroed();
        // SAFETY: a valid rusage to write into.
        assert_eq!(unsafe { getrusage(who, u.as_mut_ptr()) }, 0);
        // SAFETY: written by the kernel on success.
        let u = unsafe { u.assume_init() };
        let seconds = |t: libc::timeval| t.tv_sec as f64 + 1e-6 * t.tv_usec as f64;
        seconds(u.ru_utime) + seconds(u.ru_stime)
    }

    /// Burns this thread's own CPU time until it has used `seconds` more
    /// (by the kernel's thread clock, so that a slow or shared machine, or
    /// valgrind, changes how long it takes, not how much it uses).
    fn burn(seconds: f64) {
        let start = cpu_seconds(libc::RUSAGE_THREAD);
        let mut x = 0u64;
        while cpu_seconds(libc::RUSAGE_THREAD) - start < seconds {
            for _ in 0..10_000 {
                x = std::hint::black_box(x.wrapping_add(1));
            }
        }
    }

    #[test]
    fn the_thread_cpu_clock_counts_work_not_waiting() {
        let t0 = thread_cpu_seconds();
        std::thread::sleep(Duration::from_millis(50));
        let slept = thread_cpu_seconds() - t0;
        assert!(
            (0.0..0.02).contains(&slept),
            "{slept} s of CPU in a 50 ms sleep"
        );
        // Against the kernel's own rusage account of this thread.
        let (r0, t1) = (cpu_seconds(libc::RUSAGE_THREAD), thread_cpu_seconds());
        burn(0.03);
        let (r1, t2) = (cpu_seconds(libc::RUSAGE_THREAD), thread_cpu_seconds());
        assert!(t2 - t1 >= 0.029, "{} s of CPU burning 30 ms", t2 - t1);
        assert!(
            ((t2 - t1) - (r1 - r0)).abs() < 0.005,
            "clock {} s, rusage {} s",
            t2 - t1,
            r1 - r0
        );
    }

    #[test]
    fn the_program_s_getrusage_is_this_one() {
        // What libipopt's calls bind to: the first definition in the lookup order.
        assert!(cpu_clock_is_per_thread());
    }

    #[test]
    fn inside_a_solve_the_process_clock_is_the_thread_clock() {
        // Another thread burns 50 ms of CPU while this one waits for it: the
        // process clock sees them, this thread's does not.
        let p0 = cpu_seconds(libc::RUSAGE_SELF);
        let (self_inside, thread_inside) = {
            let _clock = ThreadClock::enter();
            let start = (
                cpu_seconds(libc::RUSAGE_SELF),
                cpu_seconds(libc::RUSAGE_THREAD),
            );
            std::thread::spawn(|| burn(0.05)).join().unwrap();
            let end = (
                cpu_seconds(libc::RUSAGE_SELF),
                cpu_seconds(libc::RUSAGE_THREAD),
            );
            (end.0 - start.0, end.1 - start.1)
        };
        let p1 = cpu_seconds(libc::RUSAGE_SELF);
        assert!(self_inside < 0.04, "RUSAGE_SELF inside {self_inside} s");
        assert!((self_inside - thread_inside).abs() < 0.01);
        assert!(p1 - p0 >= 0.05, "process clock {p0} → {p1}");
        // Two calls in a row inside a solve: the second answer is the
        // first's plus the wall time between them (no new measurement),
        // never less; after spinning past the refresh window, a new one.
        {
            let _clock = ThreadClock::enter();
            let mut u = [std::mem::MaybeUninit::<libc::rusage>::zeroed(); 2];
            // SAFETY: valid rusages to write into.
            unsafe {
                assert_eq!(getrusage(libc::RUSAGE_SELF, u[0].as_mut_ptr()), 0);
                assert_eq!(getrusage(libc::RUSAGE_SELF, u[1].as_mut_ptr()), 0);
            }
            // SAFETY: both written above.
            let (a, b) = unsafe { (u[0].assume_init(), u[1].assume_init()) };
            let step =
                micros(b.ru_utime) + micros(b.ru_stime) - micros(a.ru_utime) - micros(a.ru_stime);
            // Never backwards; small (valgrind is slow).
            assert!(
                (0..10_000).contains(&step),
                "{step} µs between two calls in a row"
            );
            let before = cpu_seconds(libc::RUSAGE_SELF);
            burn(0.005);
            let after = cpu_seconds(libc::RUSAGE_SELF);
            // `before` may run ahead of the thread by up to one window.
            assert!(
                after - before >= 0.005 - REFRESH.as_secs_f64(),
                "a fresh measurement after spinning: {before} → {after}"
            );
        }
        // A bad `who` fails as the kernel says (a valid pointer: valgrind
        // reports a null one as an error even where the kernel refuses it).
        let mut u = std::mem::MaybeUninit::<libc::rusage>::zeroed();
        // SAFETY: a valid rusage; the kernel answers EINVAL.
        assert_eq!(unsafe { getrusage(12345, u.as_mut_ptr()) }, -1);
    }

    /// The answers inside a solve, while the thread mostly sleeps: a
    /// sleeping thread uses no CPU, so they may run ahead of the kernel's
    /// account by at most one refresh window, and they never go back.
    /// Without the refresh they would count the 200 ms of sleeps.
    #[test]
    fn a_waiting_thread_s_clock_runs_ahead_by_at_most_one_window() {
        let _clock = ThreadClock::enter();
        let start = (
            cpu_seconds(libc::RUSAGE_SELF),
            cpu_seconds(libc::RUSAGE_THREAD),
        );
        let mut previous = start.0;
        let wall = Duration::from_millis(200);
        let deadline = Instant::now() + wall;
        while Instant::now() < deadline {
            // Shorter than the window: most answers are extrapolated.
            std::thread::sleep(Duration::from_micros(200));
            let answer = cpu_seconds(libc::RUSAGE_SELF);
            assert!(
                answer >= previous,
                "the clock went back: {previous} → {answer}"
            );
            previous = answer;
        }
        let used = cpu_seconds(libc::RUSAGE_THREAD) - start.1;
        let answered = previous - start.0;
        // The kernel's account of a running thread lags by up to a
        // scheduler tick (10 ms at the lowest usual rate), at the start and
        // at the end of the loop.
        let slack = REFRESH.as_secs_f64() + 0.020;
        assert!(
            answered <= used + slack,
            "answered {answered} s of CPU, the thread used {used} s in {wall:?} of sleeps"
        );
        // The check tells a clock that counts the sleeps (valgrind makes the
        // loop itself use about a quarter of its time).
        assert!(
            used + slack < 0.75 * wall.as_secs_f64(),
            "the loop used {used} s of {wall:?}: too busy to tell"
        );
    }
}
