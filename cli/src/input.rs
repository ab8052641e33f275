//! The one bounded line reader of the command line: JSON lines on stdin (`poekin fk`, `jacobian`,
//! `ik`; see `lines::each_line`) and the `--poses` file of `poekin path` (see `poses`) are read
//! through [`each_line`]. Each caller words its own messages from [`LineError`], and says what
//! an over-long line does ([`OverLong`]).

use std::io::{BufRead, Read};

/// What becomes of a line longer than the limit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum OverLong {
    /// Its rest is discarded (in bounded memory) before the caller hears of it, and reading
    /// goes on: one bad query on stdin spoils only its own answer.
    Skip,
    /// The caller hears of it and reading stops without looking further: a file with no line
    /// ends (or a device such as /dev/zero) would otherwise be read to its end, or forever.
    Stop,
}

/// Why a line is not handed over as text.
#[derive(Debug)]
pub(crate) enum LineError {
    /// Longer than the limit (in bytes, line end not counted).
    TooLong,
    /// Not UTF-8: the first invalid byte `byte`, at 0-based byte `offset` of the line after a
    /// byte-order mark of `bom` bytes (3 on a first line that starts with one, else 0).
    NotUtf8 { offset: usize, byte: u8, bom: usize },
    /// The input failed (stdin is a directory, a broken device); reading stops, since the same
    /// error would repeat forever.
    Read(std::io::Error),
}

/// The UTF-8 byte-order mark, dropped from the start of the first line.
const BOM: &[u8] = b"\xEF\xBB\xBF";

/// Calls `f(n, line)` for every line of `input` (1-based `n`) until it returns `false` or the
/// input ends. A line loses its `\n` or `\r\n` (or a lone `\r` before the end of the input),
/// the first line a UTF-8 byte-order mark. Each line is held in memory up to `max_bytes` bytes
/// (line end not counted); a longer one is an `Err(`[`LineError::TooLong`]`)`, then what
/// `over_long` says. A line that is not UTF-8 is an `Err` for that line, and reading goes on.
/// A read error is one `Err(`[`LineError::Read`]`)`, then reading stops.
pub(crate) fn each_line(
    input: &mut impl BufRead,
    max_bytes: usize,
    over_long: OverLong,
    mut f: impl FnMut(usize, Result<&str, LineError>) -> bool,
) {
    let mut buf = Vec::new();
    for n in 1.. {
        buf.clear();
        // One byte more than the limit tells a line of exactly `max_bytes` and its `\n` from a
        // longer one.
        let read = input
            .by_ref()
            .take(max_bytes as u64 + 1)
            .read_until(b'\n', &mut buf);
        match read {
            Ok(0) => return,
            Ok(_) => {}
            Err(e) => {
                f(n, Err(LineError::Read(e)));
                return;
            }
        }
        let line = if buf.len() > max_bytes && buf.last() != Some(&b'\n') {
            match over_long {
                OverLong::Stop => {
                    f(n, Err(LineError::TooLong));
                    return;
                }
                OverLong::Skip => {
                    // A failure while skipping is reported instead of the length: it ends the
                    // reading either way.
                    if let Err(e) = skip_line(input) {
                        f(n, Err(LineError::Read(e)));
                        return;
                    }
                    Err(LineError::TooLong)
                }
            }
        } else {
            let mut bytes = buf.strip_suffix(b"\n").unwrap_or(&buf);
            bytes = bytes.strip_suffix(b"\r").unwrap_or(bytes);
            let mut bom = 0;
            if n == 1
                && let Some(rest) = bytes.strip_prefix(BOM)
            {
                bytes = rest;
                bom = BOM.len();
            }
            std::str::from_utf8(bytes).map_err(|e| LineError::NotUtf8 {
                offset: e.valid_up_to(),
                byte: bytes[e.valid_up_to()],
                bom,
            })
        };
        if !f(n, line) {
            return;
        }
    }
}

