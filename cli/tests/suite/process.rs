//! Running the `poekin` binary with text on its stdin, as the JSON-lines commands are used.

use std::io::Write;
use std::process::{Command, Output, Stdio};

/// Runs `poekin args…` with `input` on stdin (closed after it) and collects its output. The
/// input is written from a thread: a command answers each line as it reads it, so the output
/// pipe can fill while the input is still being written.
pub fn poekin_with_stdin(args: &[&str], input: &str) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_poekin"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run poekin");
    let mut stdin = child.stdin.take().expect("a piped stdin");
    let text = input.to_string();
    let writer = std::thread::spawn(move || stdin.write_all(text.as_bytes()));
    let out = child.wait_with_output().expect("poekin's output");
    // A command that stops reading early (a usage error) closes the pipe: not a test failure.
    let _ = writer.join().expect("the writer thread");
    out
}
