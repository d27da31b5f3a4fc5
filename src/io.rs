//! The CLI's side of output: the library's atomic writer
//! (`wip_format::output`: all outputs or none, never through a link the
//! program did not make) and the standard output's macros.

pub use wip_format::output::{check_outputs, write_atomic, write_owned, Outputs};

/// Whether `err` is a write to a closed standard output (`wip replay PLAN | head -3`),
/// which every command treats as a normal end.
pub fn is_broken_pipe(err: &anyhow::Error) -> bool {
    err.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// `println!` that returns the error of a closed standard output instead of
/// panicking: `outln!(...)?;` (main turns a broken pipe into a normal end).
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*)
    }};
}

/// `print!` that returns the error of a closed standard output; see [`outln!`].
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        write!(std::io::stdout().lock(), $($arg)*)
    }};
}
pub(crate) use {out, outln};
