//! Long calls on a worker thread, the GIL released.
//!
//! The work runs on a worker thread kept from earlier calls (a new one only
//! when every worker is busy): a solve on a thread that solved before finds
//! its allocator arena and thread-local buffers warm, where a fresh thread
//! per call took 4–17 % more CPU time for the paper's task. The calling thread waits for the
//! work with the GIL released, waking every
//! [`POLL`] to run Python's signal handlers (`Python::check_signals`) and to
//! print the work's progress lines on Python's `sys.stderr`. A
//! `KeyboardInterrupt` (Ctrl-C) either sets the work's interrupt flag and
//! waits for it to stop (a solve checks the flag at every iteration and in
//! its factorisations: milliseconds), or leaves work that has no such flag
//! to finish unseen. Other Python threads run meanwhile: two plans solved
//! from two threads run at once.

use pyo3::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{channel, Receiver, RecvTimeoutError, SendError, Sender};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// How often the waiting thread runs Python's signal handlers: Ctrl-C is
/// answered within this plus the time the work takes to stop.
const POLL: Duration = Duration::from_millis(20);

/// The stack of the work's thread: the main thread's size, where the
/// command runs the same solves.
const STACK: usize = 8 << 20;

/// Where the work says how it goes (a line at a time; nothing unless verbose).
#[derive(Clone)]
pub struct Lines(Option<Sender<String>>);

impl Lines {
    /// Print `line` on the caller's `sys.stderr` (when verbose).
    pub fn say(&self, line: String) {
        if let Some(tx) = &self.0 {
            let _ = tx.send(line);
        }
    }

    /// Whether anything is printed.
    pub fn verbose(&self) -> bool {
        self.0.is_some()
    }
}

/// What Ctrl-C does to the work.
pub enum OnInterrupt {
    /// Set the flag and wait for the work to stop (its result comes back with the error).
    Stop(Arc<AtomicBool>),
    /// Raise at once, the work's result unseen; the flag, when given, is set
    /// so that the work stops early instead of running to its end.
    Abandon(Option<Arc<AtomicBool>>),
}

/// How the work ended.
pub struct Finished<T> {
    /// Its result (`None` when abandoned).
    pub value: Option<T>,
    /// The `KeyboardInterrupt` (or a signal handler's exception) raised while it ran.
    pub interrupted: Option<PyErr>,
}

/// A unit of work for a worker: it runs the work and returns what hands
/// the result over, called once the worker is idle again (so that a
/// caller's next call finds it idle).
type Task = Box<dyn FnOnce() -> Box<dyn FnOnce() + Send> + Send>;

/// The idle workers, each waiting on its channel for a task, and the
/// process they belong to.
static IDLE: Mutex<Idle> = Mutex::new(Idle {
    process: 0,
    workers: Vec::new(),
});

struct Idle {
    process: u32,
    workers: Vec<Sender<Task>>,
}

impl Idle {
    /// The idle workers of this process: a child forked from it (Python's
    /// `multiprocessing`) has none of its parent's threads.
    fn workers(&mut self) -> &mut Vec<Sender<Task>> {
        let process = std::process::id();
        if self.process != process {
            self.process = process;
            self.workers.clear();
        }
        &mut self.workers
    }
}

/// Run `task` on an idle worker, or on a new one when none is idle.
fn submit(task: Task) -> std::io::Result<()> {
    let idle = IDLE
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .workers()
        .pop();
    match idle {
        Some(worker) => match worker.send(task) {
            Ok(()) => Ok(()),
            // A worker that is gone (workers never end, but a new one does as well).
            Err(SendError(task)) => start_worker(task),
        },
        None => start_worker(task),
    }
}

/// A new worker, running `first` and then whatever it is sent.
fn start_worker(first: Task) -> std::io::Result<()> {
    let (tx, rx) = channel::<Task>();
    std::thread::Builder::new()
        .name("wip".into())
        .stack_size(STACK)
        .spawn(move || {
            let mut task = first;
            loop {
                let hand_over = task();
                IDLE.lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .workers()
                    .push(tx.clone());
                hand_over();
                match rx.recv() {
                    Ok(next) => task = next,
                    Err(_) => return,
                }
            }
        })?;
    Ok(())
}

/// Run `work` on a worker thread while this one waits with the GIL
/// released, answering signals and printing the work's lines when `verbose`.
pub fn run<T, F>(
    py: Python<'_>,
    verbose: bool,
    on_interrupt: OnInterrupt,
    work: F,
) -> PyResult<Finished<T>>
where
    T: Send + 'static,
    F: FnOnce(&Lines) -> T + Send + 'static,
{
    let (done_tx, done_rx) = channel();
    let (line_tx, line_rx) = channel();
    let lines = Lines(verbose.then_some(line_tx));
    submit(Box::new(move || {
        let value = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| work(&lines)));
        drop(lines);
        Box::new(move || {
            let _ = done_tx.send(value);
        })
    }))
    .map_err(|e| pyo3::exceptions::PyOSError::new_err(format!("cannot start a thread: {e}")))?;
    let mut done_rx = done_rx;
    let mut interrupted = None;
    loop {
        let (rx, got) = py.detach(move || {
            let got = done_rx.recv_timeout(POLL);
            (done_rx, got)
        });
        done_rx = rx;
        print_lines(py, &line_rx)?;
        match got {
            Ok(Ok(value)) => {
                return Ok(Finished {
                    value: Some(value),
                    interrupted,
                })
            }
            Ok(Err(panic)) => {
                let what = panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_default();
                return Err(pyo3::panic::PanicException::new_err(format!(
                    "internal error: {what}"
                )));
            }
            Err(RecvTimeoutError::Disconnected) => {
                return Err(pyo3::panic::PanicException::new_err(
                    "internal error: the work's thread ended without a result",
                ))
            }
            Err(RecvTimeoutError::Timeout) => {}
        }
        if interrupted.is_some() {
            continue;
        }
        if let Err(e) = py.check_signals() {
            match &on_interrupt {
                OnInterrupt::Stop(flag) => {
                    flag.store(true, Ordering::SeqCst);
                    interrupted = Some(e);
                }
                OnInterrupt::Abandon(flag) => {
                    if let Some(flag) = flag {
                        flag.store(true, Ordering::SeqCst);
                    }
                    return Ok(Finished {
                        value: None,
                        interrupted: Some(e),
                    });
                }
            }
        }
    }
}

/// The work's lines so far, on `sys.stderr`.
fn print_lines(py: Python<'_>, lines: &Receiver<String>) -> PyResult<()> {
    let mut pending = lines.try_iter().peekable();
    if pending.peek().is_none() {
        return Ok(());
    }
    let stderr = py.import("sys")?.getattr("stderr")?;
    for line in pending {
        stderr.call_method1("write", (format!("{line}\n"),))?;
    }
    stderr.call_method0("flush")?;
    Ok(())
}

/// Print one line on `sys.stderr` now (the caller holds the GIL).
pub fn say_now(py: Python<'_>, line: &str) -> PyResult<()> {
    let stderr = py.import("sys")?.getattr("stderr")?;
    stderr.call_method1("write", (format!("{line}\n"),))?;
    Ok(())
}
