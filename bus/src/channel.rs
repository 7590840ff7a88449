//! A bwim channel: one publish-subscribe service paired with an event service of the same
//! name, and the ports that use them.
//!
//! [`BusPublisher`] notifies the event service after every send, so consumers can block on a
//! WaitSet instead of polling; [`BusSubscriber`] owns the subscriber and the listener and can
//! itself be attached to a WaitSet (it exposes the listener's file descriptor).

use core::fmt::Debug;
use core::time::Duration;
use std::sync::{Arc, Mutex, PoisonError};

use iceoryx2::port::BackpressureAction;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::{
    AllocationStrategy, EventId, FileDescriptor, FileDescriptorBased, IceoryxSend, Node,
    ServiceName, SynchronousMultiplexing, ZeroCopySend,
};
use iceoryx2::sample::Sample;
use iceoryx2::service::Service;
use iceoryx2::service::builder::publish_subscribe::Builder;
use iceoryx2::service::port_factory::{PortFactory as _, event, publish_subscribe};

use crate::config::{Overflow, Qos};
use crate::error::BusError;

/// Event id a publisher notifies after each send.
pub const EVENT_SAMPLE_SENT: usize = 1;
/// Event id iceoryx2 emits when a notifier's (publisher's) process is found dead.
pub const EVENT_NOTIFIER_DEAD: usize = 2;
/// Largest event id of the bwim event services.
pub const EVENT_ID_MAX: usize = 15;

/// One pub-sub service and its paired event service.
#[derive(Debug)]
pub struct Channel<S, P, H>
where
    S: Service,
    P: Debug + IceoryxSend + ?Sized + 'static,
    H: Debug + ZeroCopySend + 'static,
{
    name: &'static str,
    pubsub: publish_subscribe::PortFactory<S, P, H>,
    events: event::PortFactory<S>,
    qos: Qos,
    initial_values: usize,
}

fn service_name(name: &str) -> Result<ServiceName, BusError> {
    ServiceName::new(name).map_err(|e| BusError::iox("name service", name, e))
}

fn apply_qos<P, H, S>(b: Builder<P, H, S>, qos: &Qos) -> Builder<P, H, S>
where
    P: Debug + IceoryxSend + ?Sized,
    H: Debug + ZeroCopySend,
    S: Service,
{
    b.history_size(qos.history_size)
        .subscriber_max_buffer_size(qos.subscriber_buffer)
        .subscriber_max_borrowed_samples(qos.subscriber_max_borrowed)
        .max_publishers(qos.max_publishers)
        .max_subscribers(qos.max_subscribers)
        .max_nodes(qos.max_nodes)
        .enable_safe_overflow(matches!(qos.overflow, Overflow::DropOldest))
}

fn open_events<S: Service>(
    node: &Node<S>,
    name: &'static str,
    qos: &Qos,
) -> Result<event::PortFactory<S>, BusError> {
    node.service_builder(&service_name(name)?)
        .event()
        .max_notifiers(qos.max_publishers)
        .max_listeners(qos.max_subscribers)
        .max_nodes(qos.max_nodes)
        .event_id_max_value(EVENT_ID_MAX)
        .notifier_dead_event(EventId::new(EVENT_NOTIFIER_DEAD))
        .open_or_create()
        .map_err(|e| BusError::iox("open event service", name, e))
}

/// Opens (or creates) a channel whose payload is one fixed-size `P`.
pub(crate) fn open_fixed<S, P, H>(
    node: &Node<S>,
    name: &'static str,
    qos: &Qos,
) -> Result<Channel<S, P, H>, BusError>
where
    S: Service,
    P: Debug + ZeroCopySend + 'static,
    H: Debug + ZeroCopySend + 'static,
{
    let builder = node.service_builder(&service_name(name)?).publish_subscribe::<P>();
    let pubsub = apply_qos(builder.user_header::<H>(), qos)
        .open_or_create()
        .map_err(|e| BusError::iox("open publish-subscribe", name, e))?;
    let events = open_events(node, name, qos)?;
    Ok(Channel { name, pubsub, events, qos: *qos, initial_values: 1 })
}

