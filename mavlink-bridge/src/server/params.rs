//! The parameter protocol's replies. A PARAM_REQUEST_LIST queues the list for its
//! peer, sent a few values per scheduler tick within the peer's reply budget; a repeat
//! while it is in flight restarts nothing, so one datagram of requests costs one list.

use super::*;

impl Server<'_> {
    pub(super) fn param_value(&self, index: usize) -> Option<MavMessage> {
        let params = self.vehicle.params.borrow();
        let d = params.descriptor(index)?;
        let value = params.value(index)?;
        Some(MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
            param_value: value as f32,
            param_count: params.len().min(usize::from(u16::MAX)) as u16,
            param_index: index.min(usize::from(u16::MAX)) as u16,
            param_id: d.name.into(),
            param_type: match d.kind {
                ParamKind::Float => MavParamType::MAV_PARAM_TYPE_REAL32,
                ParamKind::Int => MavParamType::MAV_PARAM_TYPE_INT32,
                ParamKind::Int8 => MavParamType::MAV_PARAM_TYPE_INT8,
                ParamKind::Int16 => MavParamType::MAV_PARAM_TYPE_INT16,
            },
        }))
    }

    /// PARAM_REQUEST_LIST from `from`: queues its list unless one is in flight.
    pub(super) fn request_param_list(&mut self, from: SocketAddr) {
        match self.peer_index(from) {
            Some(i) => {
                let peer = &mut self.peers[i];
                if peer.param_next.is_none() {
                    peer.param_next = Some(0);
                }
            }
            None => debug!(%from, "PARAM_REQUEST_LIST from a peer outside the table: not served"),
        }
    }

    /// Sends the next values of every queued parameter list.
    pub(super) fn service_param_lists(&mut self, now: Instant) {
        // The longest PARAM_VALUE frame: MAVLink 2 header and CRC, payload, signature.
        const PARAM_VALUE_FRAME_MAX: usize = 12 + 25 + 13;
        let count = self.vehicle.params.borrow().len();
        for i in 0..self.peers.len() {
            for _ in 0..PARAMS_PER_TICK {
                let Some(next) = self.peers[i].param_next else {
                    break;
                };
                // Over budget the list waits (nothing is dropped) until it refills.
                if !self.peers[i].replies.allows(PARAM_VALUE_FRAME_MAX, now) {
                    break;
                }
                let to = self.peers[i].addr;
                match self.param_value(next) {
                    Some(v) => {
                        self.reply(Some(i), to, &v);
                        self.peers[i].param_next = (next + 1 < count).then_some(next + 1);
                    }
                    None => self.peers[i].param_next = None,
                }
            }
        }
    }
}
