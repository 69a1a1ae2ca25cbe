//! TCP clients, as ArduPilot SITL serves them on 5760: each connection is its own
//! peer (its own sequence, signing link, streams and reply budget) while it is
//! connected. A reader task cuts the byte stream into frames (a frame may arrive
//! over several reads) and hands them to the server as datagrams are; a writer
//! task drains a bounded queue, so a client that does not read loses frames
//! instead of stalling the server.

use super::*;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};

/// Most TCP clients connected at once; more are refused (closed).
pub(super) const MAX_TCP_CLIENTS: usize = 8;
/// Frames queued for one client's socket; beyond it frames are dropped (counted).
const TCP_QUEUE: usize = 512;
/// The reader's buffer, bytes: room for several of the largest frames.
const READ_BUFFER: usize = 4096;

/// What a connection's reader tells the server.
#[derive(Debug)]
pub(super) enum TcpEvent {
    /// One whole frame (or a run of bytes that hold none, to be counted bad).
    Bytes(SocketAddr, Vec<u8>),
    /// The client went away.
    Closed(SocketAddr),
}

/// Waits for the next client, forever without a listener.
pub(super) async fn accept(listener: Option<&TcpListener>) -> io::Result<(TcpStream, SocketAddr)> {
    match listener {
        Some(l) => l.accept().await,
        None => std::future::pending().await,
    }
}

/// Length of the MAVLink frame at the start of `buf`, if it starts with a magic
/// byte and its header is there: v1 6 + payload + 2; v2 10 + payload + 2, and 13
/// more when signed.
pub fn frame_len(buf: &[u8]) -> Option<usize> {
    match *buf.first()? {
        0xFE => Some(usize::from(*buf.get(1)?) + 8),
        0xFD => {
            let signed = buf.get(2)? & 0x01 != 0;
            Some(usize::from(*buf.get(1)?) + 12 + if signed { 13 } else { 0 })
        }
        _ => None,
    }
}

/// Cuts the whole frames off the front of `buf`, calling `each(bytes, true)` with
/// each valid one and `each(bytes, false)` with each run of bytes that is not a
/// frame (garbage, a bad CRC; after a bad candidate the search resumes one byte
/// on). What remains is the start of a frame still arriving.
pub fn split_stream(buf: &mut Vec<u8>, scratch: &mut Vec<Frame>, mut each: impl FnMut(&[u8], bool)) {
    let mut at = 0;
    let mut garbage_from = None;
    while at < buf.len() {
        let Some(len) = frame_len(&buf[at..]).or_else(|| (!matches!(buf[at], 0xFE | 0xFD)).then_some(0)) else {
            break; // a header still arriving
        };
        if len > 0 && at + len > buf.len() {
            break; // a frame still arriving
        }
        if len > 0 {
            wire::frames(&buf[at..at + len], scratch);
            // The candidate itself, not a frame the reader found inside it.
            if scratch.len() == 1 && scratch[0].bytes().len() == len {
                if let Some(g) = garbage_from.take() {
                    each(&buf[g..at], false);
                }
                each(&buf[at..at + len], true);
                at += len;
                continue;
            }
        }
        garbage_from.get_or_insert(at);
        at += 1;
    }
    if let Some(g) = garbage_from {
        each(&buf[g..at], false);
    }
    buf.drain(..at);
}

/// Reads one connection until it closes, handing its frames to the server.
async fn read_client(mut stream: tokio::net::tcp::OwnedReadHalf, from: SocketAddr, events: mpsc::Sender<TcpEvent>) {
    let mut buf = Vec::with_capacity(READ_BUFFER);
    let mut chunk = [0u8; READ_BUFFER];
    let mut scratch = Vec::with_capacity(2);
    loop {
        let room = READ_BUFFER - buf.len();
        match stream.read(&mut chunk[..room]).await {
            Ok(0) => break,
            Ok(n) => buf.extend_from_slice(&chunk[..n]),
            Err(e) if transient(&e) => continue,
            Err(e) => {
                debug!(%from, "TCP read: {e}");
                break;
            }
        }
        let mut out = Vec::new();
        // Bad runs go to the server too, which counts them as bad datagrams.
        split_stream(&mut buf, &mut scratch, |bytes, _| out.push(bytes.to_vec()));
        for bytes in out {
            // Backpressure: a client faster than the server waits in TCP's window.
            if events.send(TcpEvent::Bytes(from, bytes)).await.is_err() {
                return;
            }
        }
    }
    let _ = events.send(TcpEvent::Closed(from)).await;
}

/// Writes what the server queued for one connection until either side closes.
async fn write_client(mut stream: tokio::net::tcp::OwnedWriteHalf, from: SocketAddr, mut queue: mpsc::Receiver<Vec<u8>>) {
    while let Some(frame) = queue.recv().await {
        if let Err(e) = stream.write_all(&frame).await {
            debug!(%from, "TCP write: {e}");
            return;
        }
    }
}