/// Opens (or creates) a channel whose payload is a slice of `T`.
pub(crate) fn open_slice<S, T, H>(
    node: &Node<S>,
    name: &'static str,
    qos: &Qos,
    initial_values: usize,
) -> Result<Channel<S, [T], H>, BusError>
where
    S: Service,
    T: Debug + ZeroCopySend + 'static,
    H: Debug + ZeroCopySend + 'static,
{
    let builder = node.service_builder(&service_name(name)?).publish_subscribe::<[T]>();
    let pubsub = apply_qos(builder.user_header::<H>(), qos)
        .open_or_create()
        .map_err(|e| BusError::iox("open publish-subscribe", name, e))?;
    let events = open_events(node, name, qos)?;
    Ok(Channel { name, pubsub, events, qos: *qos, initial_values: initial_values.max(1) })
}

/// The breaker of one publisher ([`backpressure_handler`]).
#[derive(Debug, Default)]
struct Breaker {
    /// Receivers (iceoryx2 port ids) that stayed full for a whole timeout.
    tripped: Vec<u128>,
    /// During [`BusPublisher::patiently`]: wait this long for every full receiver, tripped
    /// or not.
    patient: Option<Duration>,
    /// The longest one send took (waiting for full receivers included).
    longest_send: Duration,
}

type Tripped = Arc<Mutex<Breaker>>;

/// Back-pressure with a breaker: a full receiver is waited for at most `timeout`; one that
/// stayed full that long is *tripped* and later sends give it up at once (no wait) until a
/// send reaches every receiver again ([`BusPublisher`] then clears the list). So a reader
/// that cannot keep up (or died) costs the publisher one timeout per overload, not one per
/// sample.
fn backpressure_handler(
    timeout: Duration,
    tripped: Tripped,
) -> impl Fn(&iceoryx2::port::BackpressureInfo) -> BackpressureAction + Send + 'static {
    move |info| {
        let mut b = tripped.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some(patient) = b.patient {
            if info.elapsed_time < patient {
                BackpressureAction::Retry
            } else {
                BackpressureAction::DiscardDataAndFail
            }
        } else if b.tripped.contains(&info.receiver_port_id) {
            BackpressureAction::DiscardDataAndFail
        } else if info.elapsed_time < timeout {
            BackpressureAction::Retry
        } else {
            b.tripped.push(info.receiver_port_id);
            BackpressureAction::DiscardDataAndFail
        }
    }
}

impl<S, P, H> Channel<S, P, H>
where
    S: Service,
    P: Debug + IceoryxSend + ?Sized + 'static,
    H: Debug + ZeroCopySend + 'static,
{
    /// The service name (shared by the pub-sub and the event service).
    pub fn name(&self) -> &'static str {
        self.name
    }

    /// The QoS the channel was opened with.
    pub fn qos(&self) -> &Qos {
        &self.qos
    }

    /// Subscribers of the pub-sub service now (every process's; e.g. a stage that forwarded
    /// the end of stream waits until its readers are gone before it drops its publisher).
    pub fn subscriber_count(&self) -> usize {
        self.pubsub.dynamic_config().number_of_subscribers()
    }

    fn notifier(&self) -> Result<Notifier<S>, BusError> {
        self.events
            .notifier_builder()
            .default_event_id(EventId::new(EVENT_SAMPLE_SENT))
            .create()
            .map_err(|e| BusError::iox("create notifier", self.name, e))
    }

    /// A subscriber and its listener. Call [`BusSubscriber::receive`] until `None` whenever the
    /// listener fires (the stage loop does this).
    pub fn subscriber(&self) -> Result<BusSubscriber<S, P, H>, BusError> {
        let subscriber = self
            .pubsub
            .subscriber_builder()
            .create()
            .map_err(|e| BusError::iox("create subscriber", self.name, e))?;
        let listener = self
            .events
            .listener_builder()
            .create()
            .map_err(|e| BusError::iox("create listener", self.name, e))?;
        Ok(BusSubscriber { name: self.name, subscriber, listener, forget_read: false })
    }
}

