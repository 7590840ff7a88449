//! `bwim-stages`: the stages of bwim as loops over the iceoryx2 bus (`bwim-bus`), generic over
//! the service kind (`ipc::Service` between processes, `local::Service` between threads), and
//! what they share with the in-process pipeline.
//!
//! - [`filter_stage`] (raw → event), [`identify_stage`] (event → axles), [`weigh_stage`]
//!   (event + axles → vehicle and sinks): `run_*` functions that own their node and ports.
//! - [`process`]: the per-event work (identify, low-pass, weigh) and [`process::EventStages`],
//!   which `bwim::pipeline` uses, so that in-process and multi-process records are equal.
//! - [`event_window`], [`convert`]: library types ↔ wire types.
//! - [`source`], [`pacing`]: publishing a sample stream on raw (acquire, replay);
//!   [`raw_log`]: keeping it on disk (`bwim-rawlog`).
//! - [`sinks`]: JSON lines, CSV, SQLite; [`latency`]: hdrhistogram summaries of the traces.
//! - [`record`]: the vehicle record (`bwim::record` re-exports it).
//! - [`cli`]: the stage processes' command lines and the READY protocol.
//!
//! **Zero copy:** sample payloads are loaned from shared memory and written in place; stages
//! read received slices in place. The per-block work (the detector's baseline and trigger) is a
//! loop over the loaned block and allocates nothing.

pub mod chain_lines;
pub mod cli;
pub mod convert;
pub mod cpu;
mod error;
pub mod event_window;
pub mod filter_stage;
pub mod heap;
pub mod identify_stage;
pub mod in_order;
pub mod latency;
pub use bwim_bus::linger;
pub mod log;
pub mod pacing;
pub mod process;
pub mod raw_log;
pub mod record;
pub mod silence;
pub mod sinks;
pub mod source;
pub mod split;
pub mod weigh_stage;

pub use error::StageError;
pub use filter_stage::{FilterReport, Resume, run_filter};
pub use identify_stage::{IdentifyReport, IdentifyResume, run_identify};
pub use weigh_stage::{WeighOptions, WeighReport, run_weigh};
