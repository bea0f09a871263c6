//! The Zenoh side: one peer session per bridge, key expressions per prefix.
//!
//! Peer mode, no multicast or gossip scouting (a bridge talks only to the endpoints it is
//! given), Zenoh's low-latency unicast transport over TCP ([`Transport::for_endpoints`]),
//! express (unbatched) real-time priority publishers that drop rather than block when the
//! link is congested: a late sample is worth nothing to a 1 kHz loop.

use std::time::Duration;

use zenoh::qos::{CongestionControl, Priority};
use zenoh::Wait;

/// The Zenoh endpoints of a bridge, as Zenoh writes them (`tcp/127.0.0.1:7447`).
#[derive(Clone, Debug, Default)]
pub struct Endpoints {
    pub listen: Vec<String>,
    pub connect: Vec<String>,
}

/// Key expressions of a prefix. Samples go under the wire's ABI (`armhil/v2/<prefix>/...`),
/// so that bridges of two wire versions never exchange samples; presence goes under an
/// unversioned key, so that such a pair can tell each other so.
pub struct Keys {
    pub state: String,
    pub torque: String,
    pub presence_of_plant: String,
    pub presence_of_controller: String,
}

impl Keys {
    pub fn new(prefix: &str) -> Self {
        let abi = armhil::wire::ABI_VERSION;
        Keys {
            state: format!("armhil/v{abi}/{prefix}/state"),
            torque: format!("armhil/v{abi}/{prefix}/torque"),
            presence_of_plant: format!("armhil/{prefix}/presence/plant"),
            presence_of_controller: format!("armhil/{prefix}/presence/controller"),
        }
    }
}

/// Which of Zenoh's unicast transports a session asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Transport {
    /// Zenoh's low-latency transport (`transport/unicast/lowlatency`, which needs QoS off):
    /// a put writes the link from the putting thread instead of handing the sample to Zenoh's
    /// tx thread, one thread wake-up less per sample each way (about 25 µs less round trip
    /// through two bridges on this project's machine; docs/remote-controllers.md). No
    /// fragmentation (a sample is far below the 64 KiB batch) and no priorities (a bridge
    /// sends only samples and presence). A far bridge without it (an older build) leaves the
    /// pair on the standard transport, without QoS.
    LowLatency,
    /// Zenoh's default transport (QoS on, a tx thread per link, sequence numbers).
    Standard,
}

impl Transport {
    /// Its name, as the bridge's start-up line and the bench's roles write it.
    pub fn name(self) -> &'static str {
        match self {
            Transport::LowLatency => "low-latency",
            Transport::Standard => "standard",
        }
    }

    /// The bridges' transport: low-latency when every endpoint is TCP, standard otherwise.
    /// The low-latency transport has no sequence numbers and relies on the link's order:
    /// over UDP with jitter (datagrams reordered: the bench's emulator, 100 ± 20 µs each
    /// way) one direction's samples never arrived at all, while the standard transport
    /// carries the same link.
    pub fn for_endpoints(endpoints: &Endpoints) -> Transport {
        let all_tcp = endpoints
            .listen
            .iter()
            .chain(&endpoints.connect)
            .all(|e| e.starts_with("tcp/"));
        if all_tcp {
            Transport::LowLatency
        } else {
            Transport::Standard
        }
    }
}

/// Why the Zenoh session could not start.
#[derive(Debug)]
pub struct LinkError(pub String);

impl std::fmt::Display for LinkError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

fn json_list(items: &[String]) -> String {
    let quoted: Vec<String> = items.iter().map(|s| format!("{s:?}")).collect();
    format!("[{}]", quoted.join(","))
}