impl<S, P, H> Channel<S, P, H>
where
    S: Service,
    P: Debug + ZeroCopySend + 'static,
    H: Debug + ZeroCopySend + 'static,
{
    /// A publisher of fixed-size records with its notifier.
    pub fn publisher(&self) -> Result<BusPublisher<S, P, H>, BusError> {
        let mut b = self.pubsub.publisher_builder();
        let tripped = Tripped::default();
        if let Overflow::Backpressure { timeout } = self.qos.overflow {
            b = b.set_backpressure_handler(backpressure_handler(timeout, tripped.clone()));
        }
        let publisher = b.create().map_err(|e| BusError::iox("create publisher", self.name, e))?;
        BusPublisher::new(self.name, publisher, self.notifier()?, tripped)
    }
}

impl<S, T, H> Channel<S, [T], H>
where
    S: Service,
    T: Debug + ZeroCopySend + 'static,
    H: Debug + ZeroCopySend + 'static,
{
    /// A publisher of slices with its notifier; its shared memory starts at the channel's
    /// initial number of values and grows by powers of two.
    pub fn publisher(&self) -> Result<BusPublisher<S, [T], H>, BusError> {
        let mut b = self
            .pubsub
            .publisher_builder()
            .initial_max_slice_len(self.initial_values)
            .allocation_strategy(AllocationStrategy::PowerOfTwo);
        let tripped = Tripped::default();
        if let Overflow::Backpressure { timeout } = self.qos.overflow {
            b = b.set_backpressure_handler(backpressure_handler(timeout, tripped.clone()));
        }
        let publisher = b.create().map_err(|e| BusError::iox("create publisher", self.name, e))?;
        BusPublisher::new(self.name, publisher, self.notifier()?, tripped)
    }
}

/// A publisher that notifies the paired event service after each send.
#[derive(Debug)]
pub struct BusPublisher<S, P, H>
where
    S: Service,
    P: Debug + IceoryxSend + ?Sized + 'static,
    H: Debug + ZeroCopySend + 'static,
{
    name: &'static str,
    publisher: Publisher<S, P, H>,
    notifier: Notifier<S>,
    tripped: Tripped,
    /// Whether a send gives the pages of its slot beyond its payload back to the system
    /// ([`BusPublisher::releasing_unused_pages`]).
    release_tail: bool,
}

impl<S, P, H> BusPublisher<S, P, H>
where
    S: Service,
    P: Debug + IceoryxSend + ?Sized + 'static,
    H: Debug + ZeroCopySend + 'static,
{
    fn new(
        name: &'static str,
        publisher: Publisher<S, P, H>,
        notifier: Notifier<S>,
        tripped: Tripped,
    ) -> Result<Self, BusError> {
        let p = Self { name, publisher, notifier, tripped, release_tail: false };
        p.update_connections()?;
        Ok(p)
    }

    /// After a send: one that reached every receiver re-arms the wait for tripped ones
    /// ([`backpressure_handler`]).
    fn sent<T, E>(&self, started: std::time::Instant, r: Result<T, E>) -> Result<T, E> {
        let took = started.elapsed();
        let mut b = self.breaker();
        b.longest_send = b.longest_send.max(took);
        if r.is_ok() {
            b.tripped.clear();
        }
        r
    }

    /// The longest one send took so far, waiting for full receivers included: how much
    /// back-pressure this publisher felt (a live source wants it far below its timeout).
    pub fn longest_send(&self) -> Duration {
        self.breaker().longest_send
    }

    fn breaker(&self) -> std::sync::MutexGuard<'_, Breaker> {
        self.tripped.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Receivers given up at once by sends, until one reaches them all again (they stayed
    /// full for a whole timeout).
    pub fn tripped_receivers(&self) -> usize {
        self.breaker().tripped.len()
    }

    /// Runs `send` (sends on this publisher) waiting up to `timeout` for every full
    /// receiver, tripped or not, whatever the channel's overflow timeout: for the samples a
    /// reader must not miss, like an end of stream or a gap marker. Without back-pressure
    /// (`DropOldest`) it is just `send(self)`.
    pub fn patiently<R>(&self, timeout: Duration, send: impl FnOnce(&Self) -> R) -> R {
        self.breaker().patient = Some(timeout);
        let r = send(self);
        self.breaker().patient = None;
        r
    }

    /// Connects subscribers that appeared since the last send and delivers history to them.
    pub fn update_connections(&self) -> Result<(), BusError> {
        self.publisher
            .update_connections()
            .map_err(|e| BusError::iox("update connections", self.name, e))
    }

    /// Delivers the history to subscribers that appeared since the last send and wakes them
    /// (a publisher that sends no more, e.g. after its end of stream, serving a restarted
    /// reader). Errors are ignored: the reader then gets no history.
    pub fn serve_history(&self) {
        if self.update_connections().is_ok() {
            let _ = self.notify();
        }
    }

    /// Wakes the listeners of the channel (done by every `send*`).
    pub fn notify(&self) -> Result<(), BusError> {
        self.notifier
            .notify_with_custom_event_id(EventId::new(EVENT_SAMPLE_SENT))
            .map(|_| ())
            .map_err(|e| BusError::iox("notify", self.name, e))
    }

    /// The service name.
    pub fn name(&self) -> &'static str {
        self.name
    }

    /// The iceoryx2 publisher (for what this wrapper does not cover).
    pub fn inner(&self) -> &Publisher<S, P, H> {
        &self.publisher
    }
}

