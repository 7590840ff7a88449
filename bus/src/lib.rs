//! `bwim-bus`: the iceoryx2 contract of bwim. Every wire type, every service (name, payload,
//! user header, QoS), the trace and its clock, and the generic stage loop live here, so any
//! process that uses this crate — or follows `CONTRACT.md` in another language — can take a
//! stage's place.
//!
//! - [`wire`]: the `#[repr(C)]` types with versioned type names ([`RawHeader`],
//!   [`EventHeader`], [`AxlesRecord`], [`VehicleRecord`], [`Trace`]).
//! - [`services`]: one function per service ([`services::raw`], [`services::event`],
//!   [`services::axles`], [`services::vehicle`]) returning a [`Channel`]: a pub-sub service paired
//!   with an event service; [`BusPublisher`] notifies after every send, [`BusSubscriber`] holds
//!   the listener.
//! - [`BusConfig`]: iceoryx2 prefix (isolation) and QoS of each service.
//! - [`run_stage`]: block on a WaitSet, drain inputs into closures, deadlines, signals.
//! - [`clock`]: `CLOCK_MONOTONIC` nanoseconds for trace stamps, wall-clock for labels.
//!
//! **Architecture invariant:** this crate knows nothing of the algorithms; algorithms know
//! nothing of iceoryx2.

mod channel;
pub mod clock;
mod config;
mod error;
pub mod leftovers;
pub mod linger;
pub mod services;
mod stage;
pub mod wire;

pub use channel::{
    BusPublisher, BusSubscriber, Channel, EVENT_ID_MAX, EVENT_NOTIFIER_DEAD, EVENT_SAMPLE_SENT,
    Receive, SliceHeader,
};
pub use config::{BusConfig, MARKER_SEND_TIMEOUT, Overflow, Qos};
pub use error::BusError;
pub use stage::{
    Flow, Inlet, OnSample, StageExit, StageSettings, on_sample, request_termination, run_stage,
    termination_requested,
};
pub use wire::axles::{AxleQuality, AxlesRecord, MAX_AXLES, axle_flags};
pub use wire::event::{EventHeader, event_flags};
pub use wire::raw::RawHeader;
pub use wire::trace::{Stage, StageStamp, TRACE_STAGES, Trace};
pub use wire::vehicle::{VehicleRecord, gap_reason, vehicle_flags};

/// Re-export of iceoryx2, so stages use the exact version the contract was built with.
pub use iceoryx2;