/// The session's configuration: peer mode on exactly these endpoints, over `transport`. A
/// connect endpoint that is not up yet, or that goes away, is retried every 100 ms to 500 ms
/// for ever (the run resumes when the far bridge comes back); a listen endpoint that cannot
/// be bound is an error at start.
pub fn config(endpoints: &Endpoints, transport: Transport) -> Result<zenoh::Config, LinkError> {
    let mut config = zenoh::Config::default();
    let low_latency = transport == Transport::LowLatency;
    let settings = [
        ("mode", "\"peer\"".to_string()),
        ("listen/endpoints", json_list(&endpoints.listen)),
        ("connect/endpoints", json_list(&endpoints.connect)),
        ("connect/timeout_ms", "-1".to_string()),
        ("connect/exit_on_failure", "false".to_string()),
        (
            "connect/retry",
            r#"{ "period_init_ms": 100, "period_max_ms": 500, "period_increase_factor": 1.5 }"#
                .to_string(),
        ),
        ("listen/exit_on_failure", "true".to_string()),
        ("scouting/multicast/enabled", "false".to_string()),
        ("scouting/gossip/enabled", "false".to_string()),
        (
            "open/return_conditions/connect_scouted",
            "false".to_string(),
        ),
        ("transport/unicast/lowlatency", low_latency.to_string()),
        ("transport/unicast/qos/enabled", (!low_latency).to_string()),
    ];
    for (key, value) in settings {
        config.insert_json5(key, &value).map_err(|e| {
            LinkError(format!(
                "bad Zenoh setting {key} = {value}: {e} (is every endpoint written as Zenoh writes it, e.g. tcp/127.0.0.1:7447?)"
            ))
        })?;
    }
    Ok(config)
}

/// Opens the session.
pub fn open(endpoints: &Endpoints, transport: Transport) -> Result<zenoh::Session, LinkError> {
    let config = config(endpoints, transport)?;
    zenoh::open(config).wait().map_err(|e| {
        LinkError(format!(
            "cannot open the Zenoh session on {endpoints:?}: {e}"
        ))
    })
}

/// A publisher for samples: express, real-time priority, dropped under congestion.
pub fn sample_publisher(
    session: &zenoh::Session,
    key: &str,
) -> Result<zenoh::pubsub::Publisher<'static>, LinkError> {
    session
        .declare_publisher(key.to_string())
        .congestion_control(CongestionControl::Drop)
        .priority(Priority::RealTime)
        .express(true)
        .wait()
        .map_err(|e| LinkError(format!("cannot declare a Zenoh publisher on {key}: {e}")))
}

/// Samples arriving on `key`, queued for the thread that takes them.
pub type SampleQueue =
    zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>;

/// Subscribes to `key`.
pub fn subscribe(session: &zenoh::Session, key: &str) -> Result<SampleQueue, LinkError> {
    session
        .declare_subscriber(key.to_string())
        .wait()
        .map_err(|e| LinkError(format!("cannot subscribe to {key}: {e}")))
}

/// The next sample of `queue` within `timeout`, if any (None also once the session closed).
pub fn next(queue: &SampleQueue, timeout: Duration) -> Option<zenoh::sample::Sample> {
    queue.recv_timeout(timeout).ok().flatten()
}

/// How many Zenoh peers (the far bridge) the session is connected to.
pub fn peer_count(session: &zenoh::Session) -> usize {
    session.info().peers_zid().wait().count()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setting(config: &zenoh::Config, key: &str) -> String {
        config.get_json(key).unwrap()
    }

    #[test]
    fn tcp_links_take_the_low_latency_transport_and_any_udp_link_the_standard_one() {
        let endpoints = |listen: &[&str], connect: &[&str]| Endpoints {
            listen: listen.iter().map(|s| s.to_string()).collect(),
            connect: connect.iter().map(|s| s.to_string()).collect(),
        };
        let tcp = endpoints(&["tcp/0.0.0.0:7447"], &["tcp/10.0.0.2:7447"]);
        assert_eq!(Transport::for_endpoints(&tcp), Transport::LowLatency);
        let udp = endpoints(&["udp/0.0.0.0:7447"], &[]);
        assert_eq!(Transport::for_endpoints(&udp), Transport::Standard);
        let mixed = endpoints(&["tcp/0.0.0.0:7447"], &["udp/10.0.0.2:7447"]);
        assert_eq!(Transport::for_endpoints(&mixed), Transport::Standard);
    }

    #[test]
    fn the_low_latency_transport_turns_qos_off_and_the_standard_one_keeps_zenohs_defaults() {
        let endpoints = Endpoints {
            listen: vec!["tcp/127.0.0.1:7447".into()],
            connect: vec![],
        };
        let low = config(&endpoints, Transport::LowLatency).unwrap();
        assert_eq!(setting(&low, "transport/unicast/lowlatency"), "true");
        assert_eq!(setting(&low, "transport/unicast/qos/enabled"), "false");
        let standard = config(&endpoints, Transport::Standard).unwrap();
        let default = zenoh::Config::default();
        for key in [
            "transport/unicast/lowlatency",
            "transport/unicast/qos/enabled",
        ] {
            assert_eq!(setting(&standard, key), setting(&default, key), "{key}");
        }
        assert_eq!(setting(&standard, "transport/unicast/lowlatency"), "false");
    }
}