impl<S, P, H> BusPublisher<S, P, H>
where
    S: Service,
    P: Debug + ZeroCopySend + Copy + 'static,
    H: Debug + ZeroCopySend + Default + 'static,
{
    /// Sends a copy of `value`, then notifies; returns the number of subscribers reached.
    pub fn send(&self, value: &P) -> Result<usize, BusError> {
        let sample =
            self.publisher.loan_uninit().map_err(|e| BusError::iox("loan", self.name, e))?;
        let t = std::time::Instant::now();
        let n = self.sent(
            t,
            sample.write_payload(*value).send().map_err(|e| BusError::iox("send", self.name, e)),
        )?;
        self.notify()?;
        Ok(n)
    }
}

/// The system's memory page size (bytes), read once.
#[cfg(target_os = "linux")]
fn page_size() -> usize {
    static PAGE: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    *PAGE.get_or_init(|| {
        // SAFETY: sysconf only reads a system constant.
        let p = unsafe { libc::sysconf(libc::_SC_PAGESIZE) };
        usize::try_from(p).ok().filter(|&p| p.is_power_of_two()).unwrap_or(4096)
    })
}

/// A user header that announces the length of its `[f32]` payload.
pub trait SliceHeader: Debug + ZeroCopySend + Default + Copy + 'static {
    /// Samples per channel.
    fn samples(&self) -> u32;
    /// Channels.
    fn channels(&self) -> u32;
    /// `samples × channels`.
    fn values(&self) -> usize {
        self.samples() as usize * self.channels() as usize
    }
}

fn check_len<H: SliceHeader>(service: &str, header: &H, payload: usize) -> Result<(), BusError> {
    if header.values() == payload {
        Ok(())
    } else {
        Err(BusError::PayloadLength {
            service: service.to_owned(),
            announced: header.values(),
            samples: header.samples(),
            channels: header.channels(),
            payload,
        })
    }
}

