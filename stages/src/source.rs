//! Publishing a sample stream on **raw**: what acquire and replay share.
//!
//! [`RawSource`] numbers the blocks (`sequence` from 0), keeps `first_sample`, stamps the
//! trace (acquire `in` = the block's last sample was available, `out` = just before the send),
//! draws an `epoch` that differs at each start, and writes the end-of-stream marker (an empty
//! block). Blocks are loaned from shared memory and written in place ([`RawSource::send_with`])
//! or copied once from the caller's slice ([`RawSource::send_copy`], e.g. from a memory-mapped
//! recording): no intermediate buffer.
//!
//! Startup: subscribers created before this publisher connect on their next receive; the
//! source wakes them with a notification and waits `connect_grace` before the first block, so
//! that at full speed the first blocks are not sent before they listen (iceoryx2 delivers to an
//! unconnected subscriber only until its buffer is full).
//!
//! Raw log: with [`RawSource::set_raw_log`], every block sent (not the end-of-stream marker)
//! is also appended to the on-disk raw log ([`crate::raw_log::RawLogTap`]), after its send.
//!
//! Signals: [`RawSource::pause`] sleeps with the node (iceoryx2 then handles SIGINT/SIGTERM)
//! and reports a termination request, so sources exit cleanly.

use core::time::Duration;

use bwim_bus::iceoryx2::node::{Node, NodeWaitFailure};
use bwim_bus::iceoryx2::service::Service;
use bwim_bus::services::{self, RawChannel};
use bwim_bus::{BusConfig, BusError, BusPublisher, RawHeader, Stage, clock};

use crate::pacing::Pacer;
use crate::raw_log::RawLogTap;

/// What a source did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SourceReport {
    /// Blocks sent (without the end-of-stream marker).
    pub blocks: u64,
    /// Frames (samples per channel) sent.
    pub samples: u64,
    /// Sends that reached no subscriber or failed (backpressure timeout, no consumer).
    pub undelivered: u64,
    /// The longest one send took, waiting for a full reader included (a live source that
    /// was never held back shows well under a millisecond; the raw timeout is 500 ms).
    pub longest_send: std::time::Duration,
    /// The end-of-stream marker was sent.
    pub end_of_stream: bool,
    /// Stopped by a signal.
    pub terminated: bool,
}

/// A raw-stream publisher.
pub struct RawSource<S: Service> {
    node: Node<S>,
    channel: RawChannel<S>,
    publisher: BusPublisher<S, [f32], RawHeader>,
    stream_id: u32,
    epoch: u32,
    channels: u32,
    fs: f64,
    sequence: u64,
    next_sample: u64,
    wall0_ns: u64,
    report: SourceReport,
    tap: Option<RawLogTap>,
}

/// What a [`RawSource`] publishes.
#[derive(Debug, Clone)]
pub struct SourceSpec {
    /// iceoryx2 node name.
    pub node_name: String,
    /// Stream id in the raw headers.
    pub stream_id: u32,
    /// Channels per frame.
    pub channels: usize,
    /// Sample rate (Hz).
    pub fs: f64,
    /// Stream index of the first sample sent.
    pub first_sample: u64,
    /// Wall-clock time of stream sample 0 (ns since the Unix epoch; 0 = unknown).
    pub wall0_ns: u64,
    /// Wait after waking the subscribers, before the first block.
    pub connect_grace: Duration,
}

impl<S: Service> RawSource<S> {
    /// A source on the bus of `bus`.
    pub fn new(bus: &BusConfig, spec: &SourceSpec) -> Result<Self, BusError> {
        let node = bus.node::<S>(&spec.node_name)?;
        let channel = services::raw(&node, bus)?;
        let publisher = channel.publisher()?;
        publisher.update_connections()?;
        let epoch = (clock::monotonic_ns() as u32) ^ std::process::id().rotate_left(16);
        let mut src = RawSource {
            node,
            channel,
            publisher,
            stream_id: spec.stream_id,
            epoch,
            channels: spec.channels as u32,
            fs: spec.fs,
            sequence: 0,
            next_sample: spec.first_sample,
            wall0_ns: spec.wall0_ns,
            report: SourceReport::default(),
            tap: None,
        };
        // Installs iceoryx2's signal handling, wakes the subscribers so that they connect.
        if !src.pause(Duration::ZERO) {
            return Ok(src);
        }
        src.publisher.notify()?;
        src.pause(spec.connect_grace);
        Ok(src)
    }

