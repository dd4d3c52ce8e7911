//! The Zenoh side of cranetwin: key expressions and the embedded session
//! configuration. The keys are part of the public interface (documented in
//! `docs/api.md`); change them only with a version bump.
//!
//! The configuration is plain JSON so that this crate needs no Zenoh
//! dependency: each binary hands it to `zenoh::Config::from_json5`.

use serde_json::{json, Value};

/// Root of every key cranetwin publishes or serves.
pub const ROOT: &str = "cranetwin";

/// Where the service listens for Zenoh peers by default.
pub const DEFAULT_LISTEN: &str = "tcp/127.0.0.1:7447";

/// `cranetwin/<vessel>/<twin>/state`: a twin's state at the telemetry rate.
pub fn state_key(vessel: &str, twin: &str) -> String {
    format!("{ROOT}/{vessel}/{twin}/state")
}

/// `cranetwin/<vessel>/<twin>/events`: run started, finished, faulted.
pub fn events_key(vessel: &str, twin: &str) -> String {
    format!("{ROOT}/{vessel}/{twin}/events")
}

/// `cranetwin/<vessel>/<twin>/status`: the queryable a twin answers with its
/// status document (the body of `GET /api/v1/twins/{id}`).
pub fn status_key(vessel: &str, twin: &str) -> String {
    format!("{ROOT}/{vessel}/{twin}/status")
}

/// `vessels/<vessel>/motion`: the default key of a vessel's motion feed
/// (what `motion-feed` publishes on; a twin's feed may name any key).
pub fn default_feed_key(vessel: &str) -> String {
    format!("vessels/{vessel}/motion")
}

/// A key chunk as Zenoh accepts it: non-empty, no `/`, no wildcard or
/// reserved characters (`* $ ? #`). Vessel names and twin ids are chunks.
pub fn is_key_chunk(s: &str) -> bool {
    !s.is_empty()
        && s.len() <= 128
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.')
}

/// A peer-mode configuration that stays on the given endpoints: multicast
/// and gossip scouting off (no UDP to 224.0.0.224, no discovery of peers
/// nobody named), listening only where told, connecting only where told.
pub fn peer_config(listen: &[String], connect: &[String]) -> Value {
    json!({
        "mode": "peer",
        "listen": { "endpoints": listen },
        "connect": { "endpoints": connect },
        "scouting": {
            "multicast": { "enabled": false },
            "gossip": { "enabled": false }
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_follow_the_documented_layout() {
        assert_eq!(
            state_key("mv-atlas", "crane-1"),
            "cranetwin/mv-atlas/crane-1/state"
        );
        assert_eq!(events_key("v", "t"), "cranetwin/v/t/events");
        assert_eq!(status_key("v", "t"), "cranetwin/v/t/status");
        assert_eq!(default_feed_key("v"), "vessels/v/motion");
        assert!(is_key_chunk("mv-atlas_2.b"));
        for bad in ["", "a/b", "a*", "$x", "a?b", "a#b", "a b"] {
            assert!(!is_key_chunk(bad), "{bad}");
        }
    }

    #[test]
    fn default_config_never_scouts() {
        let c = peer_config(&[DEFAULT_LISTEN.into()], &[]);
        assert_eq!(c["scouting"]["multicast"]["enabled"], false);
        assert_eq!(c["listen"]["endpoints"][0], "tcp/127.0.0.1:7447");
    }
}