impl<S, H> BusPublisher<S, [f32], H>
where
    S: Service,
    H: SliceHeader,
{
    /// Makes every send give back to the system the whole pages of its slot that lie beyond
    /// the values it sends (`madvise(MADV_REMOVE)` on Linux: the shared-memory file's pages
    /// there are freed, in every process that maps them, and read as zeros if touched again).
    ///
    /// For payloads whose length varies widely, like the event windows: a slot of iceoryx2's
    /// pool is sized for the longest payload, and without this its touched pages are those of
    /// the longest payload it ever carried, so resident memory climbs with the rare long ones
    /// and never comes back. With it, a slot holds the pages of its current payload only. The
    /// cost is one system call per send.
    #[must_use]
    pub fn releasing_unused_pages(mut self) -> Self {
        self.release_tail = true;
        self
    }

    /// Frees the whole pages of the loaned slot whose payload starts at `payload` beyond its
    /// first `used` bytes, up to the slot's guaranteed capacity (the publisher's initial
    /// maximum slice length; see [`Self::releasing_unused_pages`]). Best effort: a refusal
    /// leaves them as they are.
    fn release_tail(&self, payload: *mut u8, used: usize) {
        #[cfg(target_os = "linux")]
        if self.release_tail {
            let page = page_size();
            let base = payload as usize;
            let start = (base + used).next_multiple_of(page);
            let slot_bytes = self.publisher.initial_max_slice_len() * size_of::<f32>();
            let end = (base + slot_bytes) / page * page;
            if end > start {
                // SAFETY: [start, end) lies inside the payload capacity of a slot this
                // publisher has just loaned: iceoryx2 loans a slot only once no reader holds
                // it, its payload holds at least `slot_bytes` (the initial maximum slice
                // length; slots only grow), and no reference to those bytes exists (the loaned
                // payload covers the first `used` bytes, which `start` does not reach into).
                // MADV_REMOVE on a shared mapping only frees the file's pages there.
                let _ = unsafe {
                    libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_REMOVE)
                };
            }
        }
        #[cfg(not(target_os = "linux"))]
        let _ = (payload, used);
    }

    /// Sends `header` with a copy of `values`, then notifies. `values.len()` must equal
    /// `header.values()`.
    pub fn send_slice(&self, header: &H, values: &[f32]) -> Result<usize, BusError> {
        check_len(self.name, header, values.len())?;
        let mut sample = self
            .publisher
            .loan_slice_uninit(values.len())
            .map_err(|e| BusError::iox("loan slice", self.name, e))?;
        self.release_tail(sample.payload_mut().as_mut_ptr().cast(), size_of_val(values));
        *sample.user_header_mut() = *header;
        let sample = sample.write_from_slice(values);
        let t = std::time::Instant::now();
        let n = self.sent(t, sample.send().map_err(|e| BusError::iox("send", self.name, e)))?;
        self.notify()?;
        Ok(n)
    }

    /// Sends `header` with `len` values written in place by `value(i)`, then notifies (no
    /// intermediate buffer: e.g. transpose into channel-major order while writing). `len` must
    /// equal `header.values()`. `finish` edits the header once the values are written, just
    /// before the send (e.g. the stage's `out` stamp, so that writing the payload counts as the
    /// stage's work and not as transport).
    pub fn send_from_fn(
        &self,
        header: &H,
        len: usize,
        value: impl FnMut(usize) -> f32,
        finish: impl FnOnce(&mut H),
    ) -> Result<usize, BusError> {
        check_len(self.name, header, len)?;
        let mut sample = self
            .publisher
            .loan_slice_uninit(len)
            .map_err(|e| BusError::iox("loan slice", self.name, e))?;
        self.release_tail(sample.payload_mut().as_mut_ptr().cast(), len * size_of::<f32>());
        *sample.user_header_mut() = *header;
        let mut sample = sample.write_from_fn(value);
        finish(sample.user_header_mut());
        let t = std::time::Instant::now();
        let n = self.sent(t, sample.send().map_err(|e| BusError::iox("send", self.name, e)))?;
        self.notify()?;
        Ok(n)
    }

    /// Loans `len` values (zeroed) and lets `fill` write the header and the values in place
    /// in shared memory (e.g. a simulator or a decoder writing straight into the sample), then
    /// sends and notifies. If `fill` fails, nothing is sent and its error is returned. After
    /// `fill`, `header.values()` must equal `len`.
    pub fn send_in_place<E: From<BusError>>(
        &self,
        len: usize,
        fill: impl FnOnce(&mut H, &mut [f32]) -> Result<(), E>,
    ) -> Result<usize, E> {
        let mut sample = self
            .publisher
            .loan_slice(len)
            .map_err(|e| BusError::iox("loan slice", self.name, e))?;
        self.release_tail(sample.payload_mut().as_mut_ptr().cast(), len * size_of::<f32>());
        let mut header = H::default();
        fill(&mut header, sample.payload_mut())?;
        check_len(self.name, &header, len)?;
        *sample.user_header_mut() = header;
        let t = std::time::Instant::now();
        let n = self.sent(t, sample.send().map_err(|e| BusError::iox("send", self.name, e)))?;
        self.notify()?;
        Ok(n)
    }
}

