//! Sending: the peer table (one MAVLink sequence and signing link per peer), replies,
//! broadcasts, COMMAND_ACK and STATUSTEXT, and the tlog record of everything sent.

use super::*;

impl Server<'_> {
    /// Sends the first `len` bytes of the transmit buffer to `to`.
    pub(super) fn send_encoded(&mut self, len: usize, to: SocketAddr) {
        if let Some(queue) = self.peers.iter().find(|p| p.addr == to).and_then(|p| p.tcp.as_ref()) {
            match queue.try_send(self.tx_raw.raw_bytes()[..len].to_vec()) {
                Ok(()) => self.stats.tx_packets += 1,
                // A client that does not read, or one that just left: the frame is lost.
                Err(_) => {
                    self.stats.tx_errors += 1;
                    if self.stats.tx_errors.is_power_of_two() {
                        warn!(%to, errors = self.stats.tx_errors, "TCP client not reading: frames dropped");
                    }
                }
            }
            return;
        }
        match self.socket.try_send_to(&self.tx_raw.raw_bytes()[..len], to) {
            Ok(_) => self.stats.tx_packets += 1,
            Err(e) => {
                self.stats.tx_errors += 1;
                // Log the first error and then every power of two, so a dead peer
                // cannot flood the log but the problem stays visible.
                if self.stats.tx_errors.is_power_of_two() {
                    warn!(%to, errors = self.stats.tx_errors, "send failed: {e}");
                }
            }
        }
    }

    pub(super) fn record(&mut self, bytes: &[u8]) {
        record_into(&mut self.tlog, &mut self.stats, bytes);
    }

    /// Records the first `len` bytes of the transmit buffer (no copy: the tlog and the
    /// buffer are disjoint fields).
    pub(super) fn record_encoded(&mut self, len: usize) {
        record_into(&mut self.tlog, &mut self.stats, &self.tx_raw.raw_bytes()[..len]);
    }

    pub(super) fn peer_index(&mut self, addr: SocketAddr) -> Option<usize> {
        self.peers.iter().position(|p| p.addr == addr)
    }

    /// Encodes `msg` into the transmit buffer, signed for link `link_id` when signing;
    /// returns the frame's length.
    pub(super) fn encode(&mut self, seq: u8, msg: &MavMessage, link_id: u8) -> usize {
        let header = self.header(seq);
        wire::encode(&mut self.tx_raw, header, msg, self.signing.is_some());
        self.seal(link_id)
    }

    /// Signs the frame in the transmit buffer (when signing) for link `link_id`; returns
    /// its length.
    pub(super) fn seal(&mut self, link_id: u8) -> usize {
        if let Some(signing) = &mut self.signing {
            signing.sign(&mut self.tx_raw, link_id, signing::timestamp_now());
        }
        self.tx_raw.raw_bytes().len()
    }

    /// Encodes `msg` for peer `index` (its own sequence) and sends it.
    pub(super) fn send_to_peer(&mut self, index: usize, msg: &MavMessage, log: bool) {
        let Some(peer) = self.peers.get_mut(index) else {
            return;
        };
        let seq = peer.seq;
        peer.seq = peer.seq.wrapping_add(1);
        let (to, link_id) = (peer.addr, peer.link_id);
        let len = self.encode(seq, msg, link_id);
        if log {
            self.record_encoded(len);
        }
        self.send_encoded(len, to);
    }

    /// Sends `msg` to `to` only (a reply), within the peer's reply budget; over it,
    /// the reply is dropped and counted. Replies to a peer not in the table use
    /// sequence 0 and share one budget.
    pub(super) fn send_to(&mut self, to: SocketAddr, msg: &MavMessage) {
        let index = self.peer_index(to);
        self.reply(index, to, msg);
    }

    /// [`Server::send_to`] for peer `index` (or none); whether it was sent.
    pub(super) fn reply(&mut self, index: Option<usize>, to: SocketAddr, msg: &MavMessage) -> bool {
        let now = Instant::now();
        let (seq, link_id) = index.map_or((0, UNLISTED_LINK_ID), |i| (self.peers[i].seq, self.peers[i].link_id));
        let len = self.encode(seq, msg, link_id);
        let budget = match index {
            Some(i) => &mut self.peers[i].replies,
            None => &mut self.unlisted_replies,
        };
        if !budget.take(len, now) {
            self.stats.replies_dropped += 1;
            if self.stats.replies_dropped.is_power_of_two() {
                warn!(%to, dropped = self.stats.replies_dropped, "reply budget used up: replies dropped");
            }
            return false;
        }
        if let Some(i) = index {
            self.peers[i].seq = seq.wrapping_add(1);
        }
        self.record_encoded(len);
        self.send_encoded(len, to);
        true
    }

    /// Sends `msg` to `to` outside the reply budget: what answers one of the peer's own
    /// commands one for one (the reason of a refusal, before its ACK).
    pub(super) fn answer(&mut self, to: SocketAddr, msg: &MavMessage) {
        match self.peer_index(to) {
            Some(i) => self.send_to_peer(i, msg, true),
            None => {
                let len = self.encode(0, msg, UNLISTED_LINK_ID);
                self.record_encoded(len);
                self.send_encoded(len, to);
            }
        }
    }

    /// Sends `msg` to every peer; the tlog gets it once.
    pub(super) fn broadcast(&mut self, msg: &MavMessage) {
        if self.peers.is_empty() {
            if self.tlog.is_some() {
                let len = self.encode(0, msg, UNLISTED_LINK_ID);
                self.record_encoded(len);
            }
            return;
        }
        for i in 0..self.peers.len() {
            self.send_to_peer(i, msg, i == 0);
        }
    }

    pub(super) fn send_ack(&mut self, to: SocketAddr, sysid: u8, compid: u8, command: u16, result: MavResult) {
        let (seq, link_id) = match self.peer_index(to) {
            Some(i) => {
                let s = self.peers[i].seq;
                self.peers[i].seq = s.wrapping_add(1);
                (s, self.peers[i].link_id)
            }
            None => (0, UNLISTED_LINK_ID),
        };
        let header = self.header(seq);
        // MAVLink: progress of an IN_PROGRESS answer, UINT8_MAX when unknown (a build's is).
        let progress = if result == MavResult::MAV_RESULT_IN_PROGRESS { u8::MAX } else { 0 };
        let signed = self.signing.is_some();
        wire::encode_command_ack(&mut self.tx_raw, header, command, (result as u8, progress), sysid, compid, signed);
        let len = self.seal(link_id);
        self.record_encoded(len);
        self.send_encoded(len, to);
        self.stats.acks += 1;
        match result {
            MavResult::MAV_RESULT_ACCEPTED => self.stats.acks_accepted += 1,
            MavResult::MAV_RESULT_DENIED => self.stats.acks_denied += 1,
            _ => {}
        }
    }

    /// A STATUSTEXT to every peer: vehicle events, CRITICAL ones included, reach every
    /// operator at once.
    pub(super) fn statustext(&mut self, severity: MavSeverity, text: &str) {
        self.statustext_to(None, severity, text);
    }

    /// A STATUSTEXT to `to` alone (outside its reply budget: it answers one of its
    /// requests), or to every peer.
    pub(super) fn statustext_to(&mut self, to: Option<SocketAddr>, severity: MavSeverity, text: &str) {
        // What answers one peer is logged within that peer's log budget: a flood of
        // refused commands must not become a flood of log lines.
        let logged = match to {
            None => true,
            Some(to) => {
                let now = Instant::now();
                match self.peer_index(to) {
                    Some(i) => self.peers[i].log_lines.take(1, now),
                    None => self.unlisted_log_lines.take(1, now),
                }
            }
        };
        if logged {
            log_statustext(severity, text);
        } else {
            self.stats.log_lines_suppressed += 1;
        }
        // One STATUSTEXT carries 50 bytes. Longer texts go out in chunks sharing a
        // non-zero id (MAVLink 2), ended by a chunk shorter than 50 bytes, so that
        // MAVProxy and QGroundControl show the whole reason, not its first 50 bytes.
        let text: String = text.chars().filter(char::is_ascii).collect();
        if text.len() <= STATUSTEXT_LEN {
            let msg = MavMessage::STATUSTEXT(STATUSTEXT_DATA { severity, text: text.as_str().into(), id: 0, chunk_seq: 0 });
            self.send_text(to, &msg);
            return;
        }
        self.statustext_id = self.statustext_id.checked_add(1).unwrap_or(1);
        let id = self.statustext_id;
        let chunks: Vec<&str> = text.as_bytes().chunks(STATUSTEXT_LEN).filter_map(|c| std::str::from_utf8(c).ok()).collect();
        let ends_short = text.len() % STATUSTEXT_LEN != 0;
        for (seq, chunk) in chunks.iter().copied().chain((!ends_short).then_some("")).enumerate() {
            let msg = MavMessage::STATUSTEXT(STATUSTEXT_DATA { severity, text: chunk.into(), id, chunk_seq: seq as u8 });
            self.send_text(to, &msg);
        }
    }

    fn send_text(&mut self, to: Option<SocketAddr>, msg: &MavMessage) {
        match to {
            Some(to) => self.answer(to, msg),
            None => self.broadcast(msg),
        }
    }

    pub(super) fn touch_peer(&mut self, from: SocketAddr) {
        let now = Instant::now();
        if let Some(p) = self.peers.iter_mut().find(|p| p.addr == from) {
            p.last_heard = Some(now);
            return;
        }
        if self.admit(Peer::new(from, Some(now), false, 0, now)) {
            info!(%from, "new MAVLink peer");
        }
    }

    /// Takes `peer` into the table with the next link id, evicting for it when the
    /// table is full; false when nobody may be evicted.
    pub(super) fn admit(&mut self, mut peer: Peer) -> bool {
        let (now, from) = (Instant::now(), peer.addr);
        if self.peers.len() >= MAX_PEERS {
            // A UDP peer makes room, for a TCP client too: TCP clients are replaced
            // only by one another (`on_tcp_connect`), within their own limit.
            let Some(evict) = self.evictable(now, false) else {
                self.stats.peers_refused += 1;
                if self.stats.peers_refused.is_power_of_two() {
                    warn!(%from, refused = self.stats.peers_refused, "peer table full of --out targets, TCP clients and recent commanders: new peer not served streams");
                }
                return false;
            };
            let old = self.peers.remove(evict);
            let old_addr = old.addr;
            old.close();
            self.stats.peers_evicted += 1;
            // Every eviction is worth knowing, but a squatter flood must not flood the log.
            if self.stats.peers_evicted.is_power_of_two() {
                warn!(new = %from, dropped = %old_addr, evicted = self.stats.peers_evicted, "peer table full ({MAX_PEERS}): least recently heard peer dropped");
            }
        }
        peer.link_id = self.next_link_id;
        // 1..=255, then round again: link ids only need to differ between the peers
        // of the moment, and at most 32 are tracked.
        self.next_link_id = self.next_link_id % 255 + 1;
        self.peers.push(peer);
        true
    }

    /// The peer a newcomer replaces in a full table: the least recently heard that is
    /// not an `--out` target and has not commanded within [`COMMANDER_GRACE`], among
    /// the TCP clients for a TCP newcomer and the UDP peers for a UDP one (each kind
    /// has its own limit).
    pub(super) fn evictable(&self, now: Instant, tcp: bool) -> Option<usize> {
        self.peers
            .iter()
            .enumerate()
            .filter(|(_, p)| !p.permanent && p.tcp.is_some() == tcp && p.commanded.is_none_or(|t| now - t >= COMMANDER_GRACE))
            .min_by_key(|(_, p)| p.last_heard)
            .map(|(i, _)| i)
    }

    /// Notes that peer `from` sent a command (it is then not evicted for a while).
    pub(super) fn note_commander(&mut self, from: SocketAddr) {
        if let Some(i) = self.peer_index(from) {
            self.peers[i].commanded = Some(Instant::now());
        }
    }
}

