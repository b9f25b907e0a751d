//! One connected viewer, on its own thread: it sends what the hub queued
//! for it (only the channels it subscribed to) and reads its requests. A
//! viewer that stops reading blocks only this thread: its queue fills and
//! the hub drops its messages (decimation), and a send blocked longer than
//! [`WRITE_TIMEOUT`] drops the viewer.

use std::collections::HashMap;
use std::io::ErrorKind;
use std::net::TcpStream;
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::sync::Arc;
use std::time::Duration;

use tungstenite::{Error, Message, WebSocket};

use super::protocol::{client_op, message_data, ClientOp};

/// A send that blocks this long drops the viewer.
pub const WRITE_TIMEOUT: Duration = Duration::from_secs(1);

/// How long a read waits for a request between sends.
const READ_POLL: Duration = Duration::from_millis(1);

/// What the hub queues for a viewer.
#[derive(Debug, Clone)]
pub enum Out {
    Text(Arc<String>),
    Data {
        channel: u32,
        log_time_ns: u64,
        payload: Arc<Vec<u8>>,
    },
}

/// Set the socket's timeouts for serving (after the handshake).
pub fn serving_timeouts(s: &TcpStream) -> std::io::Result<()> {
    s.set_read_timeout(Some(READ_POLL))?;
    s.set_write_timeout(Some(WRITE_TIMEOUT))
}

/// Whether `e` is a read that found nothing within its timeout.
fn is_timeout(e: &Error) -> bool {
    matches!(e, Error::Io(io) if matches!(io.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut))
}

/// Apply a viewer's request to its subscriptions (channel to the
/// viewer's subscription id).
fn apply(op: ClientOp, subs: &mut HashMap<u32, u32>) {
    match op {
        ClientOp::Subscribe { subscriptions } => {
            for s in subscriptions {
                subs.insert(s.channel_id, s.id);
            }
        }
        ClientOp::Unsubscribe { subscription_ids } => {
            subs.retain(|_, id| !subscription_ids.contains(id));
        }
    }
}

/// Write `m` if the viewer wants it (buffered; flushed by the caller).
fn write(ws: &mut WebSocket<TcpStream>, m: Out, subs: &HashMap<u32, u32>) -> Result<(), Error> {
    match m {
        Out::Text(t) => ws.write(Message::text(t.as_str())),
        Out::Data {
            channel,
            log_time_ns,
            payload,
        } => match subs.get(&channel) {
            Some(sub) => ws.write(Message::binary(message_data(*sub, log_time_ns, &payload))),
            None => Ok(()),
        },
    }
}

/// Serve one viewer until it leaves, stalls or the hub stops.
pub fn serve(mut ws: WebSocket<TcpStream>, rx: Receiver<Out>) {
    let mut subs: HashMap<u32, u32> = HashMap::new();
    loop {
        let first = match rx.recv_timeout(Duration::from_millis(5)) {
            Ok(m) => Some(m),
            Err(RecvTimeoutError::Timeout) => None,
            Err(RecvTimeoutError::Disconnected) => break,
        };
        let sent = first
            .into_iter()
            .chain(rx.try_iter().take(256))
            .try_for_each(|m| write(&mut ws, m, &subs))
            .and_then(|()| ws.flush());
        if sent.is_err() {
            break;
        }
        match ws.read() {
            Ok(Message::Text(t)) => {
                if let Some(op) = client_op(t.as_str()) {
                    apply(op, &mut subs);
                }
            }
            Ok(Message::Close(_)) => break,
            Ok(_) => {}
            Err(e) if is_timeout(&e) => {}
            Err(_) => break,
        }
    }
    let _ = ws.get_mut().shutdown(std::net::Shutdown::Both);
}