    /// The node (e.g. for more ports).
    pub fn node(&self) -> &Node<S> {
        &self.node
    }

    /// Index of the next sample.
    pub fn next_sample(&self) -> u64 {
        self.next_sample
    }

    /// What was sent so far.
    pub fn report(&self) -> &SourceReport {
        &self.report
    }

    /// Appends every block sent from now on to `tap`'s raw log.
    pub fn set_raw_log(&mut self, tap: RawLogTap) {
        self.tap = Some(tap);
    }

    /// The raw log, if one is attached.
    pub fn raw_log(&self) -> Option<&RawLogTap> {
        self.tap.as_ref()
    }

    /// Detaches the raw log and closes it (syncing as its policy says, logging what it wrote);
    /// its statistics, if one was attached.
    pub fn close_raw_log(&mut self) -> Option<crate::raw_log::TapStats> {
        self.tap.take().map(RawLogTap::close)
    }

    /// Ends the stream: the end-of-stream marker unless the run was terminated or it was
    /// sent already, then the raw log is closed. Returns the report.
    pub fn finish(&mut self) -> Result<SourceReport, BusError> {
        if !self.report.terminated && !self.report.end_of_stream {
            self.end_of_stream()?;
        }
        self.close_raw_log();
        Ok(self.report.clone())
    }

    /// Moves the stream forward to sample `sample` without sending the samples before it (a
    /// hole in a replayed log): the next block starts there, and consumers see the jump in
    /// `first_sample` as a gap. Never moves backwards.
    pub fn skip_to(&mut self, sample: u64) {
        self.next_sample = self.next_sample.max(sample);
    }

    /// Sleeps `d` (handling signals); false once a termination (SIGINT/SIGTERM) was requested.
    pub fn pause(&mut self, d: Duration) -> bool {
        if bwim_bus::termination_requested() {
            self.report.terminated = true;
            return false;
        }
        let mut r = self.node.wait(d);
        if matches!(r, Err(NodeWaitFailure::Interrupt)) {
            r = self.node.wait(Duration::ZERO);
        }
        match r {
            Err(NodeWaitFailure::TerminationRequest) => {
                bwim_bus::request_termination();
                self.report.terminated = true;
                false
            }
            _ => true,
        }
    }

    fn header(&self, frames: usize) -> RawHeader {
        let wall = if self.wall0_ns == 0 {
            0
        } else {
            self.wall0_ns + (self.next_sample as f64 / self.fs * 1e9) as u64
        };
        RawHeader {
            stream_id: self.stream_id,
            channels: self.channels,
            sequence: self.sequence,
            first_sample: self.next_sample,
            samples: frames as u32,
            epoch: self.epoch,
            sample_rate_hz: self.fs,
            first_sample_wall_ns: wall,
            ..RawHeader::default()
        }
    }

    fn sent(&mut self, frames: usize, result: Result<usize, BusError>) {
        match result {
            Ok(n) if n > 0 => {}
            Ok(_) => self.report.undelivered += 1,
            Err(e) => {
                self.report.undelivered += 1;
                if self.report.undelivered.is_power_of_two() {
                    crate::log_warn!(
                        "raw block {} not delivered ({} so far): {e}",
                        self.sequence,
                        self.report.undelivered
                    );
                }
            }
        }
        self.report.longest_send = self.publisher.longest_send();
        self.sequence += 1;
        self.next_sample += frames as u64;
        if frames > 0 {
            self.report.blocks += 1;
            self.report.samples += frames as u64;
        }
    }

