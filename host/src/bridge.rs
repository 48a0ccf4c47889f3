//! `sionne bridge`: the live streams of a run (or a replay) served over the Foxglove
//! WebSocket protocol (`foxglove.websocket.v1`), so that Foxglove or Lichtblick, which
//! cannot read shared memory, plot the cells and draw the particles live.
//!
//! The bridge is one more iceoryx2 subscriber ([`Subscribers`]), in its own process: the
//! run's hot path is untouched, and a slow viewer slows only the bridge (a client whose
//! socket does not take a message within [`WRITE_TIMEOUT`] is dropped). It advertises five
//! channels — `/pylon/pressure`, `/pylon/velocity`, `/pylon/face_load`, `/run/status`,
//! `/particles` — with the
//! recording's JSON Schemas and sends each sample as the recording's JSON message
//! ([`crate::telemetry::schema`]), stamped with its simulated time on the recording's epoch,
//! so a live view and an opened recording look the same.
//!
//! The protocol subset served: the WebSocket handshake (RFC 6455, no TLS, no extensions),
//! `serverInfo` and `advertise` on connection, `subscribe` and `unsubscribe` from the client,
//! binary `messageData` frames (opcode 1: subscription id u32, timestamp u64 ns, payload),
//! ping/pong and close. Written by hand rather than with the `foxglove` crate (0.30): that
//! pulls tokio, tungstenite and rustls into the build and needs Rust 1.88, for the dozen
//! messages the bridge needs; the schemas are the same official ones either way.

