//! Standard output that never panics: a closed pipe (`gracht … | head -c0`) ends the command
//! quietly, a full device (`> /dev/full`) is an error message — `println!` would panic on both.

use std::io::Write;

/// Writing standard output failed.
#[derive(Debug, thiserror::Error)]
#[error("cannot write to standard output: {0}")]
pub struct StdoutError(#[source] pub std::io::Error);

impl StdoutError {
    /// Whether the reader went away (a closed pipe): not worth an error message.
    pub fn is_closed_pipe(&self) -> bool {
        self.0.kind() == std::io::ErrorKind::BrokenPipe
    }
}

/// Writes `args` to standard output and flushes it.
pub fn write(args: std::fmt::Arguments<'_>) -> Result<(), StdoutError> {
    let mut out = std::io::stdout().lock();
    out.write_fmt(args)
        .and_then(|()| out.flush())
        .map_err(StdoutError)
}

/// `println!` that returns an error instead of panicking.
#[macro_export]
macro_rules! say {
    ($($t:tt)*) => {
        $crate::output::write(format_args!("{}\n", format_args!($($t)*)))
    };
}

/// `print!` that returns an error instead of panicking.
#[macro_export]
macro_rules! say_raw {
    ($($t:tt)*) => {
        $crate::output::write(format_args!($($t)*))
    };
}
