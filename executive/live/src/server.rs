//! The live view's WebSocket server on tokio: it accepts clients, answers
//! the handshake with a Foxglove subprotocol, and gives each client a task
//! that advertises the channels, acts on its subscriptions and sends its
//! queued frames, until the client goes or the server stops.
//!
//! A thin adapter: what goes to whom, and what a client missed, is
//! [`Hub`]'s; the wire shapes are [`protocol`]'s. A client that stops
//! reading blocks only its own task, which sends nothing more until the
//! socket drains, while its queue in the hub fills and refuses.

use std::sync::Arc;
use std::time::Duration;

use futures_util::{SinkExt as _, StreamExt as _};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::watch;
use tokio::task::JoinSet;
use tokio_tungstenite::tungstenite::handshake::server::{ErrorResponse, Request, Response};
use tokio_tungstenite::tungstenite::http::{HeaderValue, StatusCode};
use tokio_tungstenite::tungstenite::protocol::WebSocketConfig;
use tokio_tungstenite::tungstenite::Message;

use super::hub::{Hub, Peer};
use super::protocol::{self, ClientRequest, StatusLevel};

/// How long a stopping server waits for its clients to take what was
/// queued for them and close.
pub const SHUTDOWN: Duration = Duration::from_secs(2);

const PROTOCOL_HEADER: &str = "Sec-WebSocket-Protocol";

/// How long a client has to finish the WebSocket handshake: one that
/// connects and says nothing is let go, not kept to the end of the run.
const HANDSHAKE: Duration = Duration::from_secs(10);

/// The largest message a client may send: its requests are a few hundred
/// bytes, and tungstenite's default (64 MiB) would let one client make the
/// server hold that much.
const MAX_CLIENT_MESSAGE: usize = 1 << 20;

type Socket = tokio_tungstenite::WebSocketStream<TcpStream>;
type Outgoing = futures_util::stream::SplitSink<Socket, Message>;

/// Serves `listener` until `stop` turns true, then gives the clients
/// [`SHUTDOWN`] to finish. What the clients still held is counted as
/// missed in the hub.
pub async fn serve(
    listener: TcpListener,
    hub: Arc<Hub>,
    mut stop: watch::Receiver<bool>,
    session: String,
) {
    let mut clients = JoinSet::new();
    while !*stop.borrow() {
        tokio::select! {
            accepted = listener.accept() => match accepted {
                Ok((stream, _)) => {
                    let (hub, stop, session) = (Arc::clone(&hub), stop.clone(), session.clone());
                    clients.spawn(client(stream, hub, stop, session));
                }
                Err(e) => {
                    eprintln!("octohil: live view: accepting a client: {e}");
                    tokio::time::sleep(Duration::from_millis(100)).await;
                }
            },
            changed = stop.changed() => if changed.is_err() { break },
        }
    }
    drop(listener);
    let all_done = async { while clients.join_next().await.is_some() {} };
    if tokio::time::timeout(SHUTDOWN, all_done).await.is_err() {
        eprintln!(
            "octohil: live view: a client did not take its messages within {} s; its rest is counted as dropped",
            SHUTDOWN.as_secs()
        );
        clients.abort_all();
    }
    hub.leave_all();
}

/// Picks the subprotocol, or refuses a client that offers none of ours.
fn handshake(request: &Request, mut response: Response) -> Result<Response, ErrorResponse> {
    let offered = request
        .headers()
        .get(PROTOCOL_HEADER)
        .and_then(|v| v.to_str().ok())
        .unwrap_or("");
    match protocol::choose_subprotocol(offered) {
        Some(p) => {
            response
                .headers_mut()
                .insert(PROTOCOL_HEADER, HeaderValue::from_static(p));
            Ok(response)
        }
        None => {
            let mut refused = ErrorResponse::new(Some(format!(
                "the live view speaks {}; offer one in {PROTOCOL_HEADER}",
                protocol::SUBPROTOCOLS.join(" or ")
            )));
            *refused.status_mut() = StatusCode::BAD_REQUEST;
            Err(refused)
        }
    }
}

