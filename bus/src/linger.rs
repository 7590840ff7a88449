//! Staying alive after the end of stream until the readers are done.
//!
//! A publisher's samples live in its shared-memory segment: if it exits before a subscriber
//! has mapped that segment (iceoryx2 maps it at the first receive, and again when the segment
//! grows), the subscriber loses the samples ("lost chunk"). A stage (or source) that has sent
//! the end of stream therefore keeps its ports until no subscriber of its output remains (each
//! downstream stage leaves after handling the end of stream), at most `max`, or until a
//! termination is requested. The wait is a few sleeps of the node (signals handled), only at
//! the end of a stream. Every process that publishes on the bus owes its readers this wait
//! (`bus/CONTRACT.md`, "End of stream"), a plugged-in stage as much as ours.

use core::time::Duration;

use iceoryx2::node::{Node, NodeWaitFailure};
use iceoryx2::service::Service;

/// Default longest linger: an hour, i.e. until the readers are gone or a signal comes (a
/// slow identification can take long over a backlog of events; leaving earlier could lose
/// them).
pub const DEFAULT_LINGER: Duration = Duration::from_secs(3600);

/// Waits until `subscribers()` is 0, `max` has passed or a termination was requested.
/// Returns whether the readers were gone.
pub fn linger<S: Service>(node: &Node<S>, subscribers: impl Fn() -> usize, max: Duration) -> bool {
    linger_serving(node, subscribers, || {}, || false, max)
}

/// What a stage does after its end of stream: [`linger_serving`] its readers for up to
/// [`DEFAULT_LINGER`], serving history to restarted ones, with nothing to abort it but a
/// termination.
pub fn linger_after_end<S: Service>(
    node: &Node<S>,
    subscribers: impl Fn() -> usize,
    serve: impl Fn(),
) -> bool {
    linger_serving(node, subscribers, serve, || false, DEFAULT_LINGER)
}

/// [`linger`], calling `serve` every 100 ms (a reader restarted after a crash then gets the
/// service's history: iceoryx2 delivers it on the publisher's `update_connections`, which
/// `serve` calls, then notifies), and giving up as soon as `abort()` is true (a thread of an
/// in-process pipeline whose other threads were told to stop: its readers may never leave).
pub fn linger_serving<S: Service>(
    node: &Node<S>,
    subscribers: impl Fn() -> usize,
    serve: impl Fn(),
    abort: impl Fn() -> bool,
    max: Duration,
) -> bool {
    let start = std::time::Instant::now();
    let mut served = start;
    loop {
        if abort() {
            return false;
        }
        if subscribers() == 0 {
            return true;
        }
        if served.elapsed() >= Duration::from_millis(100) {
            serve();
            served = std::time::Instant::now();
        }
        if start.elapsed() >= max || crate::termination_requested() {
            return false;
        }
        if let Err(NodeWaitFailure::TerminationRequest) = node.wait(Duration::from_millis(5)) {
            crate::request_termination();
            return false;
        }
    }
}
