//! Bus settings: the iceoryx2 prefix that isolates one bwim instance (or one test) from every
//! other, and the quality of service of each service.
//!
//! QoS is a property of a service that every process opening it must agree on (iceoryx2
//! refuses an open whose overflow setting differs, and treats sizes as minimum requirements),
//! so all bwim processes take it from the same [`BusConfig`]; the defaults are in one place,
//! [`BusConfig::default`].

use core::time::Duration;

use iceoryx2::prelude::{FileName, SemanticString};

use crate::error::BusError;

/// How long a stage waits for a full reader when it sends a sample that reader must not miss
/// (an end of stream, a gap marker; [`crate::BusPublisher::patiently`]).
pub const MARKER_SEND_TIMEOUT: Duration = Duration::from_secs(60);

/// What a publisher does when a subscriber's buffer is full.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Overflow {
    /// iceoryx2 "safe overflow": the subscriber's oldest sample is replaced; the publisher
    /// never waits. Loses data under overload, never stalls.
    DropOldest,
    /// No overflow: the publisher waits (retries) for at most `timeout` for a full subscriber,
    /// then gives up on that subscriber for this sample; `send` returns the number of
    /// subscribers reached, so a count lower than expected means a loss. Flow control for
    /// replay at full speed; a dead subscriber (SIGKILL) costs at most `timeout` per send,
    /// never an unbounded block.
    Backpressure {
        /// Longest time one `send` waits for a full subscriber.
        timeout: Duration,
    },
}

/// Quality of service of one publish-subscribe service (and its paired event service).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Qos {
    /// Samples a late subscriber receives on connecting (the publisher keeps this many).
    pub history_size: usize,
    /// Samples each subscriber's buffer holds.
    pub subscriber_buffer: usize,
    /// Samples a subscriber may hold (borrow) at once.
    pub subscriber_max_borrowed: usize,
    /// Publishers allowed at once (> 1 lets a restarted publisher overlap the old one).
    pub max_publishers: usize,
    /// Subscribers allowed at once.
    pub max_subscribers: usize,
    /// Nodes (processes or threads with their own node) that may open the service.
    pub max_nodes: usize,
    /// Behaviour on a full subscriber buffer.
    pub overflow: Overflow,
}

/// Settings of the whole bus.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BusConfig {
    /// iceoryx2 `global.prefix`: every file iceoryx2 creates (in /dev/shm and its root path)
    /// starts with it, and only processes with the same prefix see each other. ASCII letters,
    /// digits, `_`, `-`, `.`; keep it short.
    pub prefix: String,
    /// QoS of **raw**.
    pub raw: Qos,
    /// QoS of **event**.
    pub event: Qos,
    /// QoS of **axles**.
    pub axles: Qos,
    /// QoS of **vehicle**.
    pub vehicle: Qos,
    /// Initial maximum number of f32 values in one raw block (the publisher's shared memory
    /// grows by powers of two beyond it).
    pub raw_initial_values: usize,
    /// Initial maximum number of f32 values in one event window (grows likewise; the filter
    /// stage raises it to the longest window its site's detector can close, so that its
    /// shared memory never grows in a run).
    pub event_initial_values: usize,
}