use crate::live_error::LiveError;
use crate::telemetry::publish::{Received, Subscribers};
use crate::telemetry::schema;
use base64::Engine as _;
use serde_json::{json, Value};
use std::io::{ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::time::Duration;

/// Options of `sionne bridge`.
#[derive(Clone, Debug, PartialEq)]
pub struct BridgeOptions {
    /// Service prefix of the streams.
    pub service_prefix: String,
    /// Address to listen on (port 0: any free port, said on stderr).
    pub listen: SocketAddr,
}

/// A client that does not take a message within this long is dropped.
pub const WRITE_TIMEOUT: Duration = Duration::from_secs(2);

/// The WebSocket subprotocol of Foxglove's live connection.
pub const SUBPROTOCOL: &str = "foxglove.websocket.v1";

/// The channels served: id, topic, schema name, schema.
fn channels() -> [(u32, &'static str, &'static str, Value); 5] {
    [
        (
            1,
            schema::PRESSURE_TOPIC,
            schema::PRESSURE_SCHEMA,
            schema::pressure_schema(),
        ),
        (
            2,
            schema::VELOCITY_TOPIC,
            schema::VELOCITY_SCHEMA,
            schema::velocity_schema(),
        ),
        (
            3,
            schema::STATUS_TOPIC,
            schema::STATUS_SCHEMA,
            schema::status_schema(),
        ),
        (
            4,
            schema::PARTICLES_TOPIC,
            schema::POINT_CLOUD_SCHEMA,
            schema::point_cloud_schema(),
        ),
        (
            5,
            schema::FACE_LOAD_TOPIC,
            schema::FACE_LOAD_SCHEMA,
            schema::face_load_schema(),
        ),
    ]
}

/// One connected viewer.
struct Client {
    stream: TcpStream,
    peer: SocketAddr,
    /// Bytes received and not yet parsed.
    inbox: Vec<u8>,
    /// Subscriptions: (subscription id, channel id).
    subscriptions: Vec<(u32, u32)>,
}

/// Serve until Ctrl-C.
pub fn bridge(opts: &BridgeOptions) -> Result<(), LiveError> {
    crate::interrupt::install()?;
    let listen = |addr: SocketAddr| move |source| LiveError::Listen { addr, source };
    let listener = TcpListener::bind(opts.listen).map_err(listen(opts.listen))?;
    let addr = listener.local_addr().map_err(listen(opts.listen))?;
    listener.set_nonblocking(true).map_err(listen(addr))?;
    let subs = Subscribers::open(&opts.service_prefix, true).map_err(LiveError::telemetry)?;
    eprintln!(
        "sionne bridge: {}/… on ws://{addr} (Foxglove WebSocket; Ctrl-C to quit)",
        opts.service_prefix
    );
    let mut clients: Vec<Client> = Vec::new();
    let (mut buf, mut scratch) = (Vec::new(), Vec::new());
    while !crate::interrupt::requested() {
        loop {
            match listener.accept() {
                Ok((stream, peer)) => match handshake(stream, peer) {
                    Ok(c) => clients.push(c),
                    Err(e) => eprintln!("sionne bridge: {peer}: {e}"),
                },
                Err(e) if e.kind() == ErrorKind::WouldBlock => break,
                Err(e) => return Err(listen(addr)(e)),
            }
        }
        clients.retain_mut(|c| match c.poll() {
            Ok(()) => true,
            Err(e) => {
                eprintln!("sionne bridge: {}: {e}", c.peer);
                false
            }
        });
        let batch = subs.drain().map_err(LiveError::telemetry)?;
        for r in &batch {
            let (channel, time_s) = encode(r, &mut buf, &mut scratch);
            let stamp = schema::stamp_ns(time_s);
            clients.retain_mut(|c| match c.send_message(channel, stamp, &buf) {
                Ok(()) => true,
                Err(e) => {
                    eprintln!("sionne bridge: {}: {e}", c.peer);
                    false
                }
            });
        }
        if batch.is_empty() {
            subs.sleep(Duration::from_millis(5));
        }
    }
    Ok(())
}

/// A sample as the recording's JSON, into `buf`: its channel id and simulated time.
fn encode(r: &Received, buf: &mut Vec<u8>, scratch: &mut Vec<u8>) -> (u32, f64) {
    buf.clear();
    match r {
        Received::Pressure(s) => {
            schema::write_pressure(buf, s);
            (1, s.time_s)
        }
        Received::Velocity(s) => {
            schema::write_velocity(buf, s);
            (2, s.time_s)
        }
        Received::Status(s) => {
            schema::write_status(buf, s);
            (3, s.time_s)
        }
        Received::Particles(t, step, p) => {
            schema::write_point_cloud(buf, scratch, *t, *step, p);
            (4, *t)
        }
        Received::FaceLoad(s) => {
            schema::write_face_load(buf, s);
            (5, s.time_s)
        }
    }
}

/// The `Sec-WebSocket-Accept` of a `Sec-WebSocket-Key` (RFC 6455 §4.2.2).
pub fn accept_key(key: &str) -> String {
    let mut h = sha1_smol::Sha1::new();
    h.update(key.trim().as_bytes());
    h.update(b"258EAFA5-E914-47DA-95CA-C5AB0DC85B11");
    base64::engine::general_purpose::STANDARD.encode(h.digest().bytes())
}

/// Why a client is dropped (printed as `sionne bridge: PEER: LINE`; the bridge goes on).
#[derive(Debug)]
enum ClientError {
    /// The upgrade could not be read or answered.
    Handshake(std::io::Error),
    /// The connection ended (or passed 16 KiB) before a whole HTTP request.
    IncompleteRequest,
    /// An HTTP request without `Sec-WebSocket-Key`.
    NotWebSocket,
    /// Sending a frame failed.
    Send(std::io::Error),
    /// Reading from the client failed.
    Receive(std::io::Error),
    /// The client closed the connection.
    Closed,
    /// More than 1 MiB without a whole frame.
    FrameTooLong,
}

impl std::fmt::Display for ClientError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ClientError::Handshake(e) => write!(f, "handshake: {e}"),
            ClientError::IncompleteRequest => {
                f.write_str("handshake: no complete HTTP upgrade request")
            }
            ClientError::NotWebSocket => {
                f.write_str("not a WebSocket upgrade request (no Sec-WebSocket-Key)")
            }
            ClientError::Send(e) => write!(f, "send: {e}"),
            ClientError::Receive(e) => write!(f, "receive: {e}"),
            ClientError::Closed => f.write_str("closed the connection"),
            ClientError::FrameTooLong => f.write_str("sent more than 1 MiB without a whole frame"),
        }
    }
}