/// One client, from its handshake to its end.
async fn client(stream: TcpStream, hub: Arc<Hub>, stop: watch::Receiver<bool>, session: String) {
    // Frames are small and each matters now, not in 40 ms.
    let _ = stream.set_nodelay(true);
    let config = WebSocketConfig::default()
        .max_message_size(Some(MAX_CLIENT_MESSAGE))
        .max_frame_size(Some(MAX_CLIENT_MESSAGE));
    let accepted = tokio::time::timeout(
        HANDSHAKE,
        tokio_tungstenite::accept_hdr_async_with_config(stream, handshake, Some(config)),
    )
    .await;
    let Ok(Ok(ws)) = accepted else {
        return;
    };
    let peer = hub.join();
    let _ = talk(ws, &hub, &peer, stop, &session).await;
    hub.leave(&peer);
}

/// Sends `text` as a text message.
async fn send_text(
    out: &mut Outgoing,
    text: String,
) -> Result<(), tokio_tungstenite::tungstenite::Error> {
    out.send(Message::text(text)).await
}

/// The client's conversation: server info, then in turn what is new
/// (channels, frames, a warning when it starts to miss frames) and what it
/// asks, until it closes or the server stops.
async fn talk(
    ws: Socket,
    hub: &Hub,
    peer: &Peer,
    mut stop: watch::Receiver<bool>,
    session: &str,
) -> Result<(), tokio_tungstenite::tungstenite::Error> {
    let (mut out, mut incoming) = ws.split();
    send_text(&mut out, protocol::server_info("octohil", session)).await?;
    let (mut advertised, mut warned_at) = (0, 0);
    loop {
        let new = hub.channels_after(advertised);
        if !new.is_empty() {
            advertised += new.len();
            send_text(&mut out, protocol::advertise(&new)).await?;
        }
        while let Some(frame) = peer.next_frame() {
            out.send(Message::binary(frame)).await?;
            peer.sent();
        }
        // Told on the first frame missed, then each time the count doubles.
        let refused = peer.refused();
        if refused > warned_at {
            warned_at = refused.saturating_mul(2).saturating_sub(1);
            let text = format!(
                "the live view dropped {refused} messages for this client: it reads slower than the run"
            );
            send_text(&mut out, protocol::status(StatusLevel::Warning, &text)).await?;
        }
        if *stop.borrow() {
            let _ = out.send(Message::Close(None)).await;
            return Ok(());
        }
        tokio::select! {
            m = incoming.next() => match m {
                Some(Ok(Message::Text(t))) => act(hub, peer, &mut out, &t).await?,
                Some(Ok(Message::Close(_))) | None => return Ok(()),
                Some(Err(e)) => return Err(e),
                Some(Ok(_)) => {}
            },
            () = peer.wake.notified() => {}
            changed = stop.changed() => if changed.is_err() { return Ok(()) },
        }
    }
}

/// What a client asked for, done; a bad request gets a warning back.
async fn act(
    hub: &Hub,
    peer: &Peer,
    out: &mut Outgoing,
    text: &str,
) -> Result<(), tokio_tungstenite::tungstenite::Error> {
    let warning = match protocol::parse_client(text) {
        Ok(ClientRequest::Subscribe(pairs)) => {
            let s = hub.subscribe(peer, &pairs);
            (!s.unknown.is_empty()).then(|| format!("no channel with id {:?}", s.unknown))
        }
        Ok(ClientRequest::Unsubscribe(ids)) => {
            hub.unsubscribe(peer, &ids);
            None
        }
        Ok(ClientRequest::Other(_)) => None,
        Err(e) => Some(e.to_string()),
    };
    match warning {
        Some(w) => send_text(out, protocol::status(StatusLevel::Warning, &w)).await,
        None => Ok(()),
    }
}