impl Peer {
    pub(super) fn new(addr: SocketAddr, last_heard: Option<Instant>, permanent: bool, link_id: u8, now: Instant) -> Self {
        Peer {
            addr,
            last_heard,
            permanent,
            seq: 0,
            link_id,
            commanded: None,
            param_next: None,
            log_send: None,
            replies: ReplyBudget::full(now),
            log_lines: ReplyBudget::log_lines(now),
            streams: default_streams(),
            tcp: None,
            tcp_reader: None,
            told_ignored: 0,
        }
    }

    /// Ends what serves a dropped peer: a TCP client's reader, and with the queue
    /// (dropped with the peer) its writer, which closes the connection.
    pub(super) fn close(self) {
        if let Some(reader) = &self.tcp_reader {
            reader.abort();
        }
    }
}

/// A token bucket: `rate_per_s` refilled each second, at most `cap` saved. Reply
/// bytes ([`ReplyBudget::full`]) and log lines ([`ReplyBudget::log_lines`]).
#[derive(Debug, Clone, Copy)]
pub(super) struct ReplyBudget {
    tokens: f64,
    at: Instant,
    rate_per_s: f64,
    cap: f64,
}

impl ReplyBudget {
    /// Reply bytes: [`REPLY_BYTES_PER_S`], at most [`REPLY_BURST_BYTES`] saved.
    pub(super) fn full(now: Instant) -> Self {
        ReplyBudget { tokens: REPLY_BURST_BYTES, at: now, rate_per_s: REPLY_BYTES_PER_S, cap: REPLY_BURST_BYTES }
    }