/// Read the client's upgrade request, answer it, and greet it (`serverInfo`, `advertise`).
fn handshake(mut stream: TcpStream, peer: SocketAddr) -> Result<Client, ClientError> {
    let io = ClientError::Handshake;
    stream.set_nonblocking(false).map_err(io)?;
    stream
        .set_read_timeout(Some(Duration::from_secs(2)))
        .map_err(io)?;
    stream.set_write_timeout(Some(WRITE_TIMEOUT)).map_err(io)?;
    let mut request = Vec::new();
    let mut byte = [0u8; 1024];
    while !request.windows(4).any(|w| w == b"\r\n\r\n") {
        let n = stream.read(&mut byte).map_err(io)?;
        if n == 0 || request.len() > 16 * 1024 {
            return Err(ClientError::IncompleteRequest);
        }
        request.extend_from_slice(&byte[..n]);
    }
    let text = String::from_utf8_lossy(&request);
    let header = |name: &str| {
        text.lines().find_map(|l| {
            let (k, v) = l.split_once(':')?;
            k.trim()
                .eq_ignore_ascii_case(name)
                .then(|| v.trim().to_owned())
        })
    };
    let Some(key) = header("Sec-WebSocket-Key") else {
        let _ = stream.write_all(
            b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\nConnection: close\r\n\r\n",
        );
        return Err(ClientError::NotWebSocket);
    };
    let protocols = header("Sec-WebSocket-Protocol").unwrap_or_default();
    let protocol_line = if protocols.split(',').any(|p| p.trim() == SUBPROTOCOL) {
        format!("Sec-WebSocket-Protocol: {SUBPROTOCOL}\r\n")
    } else {
        String::new()
    };
    let response = format!(
        "HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Accept: {}\r\n{protocol_line}\r\n",
        accept_key(&key)
    );
    stream.write_all(response.as_bytes()).map_err(io)?;
    stream
        .set_read_timeout(Some(Duration::from_millis(1)))
        .map_err(io)?;
    let mut c = Client {
        stream,
        peer,
        inbox: Vec::new(),
        subscriptions: Vec::new(),
    };
    let info = json!({
        "op": "serverInfo",
        "name": "sionne bridge",
        "capabilities": [],
        "supportedEncodings": [],
        "metadata": { "program": "sionne", "version": env!("CARGO_PKG_VERSION") },
        "sessionId": format!("{}", std::process::id()),
    });
    let advertise = json!({
        "op": "advertise",
        "channels": channels().map(|(id, topic, name, s)| json!({
            "id": id,
            "topic": topic,
            "encoding": "json",
            "schemaName": name,
            "schema": s.to_string(),
            "schemaEncoding": "jsonschema",
        })),
    });
    c.send_frame(1, info.to_string().as_bytes())?;
    c.send_frame(1, advertise.to_string().as_bytes())?;
    Ok(c)
}

/// A WebSocket frame parsed from the front of `b`: (opcode, payload, bytes used); None
/// when `b` does not hold a whole frame yet.
pub fn parse_frame(b: &[u8]) -> Option<(u8, Vec<u8>, usize)> {
    if b.len() < 2 {
        return None;
    }
    let opcode = b[0] & 0x0f;
    let masked = b[1] & 0x80 != 0;
    let (len, mut at) = match b[1] & 0x7f {
        126 => (u64::from(u16::from_be_bytes([*b.get(2)?, *b.get(3)?])), 4),
        127 => (u64::from_be_bytes(b.get(2..10)?.try_into().ok()?), 10),
        n => (u64::from(n), 2),
    };
    let mask = if masked {
        let m: [u8; 4] = b.get(at..at + 4)?.try_into().ok()?;
        at += 4;
        Some(m)
    } else {
        None
    };
    let end = at.checked_add(usize::try_from(len).ok()?)?;
    let mut payload = b.get(at..end)?.to_vec();
    if let Some(m) = mask {
        for (i, x) in payload.iter_mut().enumerate() {
            *x ^= m[i % 4];
        }
    }
    Some((opcode, payload, end))
}

/// The header of an unmasked frame (FIN set) of `len` payload bytes.
pub fn frame_header(opcode: u8, len: usize) -> Vec<u8> {
    let mut h = vec![0x80 | opcode];
    if len < 126 {
        h.push(len as u8);
    } else if let Ok(n) = u16::try_from(len) {
        h.push(126);
        h.extend_from_slice(&n.to_be_bytes());
    } else {
        h.push(127);
        h.extend_from_slice(&(len as u64).to_be_bytes());
    }
    h
}

impl Client {
    fn send_frame(&mut self, opcode: u8, payload: &[u8]) -> Result<(), ClientError> {
        let head = frame_header(opcode, payload.len());
        self.stream
            .write_all(&head)
            .and_then(|()| self.stream.write_all(payload))
            .map_err(ClientError::Send)
    }

