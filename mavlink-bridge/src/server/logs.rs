//! The log protocol, as ArduPilot answers it: LOG_REQUEST_LIST lists the DataFlash
//! logs of [`BridgeConfig::log_dir`] (LOG_ENTRY each; one with `num_logs` 0 when
//! there are none), LOG_REQUEST_DATA sends the bytes asked for as LOG_DATA of 90
//! bytes (one with `count` 0 past the end), LOG_REQUEST_END stops a transfer and
//! LOG_ERASE removes every log but the one being written. The bytes are read when
//! asked for; a log still being written grows, and a later request reads more.

use super::*;
use mavlink::dialects::ardupilotmega::{LOG_DATA_DATA, LOG_ENTRY_DATA};

/// LOG_DATA sent per peer and scheduler tick: 225 kB/s of log at the 10 ms tick.
const LOG_DATA_PER_TICK: usize = 25;
/// Bytes of one LOG_DATA.
const CHUNK: usize = 90;

/// A transfer in flight: what is left of the bytes asked for.
#[derive(Debug)]
pub(super) struct LogSend {
    id: u16,
    ofs: u32,
    data: Vec<u8>,
    sent: usize,
}

impl Server<'_> {
    fn logs(&self) -> Vec<(u32, PathBuf)> {
        let Some(dir) = &self.config.log_dir else { return Vec::new() };
        match crate::logs::list(dir) {
            Ok(logs) => logs,
            Err(e) => {
                warn!(dir = %dir.display(), "DataFlash logs cannot be listed: {e}");
                Vec::new()
            }
        }
    }

    pub(super) fn log_list(&mut self, from: SocketAddr, start: u16, end: u16) {
        let logs = self.logs();
        let count = logs.len().min(usize::from(u16::MAX)) as u16;
        let last = logs.last().map_or(0, |(n, _)| (*n).min(u32::from(u16::MAX)) as u16);
        if logs.is_empty() {
            let none = LOG_ENTRY_DATA { time_utc: 0, size: 0, id: 0, num_logs: 0, last_log_num: 0 };
            self.send_to(from, &MavMessage::LOG_ENTRY(none));
            return;
        }
        for (number, path) in &logs {
            let Ok(id) = u16::try_from(*number) else { continue };
            if id < start || id > end {
                continue;
            }
            let meta = std::fs::metadata(path).ok();
            let size = meta.as_ref().map_or(0, |m| m.len().min(u64::from(u32::MAX)) as u32);
            let time_utc = meta
                .and_then(|m| m.modified().ok())
                .and_then(|t| t.duration_since(UNIX_EPOCH).ok())
                .map_or(0, |d| d.as_secs().min(u64::from(u32::MAX)) as u32);
            let entry = LOG_ENTRY_DATA { time_utc, size, id, num_logs: count, last_log_num: last };
            self.send_to(from, &MavMessage::LOG_ENTRY(entry));
        }
    }

    pub(super) fn log_data(&mut self, from: SocketAddr, id: u16, ofs: u32, count: u32) {
        let Some(i) = self.peer_index(from) else {
            debug!(%from, "LOG_REQUEST_DATA from a peer outside the table: not served");
            return;
        };
        let path = self.logs().into_iter().find(|(n, _)| *n == u32::from(id)).map(|(_, p)| p);
        let data = match path.map(|p| std::fs::read(&p)) {
            Some(Ok(bytes)) => {
                let from = (ofs as usize).min(bytes.len());
                let to = from.saturating_add(count as usize).min(bytes.len());
                bytes[from..to].to_vec()
            }
            Some(Err(e)) => {
                warn!(id, "DataFlash log cannot be read: {e}");
                Vec::new()
            }
            None => Vec::new(),
        };
        self.peers[i].log_send = Some(LogSend { id, ofs, data, sent: 0 });
    }

    pub(super) fn log_erase(&mut self) {
        let logs = self.logs();
        // The newest is the one being written: it stays, as ArduPilot's open log does.
        for (_, path) in logs.iter().rev().skip(1) {
            if let Err(e) = std::fs::remove_file(path) {
                warn!(path = %path.display(), "DataFlash log cannot be erased: {e}");
            }
        }
    }

    /// Sends the next LOG_DATA of every transfer in flight.
    pub(super) fn service_log_data(&mut self) {
        for i in 0..self.peers.len() {
            for _ in 0..LOG_DATA_PER_TICK {
                let Some(t) = &mut self.peers[i].log_send else { break };
                let n = (t.data.len() - t.sent).min(CHUNK);
                let mut data = [0u8; CHUNK];
                data[..n].copy_from_slice(&t.data[t.sent..t.sent + n]);
                let msg = LOG_DATA_DATA { ofs: t.ofs.saturating_add(t.sent as u32), id: t.id, count: n as u8, data };
                t.sent += n;
                // The last chunk is a short one, or an empty one past the end.
                let done = n < CHUNK || t.sent == t.data.len();
                if done {
                    self.peers[i].log_send = None;
                }
                // Outside the reply budget and the tlog: the transfer is this tick's
                // bounded share, asked for by the peer.
                self.send_to_peer(i, &MavMessage::LOG_DATA(msg), false);
                if done {
                    break;
                }
            }
        }
    }
}
