//! MAVLink 2 message signing (mavlink.io, "Message Signing"), the bridge's side.
//!
//! A signed frame carries 13 more bytes: a link id, a 48-bit timestamp in units of
//! 10 µs since 2015-01-01T00:00:00Z, and the first 48 bits of
//! `SHA-256(secret ‖ frame up to and including the CRC ‖ link id ‖ timestamp)`. The hash
//! and the byte layout are rust-mavlink's (`MAVLinkV2MessageRaw::calculate_signature` and
//! the signature accessors); what the crate's `SigningData` does not fit here is the
//! bookkeeping, so [`Signing`] keeps its own:
//!
//! - **one link id per peer** (the server numbers its peers), where `SigningData` has one
//!   per connection;
//! - **outgoing timestamps** from the wall clock, whatever the simulation speed-up (the
//!   peer compares them with its own clock), strictly increasing: a frame sent in the
//!   same 10 µs tick as the previous one gets the previous timestamp + 1;
//! - **incoming checks with a reason** ([`Verdict`]), so that unsigned frames, wrong
//!   signatures and replays are counted apart: a replay is a validly signed frame whose
//!   timestamp is not greater than the last one accepted from its stream
//!   `(link id, system id, component id)`, or, for a stream not seen before, more than
//!   one minute (6,000,000 ticks) older than our clock.
//!
//! The secret comes from a key file ([`SigningKey::parse`]): 64 hexadecimal characters
//! are the 32-byte secret itself; anything else is a passphrase, hashed with SHA-256
//! into the secret as MAVProxy's signing module does (`signing setup PASSPHRASE`), so a
//! MAVProxy user can reuse theirs.

use std::collections::HashMap;
use std::time::{SystemTime, UNIX_EPOCH};

use mavlink::{MAVLinkMessageRaw, MAVLinkV2MessageRaw};
use sha2::{Digest, Sha256};

/// 2015-01-01T00:00:00Z as Unix time, s: the origin of signing timestamps.
pub const SIGNING_EPOCH_UNIX_S: u64 = 1_420_070_400;
/// One minute in timestamp units (10 µs): how much older than our clock the first
/// frame of a new stream may be.
pub const NEW_STREAM_MAX_AGE_TICKS: u64 = 60 * 100_000;
/// The incompatibility flag of a signed MAVLink 2 frame.
const IFLAG_SIGNED: u8 = 0x01;

/// The 32-byte shared secret. `Debug` does not print it.
#[derive(Clone, PartialEq, Eq)]
pub struct SigningKey([u8; 32]);

impl std::fmt::Debug for SigningKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("SigningKey(..)")
    }
}

/// Why a key file's text holds no key.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum KeyError {
    /// Nothing but whitespace.
    #[error("the key file is empty (expected 64 hexadecimal characters or a passphrase)")]
    Empty,
}

impl SigningKey {
    /// The secret itself.
    pub fn from_secret(secret: [u8; 32]) -> Self {
        SigningKey(secret)
    }

    /// The key a key file's text stands for, surrounding whitespace (and the final
    /// newline) trimmed: exactly 64 hexadecimal characters are the secret, anything
    /// else a passphrase whose UTF-8 bytes are hashed with SHA-256 (MAVProxy's
    /// `passphrase_to_key`; a passphrase that happens to be 64 hex digits is read as hex).
    pub fn parse(text: &str) -> Result<Self, KeyError> {
        let text = text.trim();
        if text.is_empty() {
            return Err(KeyError::Empty);
        }
        if let Some(secret) = hex32(text) {
            return Ok(SigningKey(secret));
        }
        Ok(Self::from_passphrase(text))
    }

    /// SHA-256 of the passphrase's UTF-8 bytes.
    pub fn from_passphrase(passphrase: &str) -> Self {
        SigningKey(Sha256::digest(passphrase.as_bytes()).into())
    }

    /// The secret's bytes (for clients in tests that sign with it).
    pub fn secret(&self) -> &[u8; 32] {
        &self.0
    }
}

/// 64 hexadecimal digits as 32 bytes.
fn hex32(text: &str) -> Option<[u8; 32]> {
    let digits = text.as_bytes();
    if digits.len() != 64 {
        return None;
    }
    let nibble = |c: u8| (c as char).to_digit(16).map(|d| d as u8);
    let mut out = [0u8; 32];
    for (byte, pair) in out.iter_mut().zip(digits.chunks_exact(2)) {
        *byte = (nibble(pair[0])? << 4) | nibble(pair[1])?;
    }
    Some(out)
}