impl Server<'_> {
    /// A new client: its peer and its reader and writer tasks, or a refusal when
    /// [`MAX_TCP_CLIENTS`] are connected or the peer table has no room.
    /// A new client: its peer and its reader and writer tasks. With [`MAX_TCP_CLIENTS`]
    /// connected, the idlest of them that has not commanded lately is closed for it,
    /// as the UDP table evicts; when none may be, or the peer table has no room, the
    /// newcomer is refused.
    pub(super) fn on_tcp_connect(&mut self, stream: TcpStream, from: SocketAddr) {
        let now = Instant::now();
        let connected = self.peers.iter().filter(|p| p.tcp.is_some()).count();
        if self.peer_index(from).is_some() {
            self.stats.peers_refused += 1;
            warn!(%from, "TCP client refused: already a peer");
            return;
        }
        if connected >= MAX_TCP_CLIENTS {
            let Some(evict) = self.evictable(now, true) else {
                self.stats.peers_refused += 1;
                warn!(%from, connected, "TCP client refused: {MAX_TCP_CLIENTS} connected, all commanding");
                return;
            };
            let old = self.peers.remove(evict);
            self.stats.peers_evicted += 1;
            warn!(new = %from, dropped = %old.addr, "TCP clients full ({MAX_TCP_CLIENTS}): the idlest closed");
            old.close();
        }
        let (tx, rx) = mpsc::channel(TCP_QUEUE);
        let _ = stream.set_nodelay(true);
        let reader = {
            let (read, write) = stream.into_split();
            tokio::spawn(write_client(write, from, rx));
            tokio::spawn(read_client(read, from, self.tcp_events.clone())).abort_handle()
        };
        let peer = Peer { tcp: Some(tx), tcp_reader: Some(reader.clone()), ..Peer::new(from, Some(now), false, 0, now) };
        if !self.admit(peer) {
            reader.abort();
            warn!(%from, "TCP client refused: peer table full");
            return;
        }
        info!(%from, "TCP client connected");
    }

    pub(super) fn on_tcp_event(&mut self, event: TcpEvent) {
        match event {
            TcpEvent::Bytes(from, bytes) => self.on_datagram(&bytes, from),
            TcpEvent::Closed(from) => {
                if let Some(i) = self.peers.iter().position(|p| p.addr == from && p.tcp.is_some()) {
                    self.peers.remove(i).close();
                    info!(%from, "TCP client disconnected");
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::ardupilotmega::HEARTBEAT_DATA;

    fn heartbeat(seq: u8) -> Vec<u8> {
        let mut raw = MAVLinkV2MessageRaw::new();
        let header = MavHeader { system_id: 255, component_id: 190, sequence: seq };
        wire::encode(&mut raw, header, &MavMessage::HEARTBEAT(HEARTBEAT_DATA::DEFAULT), false).to_vec()
    }

    #[test]
    fn frames_split_across_reads_and_garbage_between_them() {
        let (a, b) = (heartbeat(1), heartbeat(2));
        let mut stream = b"junk\xFD\x05".to_vec();
        stream.extend_from_slice(&a);
        stream.extend_from_slice(&b);
        let mut buf = Vec::new();
        let mut scratch = Vec::new();
        let (mut frames, mut bad) = (Vec::new(), Vec::new());
        // Byte by byte: every frame is whole when handed over, and nothing is lost.
        for &byte in &stream {
            buf.push(byte);
            split_stream(&mut buf, &mut scratch, |b, valid| if valid { frames.push(b.to_vec()) } else { bad.push(b.to_vec()) });
        }
        assert_eq!(frames, vec![a.clone(), b.clone()]);
        assert_eq!(bad.concat(), b"junk\xFD\x05".to_vec());
        assert!(buf.is_empty());
        // A frame cut in two waits for its end.
        let mut buf = a[..7].to_vec();
        let mut n = 0;
        split_stream(&mut buf, &mut scratch, |_, valid| n += if valid { 1 } else { 100 });
        assert_eq!((n, buf.len()), (0, 7));
        buf.extend_from_slice(&a[7..]);
        split_stream(&mut buf, &mut scratch, |_, valid| n += if valid { 1 } else { 100 });
        assert_eq!((n, buf.len()), (1, 0));
    }

    #[test]
    fn frame_lengths_of_both_versions() {
        assert_eq!(frame_len(&[0xFE, 9]), Some(17));
        assert_eq!(frame_len(&[0xFD, 9, 0]), Some(21));
        assert_eq!(frame_len(&[0xFD, 9, 1]), Some(34));
        assert_eq!(frame_len(&[0xFD, 9]), None);
        assert_eq!(frame_len(&[0x00]), None);
        assert_eq!(frame_len(&[]), None);
    }
}
