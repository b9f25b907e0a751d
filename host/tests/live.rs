#![cfg(unix)]
//! `--foxglove`: a real WebSocket client speaking the Foxglove protocol
//! subscribes and receives the scene and signal messages; a client that
//! stops reading is decimated or dropped while the loop keeps handing over
//! its rows without waiting.

use std::collections::HashMap;
use std::net::TcpStream;
use std::time::{Duration, Instant};

use host::live::LiveServer;
use host::mcap::rows::Row;
use host::pacing::ThreadPolicy;
use serde_json::{json, Value};
use slave_core::log::LogRow;
use tungstenite::client::IntoClientRequest;
use tungstenite::{Message, WebSocket};

type Client = WebSocket<TcpStream>;

fn connect(addr: std::net::SocketAddr) -> Client {
    let s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_millis(100)))
        .unwrap();
    let mut req = format!("ws://{addr}").into_client_request().unwrap();
    req.headers_mut().insert(
        "Sec-WebSocket-Protocol",
        "foxglove.websocket.v1".parse().unwrap(),
    );
    let (ws, resp) = tungstenite::client(req, s).unwrap();
    assert_eq!(
        resp.headers().get("Sec-WebSocket-Protocol").unwrap(),
        "foxglove.websocket.v1"
    );
    ws
}

/// A small kernel receive buffer for `c`, so a viewer that stops reading
/// backs up to the server within the test's run.
fn shrink_receive_buffer(c: &Client) {
    use std::os::fd::AsRawFd;
    let v: libc::c_int = 4096;
    // SAFETY: a valid socket and an int option of its size.
    let r = unsafe {
        libc::setsockopt(
            c.get_ref().as_raw_fd(),
            libc::SOL_SOCKET,
            libc::SO_RCVBUF,
            (&v as *const libc::c_int).cast(),
            std::mem::size_of::<libc::c_int>() as libc::socklen_t,
        )
    };
    assert_eq!(r, 0);
}

fn row(k: u32) -> LogRow {
    let t = f64::from(k) * 1e-3;
    LogRow {
        t,
        x_s: Some(0.02 * t.sin()),
        x_m: Some(0.021 * t.sin()),
        x_task: Some(0.021 * t.sin()),
        f_sensor: Some(1.5),
        f_task: Some(-2.0),
        x_obj: Some(0.02),
        jump_epoch: (k / 100) as u8,
        ..LogRow::default()
    }
}

/// The loop: `n` rows at 1 kHz; returns the longest hand-over.
fn tick(server: &mut LiveServer, from: u32, n: u32) -> Duration {
    let start = Instant::now();
    let mut longest = Duration::ZERO;
    for k in from..from + n {
        let t0 = Instant::now();
        server.push(Row::Host(row(k)));
        longest = longest.max(t0.elapsed());
        let due = start + Duration::from_millis(u64::from(k - from + 1));
        std::thread::sleep(due.saturating_duration_since(Instant::now()));
    }
    longest
}

/// Read text messages until `pred` matches one.
fn text_until(c: &mut Client, pred: impl Fn(&Value) -> bool) -> Value {
    let end = Instant::now() + Duration::from_secs(10);
    while Instant::now() < end {
        if let Ok(Message::Text(t)) = c.read() {
            let v: Value = serde_json::from_str(t.as_str()).unwrap();
            if pred(&v) {
                return v;
            }
        }
    }
    panic!("no such message");
}

#[test]
fn a_viewer_subscribes_and_gets_scene_and_signals_and_a_stalled_one_is_shed() {
    let mut server = LiveServer::start(Some("127.0.0.1:0"), ThreadPolicy::Inherited)
        .unwrap()
        .unwrap();
    let addr = server.local_addr();
    let mut viewer = connect(addr);
    let info = text_until(&mut viewer, |v| v["op"] == "serverInfo");
    assert_eq!(info["name"], "mmt-host");
    let first = text_until(&mut viewer, |v| v["op"] == "advertise");
    assert_eq!(first["channels"][0]["topic"], "/scene");
    assert_eq!(first["channels"][0]["schemaName"], "foxglove.SceneUpdate");

    // The host's channels are advertised with its first row.
    server.push(Row::Host(row(0)));
    let adv = text_until(&mut viewer, |v| v["op"] == "advertise");
    let ids: HashMap<String, u64> = adv["channels"]
        .as_array()
        .unwrap()
        .iter()
        .chain(first["channels"].as_array().unwrap())
        .map(|c| {
            (
                c["topic"].as_str().unwrap().to_string(),
                c["id"].as_u64().unwrap(),
            )
        })
        .collect();
    for t in ["/slave", "/master", "/task", "/model", "/link", "/jumps"] {
        assert!(ids.contains_key(t), "{t} not advertised: {adv}");
    }
    let subs = json!({"op": "subscribe", "subscriptions": [
        {"id": 7, "channelId": ids["/scene"]}, {"id": 8, "channelId": ids["/slave"]}]});
    viewer.send(Message::text(subs.to_string())).unwrap();

    // A second viewer subscribes to everything, then never reads again.
    let mut stalled = connect(addr);
    shrink_receive_buffer(&stalled);
    text_until(&mut stalled, |v| {
        v["op"] == "advertise" && v["channels"].as_array().unwrap().len() > 1
    });
    let all: Vec<Value> = ids
        .values()
        .enumerate()
        .map(|(i, id)| json!({"id": i, "channelId": id}))
        .collect();
    stalled
        .send(Message::text(
            json!({"op": "subscribe", "subscriptions": all}).to_string(),
        ))
        .unwrap();

    std::thread::sleep(Duration::from_millis(100));
    let longest = tick(&mut server, 1, 1000);
    let (mut scenes, mut signals) = (0, 0);
    let end = Instant::now() + Duration::from_secs(5);
    while Instant::now() < end && (scenes < 40 || signals < 900) {
        let Ok(Message::Binary(b)) = viewer.read() else {
            continue;
        };
        assert_eq!(b[0], 1, "message data");
        let sub = u32::from_le_bytes(b[1..5].try_into().unwrap());
        let payload: Value = serde_json::from_slice(&b[13..]).unwrap();
        match sub {
            7 => {
                assert_eq!(
                    payload["entities"][0]["spheres"].as_array().unwrap().len(),
                    3
                );
                scenes += 1;
            }
            8 => {
                assert!(payload["x_s"].is_number());
                signals += 1;
            }
            other => panic!("subscription {other} was never made"),
        }
    }
    // 1000 rows: the scene at 50 Hz, the slave at the full rate.
    assert!(scenes >= 40, "{scenes} scenes");
    assert!(signals >= 900, "{signals} slave messages");

    // Keep the loop going while the stalled viewer's buffers fill.
    let longest = longest.max(tick(&mut server, 1001, 4000));
    assert!(
        longest < Duration::from_millis(100),
        "a hand-over took {longest:?}"
    );
    let stats = server.finish("test");
    assert_eq!(stats.hub.viewers, 2);
    assert!(stats.hub.dropped_for_viewers > 0, "{stats:?}");
    drop(stalled);
}