/// The signing timestamp of wall-clock time `now`: 10 µs units since 2015-01-01 UTC
/// (0 before that date).
pub fn timestamp_of(now: SystemTime) -> u64 {
    let since_unix_us = now.duration_since(UNIX_EPOCH).map(|d| d.as_micros()).unwrap_or(0);
    let since_epoch_us = since_unix_us.saturating_sub(u128::from(SIGNING_EPOCH_UNIX_S) * 1_000_000);
    u64::try_from(since_epoch_us / 10).unwrap_or(u64::MAX)
}

/// The signing timestamp of the wall clock now.
pub fn timestamp_now() -> u64 {
    timestamp_of(SystemTime::now())
}

/// What a received frame's signature says.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Signed with our key, newer than anything seen on its stream.
    Accepted,
    /// Not signed (MAVLink 1, or MAVLink 2 without the signed flag).
    Unsigned,
    /// Signed, but not with our key (or altered on the way).
    BadSignature,
    /// Correctly signed but not new: a timestamp not after the stream's last, or a new
    /// stream starting more than a minute in the past.
    Replay,
}

/// The signing state of one endpoint: the key, the last timestamp sent and the last
/// timestamp accepted per stream.
#[derive(Debug)]
pub struct Signing {
    key: SigningKey,
    last_sent: u64,
    /// Last accepted timestamp per (link id, system id, component id). Entries are only
    /// made by correctly signed frames, so only a key holder can grow it.
    streams: HashMap<(u8, u32, u8), u64>,
}

impl Signing {
    /// Fresh state for `key`.
    pub fn new(key: SigningKey) -> Self {
        Signing { key, last_sent: 0, streams: HashMap::new() }
    }

    /// The timestamp for the next frame sent when the clock reads `now`: `now`, or one
    /// more than the previous frame's if the clock has not advanced (or went back).
    pub fn next_timestamp(&mut self, now: u64) -> u64 {
        let ts = now.max(self.last_sent.saturating_add(1));
        self.last_sent = ts;
        ts
    }

    /// Signs `frame`, which must have been serialized with the signed flag set (its CRC
    /// covers the flags): writes link id, timestamp and signature.
    pub fn sign(&mut self, frame: &mut MAVLinkV2MessageRaw, link_id: u8, now: u64) {
        debug_assert!(frame.incompatibility_flags() & IFLAG_SIGNED != 0, "frame not serialized for signing");
        let ts = self.next_timestamp(now);
        *frame.signature_link_id_mut() = link_id;
        frame.signature_timestamp_bytes_mut().copy_from_slice(&ts.to_le_bytes()[..6]);
        let mut signature = [0u8; 6];
        frame.calculate_signature(&self.key.0, &mut signature);
        frame.signature_value_mut().copy_from_slice(&signature);
    }

