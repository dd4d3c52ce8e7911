//! Response bodies written by blocking code and streamed out as they are
//! written: a large trajectory goes to the socket in pieces of
//! [`PIECE_BYTES`] instead of as one buffer of its whole text.

use std::io::{self, Write};

use axum::body::{Body, Bytes};
use tokio::sync::mpsc;
use tokio_stream::wrappers::ReceiverStream;

/// Bytes gathered before a piece is handed to the connection.
const PIECE_BYTES: usize = 64 * 1024;
/// Pieces queued ahead of a slow client: with [`PIECE_BYTES`], at most
/// 256 kB of text is held per response besides the piece being written.
const PIECES_QUEUED: usize = 4;

/// A body that `write` produces on a blocking thread. The writer blocks
/// while the client is [`PIECES_QUEUED`] pieces behind, and fails with
/// `BrokenPipe` once the client is gone, so `write` stops early and drops
/// what it holds. An error from `write` ends the body abnormally: the
/// client sees a truncated response, not a complete-looking one.
pub fn streamed<F>(write: F) -> Body
where
    F: FnOnce(&mut dyn Write) -> io::Result<()> + Send + 'static,
{
    let (tx, rx) = mpsc::channel::<io::Result<Bytes>>(PIECES_QUEUED);
    tokio::task::spawn_blocking(move || {
        let mut w = PieceWriter {
            buf: Vec::with_capacity(PIECE_BYTES),
            tx,
        };
        let done = write(&mut w).and_then(|()| w.flush());
        if let Err(e) = done {
            if e.kind() != io::ErrorKind::BrokenPipe {
                eprintln!("cranetwin: a streamed response failed: {e}");
                let _ = w.tx.blocking_send(Err(e));
            }
        }
    });
    Body::from_stream(ReceiverStream::new(rx))
}

struct PieceWriter {
    buf: Vec<u8>,
    tx: mpsc::Sender<io::Result<Bytes>>,
}

impl PieceWriter {
    fn send(&mut self) -> io::Result<()> {
        let piece = std::mem::replace(&mut self.buf, Vec::with_capacity(PIECE_BYTES));
        self.tx
            .blocking_send(Ok(Bytes::from(piece)))
            .map_err(|_| io::Error::new(io::ErrorKind::BrokenPipe, "the client went away"))
    }
}

impl Write for PieceWriter {
    fn write(&mut self, b: &[u8]) -> io::Result<usize> {
        self.buf.extend_from_slice(b);
        if self.buf.len() >= PIECE_BYTES {
            self.send()?;
        }
        Ok(b.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        if self.buf.is_empty() {
            Ok(())
        } else {
            self.send()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tokio_stream::StreamExt;

    #[tokio::test]
    async fn a_body_arrives_whole_in_pieces() {
        let text: Vec<u8> = (0..300_000u32).map(|i| (i % 251) as u8).collect();
        let expect = text.clone();
        let mut body = streamed(move |w| {
            for part in text.chunks(7_001) {
                w.write_all(part)?;
            }
            Ok(())
        })
        .into_data_stream();
        let mut got = Vec::new();
        let mut pieces = 0;
        while let Some(data) = body.next().await {
            let data = data.unwrap();
            assert!(data.len() <= PIECE_BYTES + 7_001);
            got.extend_from_slice(&data);
            pieces += 1;
        }
        assert_eq!(got, expect);
        assert!(pieces >= 4, "{pieces} pieces");
    }

    #[tokio::test]
    async fn a_failed_writer_ends_the_body_with_an_error() {
        let mut body = streamed(|w| {
            w.write_all(&[b'x'; PIECE_BYTES])?;
            Err(io::Error::other("disk gone"))
        })
        .into_data_stream();
        let first = body.next().await.unwrap().unwrap();
        assert_eq!(first.len(), PIECE_BYTES);
        assert!(body.next().await.unwrap().is_err());
    }

    #[tokio::test]
    async fn a_client_that_leaves_stops_the_writer() {
        let (done_tx, done_rx) = std::sync::mpsc::channel();
        let body = streamed(move |w| {
            let mut written = 0usize;
            let r = loop {
                if let Err(e) = w.write_all(&[0u8; 1024]) {
                    break e;
                }
                written += 1024;
            };
            done_tx.send((r.kind(), written)).unwrap();
            Err(r)
        });
        drop(body);
        let (kind, written) = tokio::task::spawn_blocking(move || done_rx.recv().unwrap())
            .await
            .unwrap();
        assert_eq!(kind, io::ErrorKind::BrokenPipe);
        assert!(written <= (PIECES_QUEUED + 1) * PIECE_BYTES, "{written}");
    }
}
