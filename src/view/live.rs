//! `--live`: the Foxglove WebSocket server (the `foxglove` SDK's, on its own tokio threads)
//! streaming a run's topics while it goes, decimated to what a browser keeps up with. Each
//! client has its own bounded queue in the server; a slow client loses its oldest messages,
//! never slows the sender (the recorder thread, itself off the 1 kHz loop).

use std::net::SocketAddr;
use std::sync::Arc;

use foxglove::{Context, WebSocketServerHandle};

use super::channels::Channels;
use super::Stream;

/// Where `--live` listens when given no address.
pub const DEFAULT_LIVE_ADDR: &str = "127.0.0.1:8765";

/// What `--live` streams.
#[derive(Clone, Debug, PartialEq)]
pub struct LiveOptions {
    pub addr: SocketAddr,
    /// Joint states, reference and timing per second (every miss and fault event is sent).
    pub state_hz: f64,
    /// Link transforms per second.
    pub tf_hz: f64,
    /// Messages queued per client before its oldest are dropped.
    pub backlog: usize,
}

impl LiveOptions {
    pub fn new(addr: SocketAddr) -> Self {
        LiveOptions {
            addr,
            state_hz: 100.0,
            tf_hz: 30.0,
            backlog: 1024,
        }
    }
}

/// A started live server.
pub struct LiveServer {
    context: Arc<Context>,
    handle: WebSocketServerHandle,
    options: LiveOptions,
}

/// Republish the scene and the URDF this often on the live view (a client that connects
/// later gets them within this time), s.
const STATIC_EVERY_S: f64 = 1.0;

impl LiveServer {
    /// Binds `options.addr` and starts serving (call before the real-time settings: the
    /// server's threads must not inherit the plant's CPU and priority).
    pub fn start(options: LiveOptions) -> Result<Self, String> {
        let context = Context::new();
        let handle = context
            .websocket_server()
            .name("armhil")
            .bind(options.addr.ip().to_string(), options.addr.port())
            .message_backlog_size(options.backlog)
            .start_blocking()
            .map_err(|e| {
                format!(
                    "--live {}: cannot start the Foxglove server: {e}",
                    options.addr
                )
            })?;
        Ok(LiveServer {
            context,
            handle,
            options,
        })
    }

    /// The port it listens on (the one asked for, or the one the system chose for port 0).
    pub fn port(&self) -> u16 {
        self.handle.port()
    }

    pub fn address(&self) -> SocketAddr {
        SocketAddr::new(self.options.addr.ip(), self.port())
    }

    pub(super) fn context(&self) -> &Arc<Context> {
        &self.context
    }

    pub(super) fn stream_settings(&self, period_s: f64, channels: Channels) -> Stream {
        let every = |hz: f64| ((1.0 / (hz * period_s)).round() as u64).max(1);
        Stream {
            channels,
            state_every: every(self.options.state_hz),
            tf_every: every(self.options.tf_hz),
            static_every: every(1.0 / STATIC_EVERY_S),
        }
    }

    /// Stops serving; connected clients are dropped.
    pub fn stop(self) {
        drop(self.handle.stop());
    }
}
