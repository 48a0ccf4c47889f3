//! Printing to stdout without panicking: a reader that went away (`sionne inspect F | head
//! -1`) ends the command quietly with exit code 1, a full stdout (`> /dev/full`) says so in
//! one line. (`print!` panics on both.)

use crate::error::Error;
use std::io::Write;

/// Print `text` to stdout and flush it.
///
/// # Errors
///
/// [`Error::StdoutClosed`] when the pipe's reader is gone, [`Error::Write`] naming stdout
/// otherwise.
pub fn print(text: &str) -> Result<(), Error> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(|e| {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                Error::StdoutClosed
            } else {
                Error::write("stdout", "", e)
            }
        })
}