impl Default for BusConfig {
    fn default() -> Self {
        let bp = |ms| Overflow::Backpressure { timeout: Duration::from_millis(ms) };
        Self {
            prefix: "bwim_".into(),
            // 500 blocks/s: a 1 s buffer per subscriber; consumers: filter, recorder, monitor.
            raw: Qos {
                history_size: 0,
                subscriber_buffer: 512,
                subscriber_max_borrowed: 2,
                max_publishers: 2,
                max_subscribers: 4,
                max_nodes: 8,
                overflow: bp(500),
            },
            // Events are rare (≤ a few per second) and large; weigh holds some while it waits
            // for their axles. The history, as deep as a reader's buffer, gives a reader
            // restarted after a crash every event its predecessor had queued (when the source
            // can wait, the filter then waits for the new reader; live, events are sparse).
            // Live, a reader's buffer is the slack: when it is full the filter waits only
            // 50 ms for it (then the event is not delivered to that reader, counted, and
            // reported downstream as a gap), so a slow identify or weigh never paces the
            // filter, which would back the raw stream up into acquisition.
            event: Qos {
                history_size: 32,
                subscriber_buffer: 32,
                subscriber_max_borrowed: 8,
                max_publishers: 2,
                max_subscribers: 4,
                max_nodes: 8,
                overflow: bp(50),
            },
            axles: Qos {
                history_size: 64,
                subscriber_buffer: 128,
                subscriber_max_borrowed: 8,
                max_publishers: 2,
                max_subscribers: 4,
                max_nodes: 8,
                overflow: bp(1000),
            },
            vehicle: Qos {
                history_size: 16,
                subscriber_buffer: 256,
                subscriber_max_borrowed: 4,
                max_publishers: 2,
                max_subscribers: 8,
                max_nodes: 12,
                overflow: bp(1000),
            },
            // 16 channels × 32 samples.
            raw_initial_values: 512,
            // 16 channels × 4096 samples (4 s at 1 kHz).
            event_initial_values: 16 * 4096,
        }
    }
}

impl BusConfig {
    /// The default settings with another prefix.
    pub fn with_prefix(prefix: impl Into<String>) -> Self {
        Self { prefix: prefix.into(), ..Self::default() }
    }

    /// These settings with every back-pressured service's send timeout set to `timeout` (a
    /// `DropOldest` service is left as it is). For sources that can wait, like a file.
    pub fn with_send_timeout(mut self, timeout: Duration) -> Self {
        for q in [&mut self.raw, &mut self.event, &mut self.axles, &mut self.vehicle] {
            if let Overflow::Backpressure { .. } = q.overflow {
                q.overflow = Overflow::Backpressure { timeout };
            }
        }
        self
    }

    /// The iceoryx2 configuration: the global defaults with `global.prefix` set.
    pub fn iceoryx_config(&self) -> Result<iceoryx2::config::Config, BusError> {
        let ok = !self.prefix.is_empty()
            && self.prefix.len() <= 32
            && self.prefix.bytes().all(|b| b.is_ascii_alphanumeric() || b"_-.".contains(&b));
        if !ok {
            return Err(BusError::Config {
                field: "prefix",
                reason: format!(
                    "{:?}: 1 to 32 characters of ASCII letters, digits, '_', '-', '.'",
                    self.prefix
                ),
            });
        }
        let prefix = FileName::new(self.prefix.as_bytes()).map_err(|e| BusError::Config {
            field: "prefix",
            reason: format!("{:?} is not a valid file name ({e:?})", self.prefix),
        })?;
        let mut config = iceoryx2::config::Config::global_config().clone();
        config.global.prefix = prefix;
        Ok(config)
    }

    /// Creates a node with this configuration (`name` shows in iceoryx2's node listing).
    ///
    /// Creating a node also removes the resources of dead nodes of the same prefix (iceoryx2's
    /// `cleanup_dead_nodes_on_creation`), so a restarted pipeline recovers after a crash.
    pub fn node<S: iceoryx2::service::Service>(
        &self,
        name: &str,
    ) -> Result<iceoryx2::node::Node<S>, BusError> {
        let config = self.iceoryx_config()?;
        let node_name = iceoryx2::prelude::NodeName::new(name)
            .map_err(|e| BusError::iox("name node", name, e))?;
        iceoryx2::prelude::NodeBuilder::new()
            .name(&node_name)
            .config(&config)
            .create::<S>()
            .map_err(|e| BusError::iox("create node", name, e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn send_timeout_is_set_on_every_back_pressured_service() {
        let mut c = BusConfig::with_prefix("x_");
        c.vehicle.overflow = Overflow::DropOldest;
        let c = c.with_send_timeout(Duration::from_secs(7));
        let bp = Overflow::Backpressure { timeout: Duration::from_secs(7) };
        assert_eq!((c.raw.overflow, c.event.overflow, c.axles.overflow), (bp, bp, bp));
        assert_eq!(c.vehicle.overflow, Overflow::DropOldest);
    }
}