/// A subscriber with the listener of its paired event service.
#[derive(Debug)]
pub struct BusSubscriber<S, P, H>
where
    S: Service,
    P: Debug + IceoryxSend + ?Sized + 'static,
    H: Debug + ZeroCopySend + 'static,
{
    name: &'static str,
    subscriber: Subscriber<S, P, H>,
    listener: Listener<S>,
    /// [`BusSubscriber::forgetting_read_pages`].
    forget_read: bool,
}

impl<S, P, H> BusSubscriber<S, P, H>
where
    S: Service,
    P: Debug + IceoryxSend + ?Sized + 'static,
    H: Debug + ZeroCopySend + 'static,
{
    /// Consumes pending notifications without blocking; returns how many there were.
    pub fn take_notifications(&self) -> Result<u64, BusError> {
        self.listener.try_wait(|_| {}).map_err(|e| BusError::iox("listener try_wait", self.name, e))
    }

    /// Blocks up to `timeout` for a notification (for simple consumers and tests; stages use
    /// the WaitSet loop). Returns whether one arrived.
    pub fn wait_notification(&self, timeout: Duration) -> Result<bool, BusError> {
        self.listener
            .timed_wait(|_| {}, timeout)
            .map(|n| n > 0)
            .map_err(|e| BusError::iox("listener timed_wait", self.name, e))
    }

    /// Connects to publishers that appeared since the last receive.
    pub fn update_connections(&self) -> Result<(), BusError> {
        self.subscriber
            .update_connections()
            .map_err(|e| BusError::iox("update connections", self.name, e))
    }

    /// The listener (attach it, or this subscriber, to a WaitSet).
    pub fn listener(&self) -> &Listener<S> {
        &self.listener
    }

    /// The service name.
    pub fn name(&self) -> &'static str {
        self.name
    }

    /// Makes [`Self::done_with`] give up this process's mapping of the pages a payload read
    /// in place lay on, on the inter-process services (`ipc`, `ipc_threadsafe`; elsewhere it
    /// does nothing).
    ///
    /// For the readers of payloads whose length varies widely, like the event windows: a
    /// reader's resident memory counts every page of the pool it ever read and that still
    /// holds data (`RssShmem`), so it follows the windows that the publisher's slots happen to
    /// hold, up to the pool's size, though the pages are one set in the system, the
    /// publisher's. With this, a reader's resident memory holds the windows it is reading.
    /// The cost is one system call per payload and page faults when a payload is read again.
    #[must_use]
    pub fn forgetting_read_pages(mut self) -> Self {
        self.forget_read = true;
        self
    }

    /// Call when this process is done with `values`, a payload of one of this subscriber's
    /// samples that it still holds: with [`Self::forgetting_read_pages`] on an inter-process
    /// service, the whole pages inside it leave this process's mapping (`madvise(MADV_DONTNEED)`
    /// on Linux: on a shared mapping the data stay in the shared-memory file, and a later
    /// read maps them again). Best effort: a refusal leaves them as they are.
    pub fn done_with<T>(&self, values: &[T])
    where
        S: 'static,
    {
        if !self.forget_read || !is_inter_process::<S>() {
            return;
        }
        #[cfg(target_os = "linux")]
        {
            let page = page_size();
            let base = values.as_ptr() as usize;
            let start = base.next_multiple_of(page);
            let end = (base + std::mem::size_of_val(values)) / page * page;
            if end > start {
                // SAFETY: [start, end) lies inside `values`, a payload in an inter-process
                // service's shared-memory segment, which iceoryx2 maps shared (the readers see
                // the publisher's writes through it). MADV_DONTNEED on a shared mapping drops
                // this process's page-table entries only: the data stay in the file, and any
                // later read of `values` (still borrowed, so unchanged) faults them back in.
                // It never zero-fills, as it would on private anonymous memory, which is why
                // process-local services are left out.
                let _ = unsafe {
                    libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_DONTNEED)
                };
            }
        }
    }
}

