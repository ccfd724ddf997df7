//! The CLI's printing, which never panics on a closed pipe. Rust starts programs with SIGPIPE
//! ignored, so writing to a pipe whose reader has gone (`arlight config check F | head -1`) fails
//! with EPIPE, and `println!` turns that failure into a panic. SIGPIPE stays ignored rather than
//! reset to the Unix default: the launcher, the demo and the bench supervise node processes they
//! must stop, and the recorder must close its bag, so a closed pipe killing them would leave
//! orphaned nodes and unreadable files. Lines to a closed stream are dropped instead ([`say!`],
//! [`say_err!`]); a subcommand whose output is its product and has no end (`topic echo`) writes
//! with [`stdout`] and stops on the error.
use std::io::{self, Write};

/// Writes `text` to stdout; `Err` (`BrokenPipe` once the reader has gone) for a caller that stops.
pub fn stdout(text: std::fmt::Arguments) -> io::Result<()> {
    io::stdout().lock().write_fmt(text)
}

/// Writes `text` to stderr.
pub fn stderr(text: std::fmt::Arguments) -> io::Result<()> {
    io::stderr().lock().write_fmt(text)
}

/// `println!` that drops the line when stdout is closed.
macro_rules! say {
    () => {
        say!("")
    };
    ($($arg:tt)*) => {{
        let _ = $crate::out::stdout(format_args!("{}\n", format_args!($($arg)*)));
    }};
}

/// `eprintln!` that drops the line when stderr is closed.
macro_rules! say_err {
    ($($arg:tt)*) => {{
        let _ = $crate::out::stderr(format_args!("{}\n", format_args!($($arg)*)));
    }};
}