    /// Checks a received frame against the key and the stream's last timestamp, with
    /// our clock at `now`; an accepted frame advances its stream.
    pub fn check(&mut self, frame: &MAVLinkMessageRaw, now: u64) -> Verdict {
        let MAVLinkMessageRaw::V2(frame) = frame else {
            return Verdict::Unsigned;
        };
        if frame.incompatibility_flags() & IFLAG_SIGNED == 0 {
            return Verdict::Unsigned;
        }
        let mut expected = [0u8; 6];
        frame.calculate_signature(&self.key.0, &mut expected);
        // Not constant-time: an attacker on UDP learns nothing usable from the timing of
        // a 6-byte comparison against a per-frame hash.
        if expected != frame.signature_value() {
            return Verdict::BadSignature;
        }
        let ts = frame.signature_timestamp();
        let stream = (frame.signature_link_id(), frame.system_id(), frame.component_id());
        let fresh = match self.streams.get(&stream) {
            Some(&last) => ts > last,
            None => ts.saturating_add(NEW_STREAM_MAX_AGE_TICKS) >= now,
        };
        if !fresh {
            return Verdict::Replay;
        }
        self.streams.insert(stream, ts);
        Verdict::Accepted
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::ardupilotmega::{MavMessage, PARAM_REQUEST_LIST_DATA};
    use mavlink::{MavHeader, MavlinkReader};
    use std::time::Duration;

    #[test]
    fn hex_and_passphrase_keys() {
        let hex = "000102030405060708090a0b0c0d0e0f101112131415161718191A1B1C1D1E1F";
        let key = SigningKey::parse(&format!("  {hex}\n")).expect("hex");
        let want: Vec<u8> = (0u8..32).collect();
        assert_eq!(key.secret().as_slice(), want.as_slice());
        // SHA-256("abc"), FIPS 180-2 appendix B.1: what MAVProxy's passphrase_to_key gives.
        let abc = SigningKey::parse("abc\n").expect("passphrase");
        assert_eq!(abc.secret(), &hex32("ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad").expect("digest"));
        // 63 or 65 digits, or a non-hex character: a passphrase.
        assert_eq!(SigningKey::parse(&hex[1..]).expect("p"), SigningKey::from_passphrase(&hex[1..]));
        assert_eq!(SigningKey::parse(&hex.replace('0', "g")).expect("p"), SigningKey::from_passphrase(&hex.replace('0', "g")));
        assert_eq!(SigningKey::parse(" \n\t"), Err(KeyError::Empty));
        assert_eq!(format!("{key:?}"), "SigningKey(..)");
    }

    #[test]
    fn timestamps_count_10us_from_2015_and_never_repeat() {
        let t = UNIX_EPOCH + Duration::from_secs(SIGNING_EPOCH_UNIX_S) + Duration::from_micros(1234);
        assert_eq!(timestamp_of(t), 123);
        assert_eq!(timestamp_of(UNIX_EPOCH), 0);
        let mut s = Signing::new(SigningKey::from_passphrase("x"));
        assert_eq!(s.next_timestamp(1000), 1000);
        assert_eq!(s.next_timestamp(1000), 1001);
        assert_eq!(s.next_timestamp(900), 1002);
        assert_eq!(s.next_timestamp(5000), 5000);
    }

    fn signed_frame(s: &mut Signing, link_id: u8, now: u64) -> MAVLinkMessageRaw {
        let mut raw = MAVLinkV2MessageRaw::new();
        let msg = MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA { target_system: 1, target_component: 1 });
        raw.serialize_message_for_signing(MavHeader { system_id: 255, component_id: 190, sequence: 0 }, &msg);
        s.sign(&mut raw, link_id, now);
        // Through the reader, as frames arrive.
        let mut reader = MavlinkReader::with_capacity(0, raw.raw_bytes());
        reader.read_any_raw_message::<MavMessage>().expect("signed frame reads back")
    }

    #[test]
    fn accepts_own_signature_rejects_wrong_key_replay_and_stale_streams() {
        let now = 10_000_000_000;
        let key = SigningKey::from_passphrase("secret");
        let mut client = Signing::new(key.clone());
        let mut server = Signing::new(key);
        let first = signed_frame(&mut client, 3, now);
        assert_eq!(server.check(&first, now), Verdict::Accepted);
        assert_eq!(server.check(&first, now), Verdict::Replay);
        assert_eq!(server.check(&signed_frame(&mut client, 3, now), now), Verdict::Accepted);
        // Another link id is another stream.
        assert_eq!(server.check(&signed_frame(&mut client, 4, now), now), Verdict::Accepted);
        // A new stream more than a minute old is refused; within the minute accepted.
        let mut late = Signing::new(SigningKey::from_passphrase("secret"));
        let stale = signed_frame(&mut late, 9, now - NEW_STREAM_MAX_AGE_TICKS - 1);
        assert_eq!(server.check(&stale, now), Verdict::Replay);
        let mut late = Signing::new(SigningKey::from_passphrase("secret"));
        assert_eq!(server.check(&signed_frame(&mut late, 10, now - NEW_STREAM_MAX_AGE_TICKS), now), Verdict::Accepted);
        let mut wrong = Signing::new(SigningKey::from_passphrase("guess"));
        assert_eq!(server.check(&signed_frame(&mut wrong, 5, now + 10), now), Verdict::BadSignature);
        // A flipped signature byte (the CRC does not cover the signature).
        let MAVLinkMessageRaw::V2(mut tampered) = signed_frame(&mut client, 3, now + 20) else { unreachable!() };
        tampered.signature_value_mut()[0] ^= 1;
        assert_eq!(server.check(&MAVLinkMessageRaw::V2(tampered), now), Verdict::BadSignature);
        let mut unsigned = MAVLinkV2MessageRaw::new();
        let msg = MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA { target_system: 1, target_component: 1 });
        unsigned.serialize_message(MavHeader::default(), &msg);
        assert_eq!(server.check(&MAVLinkMessageRaw::V2(unsigned), now), Verdict::Unsigned);
    }
}