    /// Sends a block of `frames` frames that `fill` writes in place (interleaved, µε). With
    /// `pace`, the loaned block waits, once written, until the pacer says its last sample is
    /// due. `available_ns` is when its last sample was available (`None`: now, after `fill`
    /// and the wait). A `fill` error is returned and nothing is sent; a send that reaches no
    /// subscriber is counted in [`SourceReport::undelivered`].
    pub fn send_with<E: From<BusError>>(
        &mut self,
        frames: usize,
        pace: Option<&Pacer>,
        available_ns: Option<u64>,
        fill: impl FnOnce(&mut [f32]) -> Result<(), E>,
    ) -> Result<(), E> {
        let mut header = self.header(frames);
        let len = frames * self.channels as usize;
        let end = self.next_sample + frames as u64;
        let node = &self.node;
        let tap = &mut self.tap;
        let mut filled = false;
        let result = self.publisher.send_in_place(len, |h: &mut RawHeader, buf: &mut [f32]| {
            fill(buf)?;
            filled = true;
            if let Some(w) = pace.and_then(|p| p.wait_before(end)) {
                let _ = node.wait(w);
            }
            let t = clock::monotonic_ns();
            header.last_sample_mono_ns = available_ns.unwrap_or(t);
            header.trace.set_in(Stage::Acquire, header.last_sample_mono_ns);
            header.trace.set_out(Stage::Acquire, t);
            *h = header;
            if let Some(tap) = tap.as_mut() {
                tap.stage(&header, buf);
            }
            Ok::<(), E>(())
        });
        if let Some(tap) = self.tap.as_mut() {
            tap.commit();
        }
        match result {
            Ok(n) => {
                self.sent(frames, Ok(n));
                Ok(())
            }
            // Written, but the send failed (e.g. backpressure timeout): counted, not fatal.
            Err(_) if filled => {
                self.sent(frames, Ok(0));
                Ok(())
            }
            Err(e) => Err(e),
        }
    }

    /// Sends a copy of `values` (interleaved, a whole number of frames) loaned and written
    /// directly into shared memory, after waiting for `pace`; `available_ns` as in
    /// [`RawSource::send_with`].
    pub fn send_copy(&mut self, values: &[f32], pace: Option<&Pacer>, available_ns: Option<u64>) {
        let frames = values.len() / self.channels.max(1) as usize;
        if let Some(w) = pace.and_then(|p| p.wait_before(self.next_sample + frames as u64)) {
            let _ = self.node.wait(w);
        }
        let mut header = self.header(frames);
        let t = clock::monotonic_ns();
        header.last_sample_mono_ns = available_ns.unwrap_or(t);
        header.trace.set_in(Stage::Acquire, header.last_sample_mono_ns);
        header.trace.set_out(Stage::Acquire, t);
        let values = &values[..frames * self.channels as usize];
        let r = self.publisher.send_slice(&header, values);
        if let Some(tap) = self.tap.as_mut() {
            tap.append(&header, values);
        }
        self.sent(frames, r);
    }

    /// Sends the end-of-stream marker (an empty block).
    pub fn end_of_stream(&mut self) -> Result<(), BusError> {
        let mut header = self.header(0);
        let t = clock::monotonic_ns();
        header.last_sample_mono_ns = t;
        header.trace.set_in(Stage::Acquire, t);
        header.trace.set_out(Stage::Acquire, t);
        let r = self.publisher.send_slice(&header, &[]);
        self.report.end_of_stream = r.is_ok();
        self.sent(0, r);
        Ok(())
    }

    /// Waits (after the end of stream) until no subscriber of raw remains, at most `max`
    /// ([`crate::linger`]).
    pub fn linger(&self, max: Duration) -> bool {
        self.linger_unless(max, || false)
    }

    /// [`RawSource::linger`] that also gives up as soon as `abort()` is true
    /// ([`crate::linger::linger_serving`]).
    pub fn linger_unless(&self, max: Duration, abort: impl Fn() -> bool) -> bool {
        let readers = || self.channel.subscriber_count();
        crate::linger::linger_serving(&self.node, readers, || {}, abort, max)
    }
}
