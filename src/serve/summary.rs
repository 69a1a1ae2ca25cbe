//! What `serve` writes when it ends: the run's counters, as JSON and as a table.

use super::*;

/// What `serve` writes when it ends (`--summary`): counters of the whole run.
#[derive(Debug, Serialize)]
pub struct RunSummary {
    /// Wall time served, s.
    pub wall_s: f64,
    /// Simulation time flown, s.
    pub sim_s: f64,
    /// The speed-up asked for.
    pub speedup: f64,
    /// Commands received (COMMAND_LONG, COMMAND_INT, SET_MODE; retransmissions included).
    pub commands_received: u64,
    /// COMMAND_ACKs sent, and how many of them were ACCEPTED and DENIED.
    pub commands_acked: u64,
    pub commands_accepted: u64,
    pub commands_denied: u64,
    /// Datagrams and CRC-valid frames received.
    pub rx_datagrams: u64,
    pub rx_frames: u64,
    /// Datagrams without a valid frame, and valid frames whose payload did not decode.
    pub frames_bad: u64,
    pub payloads_undecodable: u64,
    /// Whether a signing key was in force; frames it made the bridge ignore, by reason.
    pub signing: bool,
    pub signing_rejects: u64,
    pub signing_unsigned: u64,
    pub signing_bad_signature: u64,
    pub signing_replayed: u64,
    /// Datagrams sent and sends that failed.
    pub tx_packets: u64,
    pub tx_errors: u64,
    /// Tlog writes that failed.
    pub tlog_errors: u64,
    /// Log lines lost because stderr could not be written (closed pipe).
    pub log_write_errors: u64,
    /// Log lines dropped because stderr was not read fast enough (a full queue).
    pub log_lines_dropped: u64,
    /// Log lines about one peer's requests (refusal reasons) not logged: over its
    /// budget of a few a second.
    pub log_lines_suppressed: u64,
    /// Replies dropped over a peer's reply budget.
    pub replies_dropped: u64,
    /// Peers dropped from a full table for a new talker, and talkers not taken in.
    pub peers_evicted: u64,
    pub peers_refused: u64,
    /// Control steps that needed a fallback (the vehicle's CTRL_FAIL count at the end).
    pub controller_fallbacks: u64,
    /// Control steps whose computation took longer than their share of wall time
    /// (the sample time over the speed-up): the deadline monitor's DL_MISS at the end.
    pub deadline_misses: u64,
}

impl RunSummary {
    pub(super) fn new(stats: &BridgeStats, wall_s: f64, speedup: f64, signing: bool, last: &VehicleTelemetry) -> Self {
        RunSummary {
            wall_s,
            sim_s: last.time_s,
            speedup,
            commands_received: stats.commands,
            commands_acked: stats.acks,
            commands_accepted: stats.acks_accepted,
            commands_denied: stats.acks_denied,
            rx_datagrams: stats.rx_datagrams,
            rx_frames: stats.rx_frames,
            frames_bad: stats.rx_bad_datagrams,
            payloads_undecodable: stats.rx_parse_errors,
            signing,
            signing_rejects: stats.signing_rejects(),
            signing_unsigned: stats.rx_unsigned,
            signing_bad_signature: stats.rx_bad_signature,
            signing_replayed: stats.rx_replayed,
            tx_packets: stats.tx_packets,
            tx_errors: stats.tx_errors,
            tlog_errors: stats.tlog_errors,
            log_write_errors: morphsim::logging::write_errors(),
            log_lines_dropped: morphsim::logging::lines_dropped(),
            log_lines_suppressed: stats.log_lines_suppressed,
            replies_dropped: stats.replies_dropped,
            peers_evicted: stats.peers_evicted,
            peers_refused: stats.peers_refused,
            controller_fallbacks: last.ctrl_fail_count,
            deadline_misses: last.ctrl_deadline_misses,
        }
    }
}

impl RunSummary {
    /// The key numbers, one aligned row each, for the shutdown log (the file has all).
    pub(super) fn table(&self) -> String {
        let flown = if self.wall_s > 0.0 { self.sim_s / self.wall_s } else { 0.0 };
        let signing = if self.signing {
            format!(
                "on, {} frames ignored ({} unsigned, {} bad signature, {} replayed)",
                self.signing_rejects, self.signing_unsigned, self.signing_bad_signature, self.signing_replayed
            )
        } else {
            "off".to_owned()
        };
        let rows = [
            ("flown", format!("{:.1} s in {:.1} s of wall time (x{flown:.2}, x{} asked)", self.sim_s, self.wall_s, self.speedup)),
            (
                "commands",
                format!(
                    "{} received, {} answered: {} accepted, {} denied, {} other refusals",
                    self.commands_received,
                    self.commands_acked,
                    self.commands_accepted,
                    self.commands_denied,
                    self.commands_acked.saturating_sub(self.commands_accepted + self.commands_denied)
                ),
            ),
            (
                "received",
                format!(
                    "{} frames in {} datagrams, {} bad, {} undecodable",
                    self.rx_frames, self.rx_datagrams, self.frames_bad, self.payloads_undecodable
                ),
            ),
            ("sent", format!("{} datagrams, {} failed", self.tx_packets, self.tx_errors)),
            ("signing", signing),
            (
                "peers",
                format!(
                    "{} evicted, {} refused, {} replies over budget",
                    self.peers_evicted, self.peers_refused, self.replies_dropped
                ),
            ),
            ("controller", format!("{} fallbacks, {} deadline misses", self.controller_fallbacks, self.deadline_misses)),
            (
                "lost",
                format!(
                    "{} tlog writes, {} log lines failed, {} dropped unread",
                    self.tlog_errors, self.log_write_errors, self.log_lines_dropped
                ),
            ),
        ];
        let width = rows.iter().map(|(name, _)| name.len()).max().unwrap_or(0);
        let mut table = String::from("run summary\n");
        for (name, value) in rows {
            table.push_str(&format!("  {name:<width$}  {value}\n"));
        }
        table
    }
}