/// Discards input up to and including the next `\n`, in bounded memory.
fn skip_line(input: &mut impl BufRead) -> std::io::Result<()> {
    loop {
        let chunk = match input.fill_buf() {
            Ok(c) => c,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        if chunk.is_empty() {
            return Ok(());
        }
        match chunk.iter().position(|&b| b == b'\n') {
            Some(i) => {
                input.consume(i + 1);
                return Ok(());
            }
            None => {
                let k = chunk.len();
                input.consume(k);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every call of `f`, with lines read through a small buffer so that lines span refills.
    fn lines_of(
        input: impl Read,
        max: usize,
        over_long: OverLong,
    ) -> Vec<(usize, Result<String, String>)> {
        let mut out = Vec::new();
        let mut input = std::io::BufReader::with_capacity(7, input);
        each_line(&mut input, max, over_long, |n, l| {
            out.push((n, l.map(str::to_string).map_err(|e| format!("{e:?}"))));
            true
        });
        out
    }

    #[test]
    fn line_ends_and_the_byte_order_mark() {
        let got = lines_of(
            &b"\xEF\xBB\xBFa\r\nb\n\r\n\xEF\xBB\xBFc\r\r\nlast\r"[..],
            100,
            OverLong::Skip,
        );
        let want = ["a", "b", "", "\u{feff}c\r", "last"];
        assert_eq!(got.len(), want.len());
        for (k, (n, line)) in got.iter().enumerate() {
            assert_eq!((*n, line.as_deref()), (k + 1, Ok(want[k])));
        }
    }

    #[test]
    fn bad_utf8_names_its_byte_after_the_mark() {
        let got = lines_of(
            &b"\xEF\xBB\xBFab\xffc\nx\xe2\x82\n\xfe\nok"[..],
            100,
            OverLong::Skip,
        );
        let e = |s: &str| Err::<String, String>(s.into());
        assert_eq!(got[0].1, e("NotUtf8 { offset: 2, byte: 255, bom: 3 }"));
        // A truncated sequence: the offset of its first byte.
        assert_eq!(got[1].1, e("NotUtf8 { offset: 1, byte: 226, bom: 0 }"));
        assert_eq!(got[2].1, e("NotUtf8 { offset: 0, byte: 254, bom: 0 }"));
        assert_eq!(got[3], (4, Ok("ok".into())));
    }

    #[test]
    fn over_long_lines_are_skipped_or_stop_the_reading() {
        let mut long = vec![b'x'; 30];
        long.extend(b"\nok\n");
        let skipped = lines_of(&long[..], 20, OverLong::Skip);
        assert_eq!(skipped.len(), 2);
        assert_eq!(skipped[0], (1, Err("TooLong".into())));
        assert_eq!(skipped[1], (2, Ok("ok".into())));
        let stopped = lines_of(&long[..], 20, OverLong::Stop);
        assert_eq!(stopped, vec![(1, Err("TooLong".into()))]);
        // Endless input without a line end (as /dev/zero): one error, in bounded memory.
        let endless = lines_of(std::io::repeat(b'0'), 20, OverLong::Stop);
        assert_eq!(endless, vec![(1, Err("TooLong".into()))]);
        // Exactly at the limit is a line, with or without its `\n`; a `\r` before it counts.
        for edge in [vec![b'y'; 20], [vec![b'y'; 20], b"\n".to_vec()].concat()] {
            let got = lines_of(&edge[..], 20, OverLong::Stop);
            assert_eq!(got, vec![(1, Ok("y".repeat(20)))]);
        }
        let crlf = [vec![b'y'; 20], b"\r\n".to_vec()].concat();
        assert_eq!(
            lines_of(&crlf[..], 20, OverLong::Stop),
            vec![(1, Err("TooLong".into()))]
        );
    }

    /// A reader that fails every time, as a directory on stdin does: one error, then stop.
    #[test]
    fn a_read_error_stops_reading() {
        struct Broken;
        impl Read for Broken {
            fn read(&mut self, _: &mut [u8]) -> std::io::Result<usize> {
                Err(std::io::Error::other("broken"))
            }
        }
        for over_long in [OverLong::Skip, OverLong::Stop] {
            let got = lines_of(Broken, 20, over_long);
            assert_eq!(got.len(), 1);
            assert_eq!(got[0].0, 1);
            assert!(got[0].1.as_ref().unwrap_err().contains("broken"));
        }
    }

    #[test]
    fn the_caller_stops_the_reading() {
        let mut calls = 0;
        each_line(&mut &b"a\nb\nc\n"[..], 10, OverLong::Skip, |n, _| {
            calls += 1;
            n < 2
        });
        assert_eq!(calls, 2);
    }
}