    /// Send a sample to each subscription of `channel`.
    fn send_message(
        &mut self,
        channel: u32,
        stamp_ns: u64,
        data: &[u8],
    ) -> Result<(), ClientError> {
        let subs: Vec<u32> = self
            .subscriptions
            .iter()
            .filter(|s| s.1 == channel)
            .map(|s| s.0)
            .collect();
        for sub in subs {
            let mut head = Vec::with_capacity(13);
            head.push(1u8);
            head.extend_from_slice(&sub.to_le_bytes());
            head.extend_from_slice(&stamp_ns.to_le_bytes());
            let frame = frame_header(2, head.len() + data.len());
            self.stream
                .write_all(&frame)
                .and_then(|()| self.stream.write_all(&head))
                .and_then(|()| self.stream.write_all(data))
                .map_err(ClientError::Send)?;
        }
        Ok(())
    }

    /// Take what the client sent: subscriptions, pings, a close.
    fn poll(&mut self) -> Result<(), ClientError> {
        let mut chunk = [0u8; 4096];
        loop {
            match self.stream.read(&mut chunk) {
                Ok(0) => return Err(ClientError::Closed),
                Ok(n) => self.inbox.extend_from_slice(&chunk[..n]),
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => break,
                Err(e) => return Err(ClientError::Receive(e)),
            }
            if self.inbox.len() > 1 << 20 {
                return Err(ClientError::FrameTooLong);
            }
        }
        while let Some((opcode, payload, used)) = parse_frame(&self.inbox) {
            self.inbox.drain(..used);
            match opcode {
                1 => self.command(&payload),
                8 => {
                    let _ = self.send_frame(8, &[]);
                    return Err(ClientError::Closed);
                }
                9 => self.send_frame(10, &payload)?,
                _ => {}
            }
        }
        Ok(())
    }

    /// A JSON command: `subscribe` and `unsubscribe` (others are ignored).
    fn command(&mut self, payload: &[u8]) {
        let Ok(v) = serde_json::from_slice::<Value>(payload) else {
            return;
        };
        let ids = |key: &str| -> Vec<Value> {
            v.get(key)
                .and_then(Value::as_array)
                .cloned()
                .unwrap_or_default()
        };
        match v.get("op").and_then(Value::as_str) {
            Some("subscribe") => {
                for s in ids("subscriptions") {
                    let id = s.get("id").and_then(Value::as_u64);
                    let ch = s.get("channelId").and_then(Value::as_u64);
                    if let (Some(id), Some(ch)) = (id, ch) {
                        let (id, ch) = (id as u32, ch as u32);
                        if (1..=4).contains(&ch) && self.subscriptions.iter().all(|s| s.0 != id) {
                            self.subscriptions.push((id, ch));
                        }
                    }
                }
            }
            Some("unsubscribe") => {
                let gone: Vec<u64> = ids("subscriptionIds")
                    .iter()
                    .filter_map(Value::as_u64)
                    .collect();
                self.subscriptions
                    .retain(|s| !gone.contains(&u64::from(s.0)));
            }
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accept_key_is_the_rfc_example() {
        // RFC 6455 §1.3.
        assert_eq!(
            accept_key("dGhlIHNhbXBsZSBub25jZQ=="),
            "s3pPLMBiTxaQ9kYGzzhZRbK+xOo="
        );
    }

    #[test]
    fn frames_round_trip() {
        for len in [0, 5, 125, 126, 65_535, 65_536, 200_000] {
            let payload: Vec<u8> = (0..len).map(|i| (i % 251) as u8).collect();
            let mut f = frame_header(2, len);
            f.extend_from_slice(&payload);
            let (op, got, used) = parse_frame(&f).expect("a whole frame");
            assert_eq!((op, used), (2, f.len()));
            assert_eq!(got, payload);
            assert!(parse_frame(&f[..f.len() - 1]).is_none() || len == 0);
        }
        // A masked client frame.
        let mask = [1u8, 2, 3, 4];
        let text = b"{\"op\":\"subscribe\"}";
        let mut f = vec![0x81, 0x80 | text.len() as u8];
        f.extend_from_slice(&mask);
        f.extend(text.iter().enumerate().map(|(i, b)| b ^ mask[i % 4]));
        let (op, got, _) = parse_frame(&f).expect("whole");
        assert_eq!((op, got.as_slice()), (1, &text[..]));
    }
}