/// Whether `S` is one of iceoryx2's inter-process services, whose payloads lie in shared
/// memory mapped shared.
fn is_inter_process<S: Service + 'static>() -> bool {
    use std::any::TypeId;
    let t = TypeId::of::<S>();
    t == TypeId::of::<iceoryx2::service::ipc::Service>()
        || t == TypeId::of::<iceoryx2::service::ipc_threadsafe::Service>()
}

impl<S, P, H> BusSubscriber<S, P, H>
where
    S: Service,
    P: Debug + ZeroCopySend + 'static,
    H: Debug + ZeroCopySend + 'static,
{
    /// The next sample, if any.
    pub fn receive(&self) -> Result<Option<Sample<S, P, H>>, BusError> {
        self.subscriber.receive().map_err(|e| BusError::iox("receive", self.name, e))
    }
}

impl<S, T, H> BusSubscriber<S, [T], H>
where
    S: Service,
    T: Debug + ZeroCopySend + 'static,
    H: Debug + ZeroCopySend + 'static,
{
    /// The next sample, if any.
    pub fn receive(&self) -> Result<Option<Sample<S, [T], H>>, BusError> {
        self.subscriber.receive().map_err(|e| BusError::iox("receive", self.name, e))
    }
}

/// Receiving, for fixed-size and slice payloads alike (iceoryx2 has one `receive` for each).
pub trait Receive<S: Service, P: Debug + IceoryxSend + ?Sized + 'static, H: ZeroCopySend> {
    /// The next sample, if any.
    fn next_sample(&self) -> Result<Option<Sample<S, P, H>>, BusError>;
}

impl<S, P, H> Receive<S, P, H> for BusSubscriber<S, P, H>
where
    S: Service,
    P: Debug + ZeroCopySend + 'static,
    H: Debug + ZeroCopySend + 'static,
{
    fn next_sample(&self) -> Result<Option<Sample<S, P, H>>, BusError> {
        self.receive()
    }
}

impl<S, T, H> Receive<S, [T], H> for BusSubscriber<S, [T], H>
where
    S: Service,
    T: Debug + ZeroCopySend + 'static,
    H: Debug + ZeroCopySend + 'static,
{
    fn next_sample(&self) -> Result<Option<Sample<S, [T], H>>, BusError> {
        self.receive()
    }
}

impl<S, H> BusSubscriber<S, [f32], H>
where
    S: Service,
    H: SliceHeader,
{
    /// The next sample, if any, after checking that its header matches its payload length
    /// (a foreign publisher could send inconsistent messages).
    pub fn receive_checked(&self) -> Result<Option<Sample<S, [f32], H>>, BusError> {
        let sample = self.receive()?;
        if let Some(s) = &sample {
            check_len(self.name, s.user_header(), s.payload().len())?;
        }
        Ok(sample)
    }
}

impl<S, P, H> FileDescriptorBased for BusSubscriber<S, P, H>
where
    S: Service,
    P: Debug + IceoryxSend + ?Sized + 'static,
    H: Debug + ZeroCopySend + 'static,
    Listener<S>: FileDescriptorBased,
{
    fn file_descriptor(&self) -> &FileDescriptor {
        self.listener.file_descriptor()
    }
}

impl<S, P, H> SynchronousMultiplexing for BusSubscriber<S, P, H>
where
    S: Service,
    P: Debug + IceoryxSend + ?Sized + 'static,
    H: Debug + ZeroCopySend + 'static,
    Listener<S>: FileDescriptorBased,
{
}