    /// Log lines about one peer's requests: [`LOG_LINES_PER_S`], burst [`LOG_LINES_BURST`].
    pub(super) fn log_lines(now: Instant) -> Self {
        ReplyBudget { tokens: LOG_LINES_BURST, at: now, rate_per_s: LOG_LINES_PER_S, cap: LOG_LINES_BURST }
    }

    fn refill(&mut self, now: Instant) {
        let dt_s = now.saturating_duration_since(self.at).as_secs_f64();
        self.tokens = (self.tokens + dt_s * self.rate_per_s).min(self.cap);
        self.at = now;
    }

    /// Whether `len` may be taken now.
    pub(super) fn allows(&mut self, len: usize, now: Instant) -> bool {
        self.refill(now);
        self.tokens >= len as f64
    }

    /// Takes `len` if it may be taken now.
    pub(super) fn take(&mut self, len: usize, now: Instant) -> bool {
        let ok = self.allows(len, now);
        if ok {
            self.tokens -= len as f64;
        }
        ok
    }
}

fn record_into(tlog: &mut Option<Tlog>, stats: &mut BridgeStats, bytes: &[u8]) {
    if let Some(tlog) = tlog {
        if let Err(e) = tlog.record(bytes) {
            stats.tlog_errors += 1;
            if stats.tlog_errors.is_power_of_two() {
                error!(errors = stats.tlog_errors, "tlog write failed, the log is incomplete: {e}");
            }
        }
    }
}

/// Every STATUSTEXT sent is also logged (target `statustext`), at its severity, so the
/// console shows what the ground stations are told.
fn log_statustext(severity: MavSeverity, text: &str) {
    use MavSeverity::*;
    match severity {
        MAV_SEVERITY_EMERGENCY | MAV_SEVERITY_ALERT | MAV_SEVERITY_CRITICAL | MAV_SEVERITY_ERROR => {
            error!(target: "statustext", "{text}")
        }
        MAV_SEVERITY_WARNING => warn!(target: "statustext", "{text}"),
        MAV_SEVERITY_NOTICE | MAV_SEVERITY_INFO => info!(target: "statustext", "{text}"),
        MAV_SEVERITY_DEBUG => debug!(target: "statustext", "{text}"),
    }
}
