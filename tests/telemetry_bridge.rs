//! `sionne bridge`: a WebSocket client on 127.0.0.1 (written here from RFC 6455 and the
//! Foxglove WebSocket protocol, as a viewer speaks them) connects, reads the advertised
//! channels, subscribes to the pressure channel and receives a live run's samples — the
//! recording's JSON, stamped with the simulated time.

use crate::telemetry_common::{prefix, published_run, sionne, wait_guarded};
use serde_json::Value;
use sionne_host::bridge::{accept_key, frame_header, parse_frame, SUBPROTOCOL};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};

const GUARD: Duration = Duration::from_secs(100);

/// A viewer's side of the connection.
struct Viewer {
    stream: TcpStream,
    inbox: Vec<u8>,
}

impl Viewer {
    fn connect(addr: &str) -> Viewer {
        let mut stream = TcpStream::connect(addr).expect("connect to the bridge");
        stream
            .set_read_timeout(Some(Duration::from_millis(200)))
            .expect("timeout");
        let key = "c2lvbm5lLWJyaWRnZS10ZXN0"; // any 16 bytes, base64
        let request = format!(
            "GET / HTTP/1.1\r\nHost: {addr}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\nSec-WebSocket-Protocol: {SUBPROTOCOL}\r\n\r\n"
        );
        stream
            .write_all(request.as_bytes())
            .expect("upgrade request");
        let mut v = Viewer {
            stream,
            inbox: Vec::new(),
        };
        let start = Instant::now();
        let end = loop {
            if let Some(p) = v.inbox.windows(4).position(|w| w == b"\r\n\r\n") {
                break p + 4;
            }
            assert!(start.elapsed() < GUARD, "no handshake response");
            v.fill();
        };
        let response = String::from_utf8_lossy(&v.inbox[..end]).into_owned();
        v.inbox.drain(..end);
        assert!(response.starts_with("HTTP/1.1 101"), "{response}");
        assert!(
            response.contains(&format!("Sec-WebSocket-Accept: {}", accept_key(key))),
            "{response}"
        );
        assert!(
            response.contains(&format!("Sec-WebSocket-Protocol: {SUBPROTOCOL}")),
            "{response}"
        );
        v
    }

    fn fill(&mut self) {
        let mut buf = [0u8; 16384];
        match self.stream.read(&mut buf) {
            Ok(0) => panic!("the bridge closed the connection"),
            Ok(n) => self.inbox.extend_from_slice(&buf[..n]),
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) => {}
            Err(e) => panic!("receive: {e}"),
        }
    }

    /// The next frame: (opcode, payload).
    fn frame(&mut self) -> (u8, Vec<u8>) {
        let start = Instant::now();
        loop {
            if let Some((op, payload, used)) = parse_frame(&self.inbox) {
                self.inbox.drain(..used);
                return (op, payload);
            }
            assert!(start.elapsed() < GUARD, "no frame from the bridge");
            self.fill();
        }
    }

    /// Send a masked text frame (clients mask, RFC 6455 §5.3).
    fn send_text(&mut self, text: &str) {
        let mask = [0x5a, 0x13, 0xc7, 0x08];
        let mut f = frame_header(1, text.len());
        f[1] |= 0x80;
        f.extend_from_slice(&mask);
        f.extend(text.bytes().enumerate().map(|(i, b)| b ^ mask[i % 4]));
        self.stream.write_all(&f).expect("send");
    }
}

#[test]
fn a_websocket_client_subscribes_to_pressure_and_receives_a_live_run() {
    let p = prefix("bridge");
    let mut bridge = sionne(&["bridge", "--service-prefix", &p, "--listen", "127.0.0.1:0"])
        .spawn()
        .expect("spawn bridge");
    let err = bridge.stderr.take().expect("bridge stderr");
    let mut lines = BufReader::new(err).lines();
    let first = lines.next().expect("a line").expect("stderr");
    let addr = first
        .split("ws://")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .unwrap_or_else(|| panic!("no address in {first:?}"))
        .to_owned();
    assert!(addr.starts_with("127.0.0.1:"), "{addr}");
    std::thread::spawn(move || lines.for_each(drop));

    let mut viewer = Viewer::connect(&addr);
    let (op, info) = viewer.frame();
    let info: Value = serde_json::from_slice(&info).expect("serverInfo JSON");
    assert_eq!((op, info["op"].as_str()), (1, Some("serverInfo")), "{info}");
    let (op, adv) = viewer.frame();
    let adv: Value = serde_json::from_slice(&adv).expect("advertise JSON");
    assert_eq!((op, adv["op"].as_str()), (1, Some("advertise")), "{adv}");
    let channels = adv["channels"].as_array().expect("channels");
    let pressure = channels
        .iter()
        .find(|c| c["topic"] == "/pylon/pressure")
        .expect("the pressure channel");
    assert_eq!(pressure["encoding"], "json");
    assert_eq!(pressure["schemaEncoding"], "jsonschema");
    assert_eq!(pressure["schemaName"], "sionne.PressureSample");
    let schema: Value =
        serde_json::from_str(pressure["schema"].as_str().expect("schema text")).expect("schema");
    assert_eq!(schema["title"], "sionne.PressureSample");
    assert!(channels
        .iter()
        .any(|c| c["topic"] == "/particles" && c["schemaName"] == "foxglove.PointCloud"));
    assert!(channels.iter().any(|c| c["topic"] == "/pylon/face_load"
        && c["schemaName"] == "sionne.FaceLoadSample"
        && c["schema"]
            .as_str()
            .is_some_and(|t| t.contains("\"bands\""))));
    let channel = pressure["id"].as_u64().expect("id");
    viewer.send_text(&format!(
        "{{\"op\":\"subscribe\",\"subscriptions\":[{{\"id\":7,\"channelId\":{channel}}}]}}"
    ));
    // Let the bridge take the subscription before the run starts.
    std::thread::sleep(Duration::from_millis(300));

    let mut run = published_run("bed-small", 200, 20, &p);
    let mut steps = Vec::new();
    while steps.last() != Some(&200) {
        let (op, data) = viewer.frame();
        if op != 2 {
            continue;
        }
        assert_eq!(data[0], 1, "messageData");
        let sub = u32::from_le_bytes(data[1..5].try_into().expect("4 bytes"));
        let stamp = u64::from_le_bytes(data[5..13].try_into().expect("8 bytes"));
        assert_eq!(sub, 7, "only the subscribed channel");
        let msg: Value = serde_json::from_slice(&data[13..]).expect("message JSON");
        let time_s = msg["time_s"].as_f64().expect("time_s");
        assert_eq!(stamp, sionne_host::telemetry::schema::stamp_ns(time_s));
        assert_eq!(msg["count"], msg["cells"].as_array().expect("cells").len());
        assert!(msg["cells"][0]["pressure_pa"].is_number(), "{msg}");
        steps.push(msg["step"].as_u64().expect("step"));
    }
    assert!(wait_guarded(&mut run, GUARD).success());
    let want: Vec<u64> = (0..=10).map(|k| 20 * k).collect();
    assert_eq!(steps, want, "every pressure sample of the run, in order");
    crate::telemetry_common::interrupt(&bridge);
    let status = wait_guarded(&mut bridge, GUARD);
    assert!(status.success(), "the bridge exits cleanly on Ctrl-C");
}
