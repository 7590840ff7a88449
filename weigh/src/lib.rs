//! `bwim-weigh`: axle weights from bridge strains (Moses' algorithm), influence lines
//! (theoretical and calibrated) and COST 323 accuracy classes. A pure library: no I/O, no IPC.
//!
//! - [`Weigher`] ([`moses`]): non-negative, optionally Tikhonov-regularised least squares of
//!   the axle weights of one or several vehicles in a window, on the lanes' weighing sums or
//!   on every weighing channel stacked, with quality figures and flags.
//! - [`nnls()`]: Lawson–Hanson non-negative least squares on nalgebra.
//! - [`theoretical_influence_line`] ([`theory`]): the weighing-sum line of a lane from 1-D
//!   beam theory (simply supported or continuous; pinned, fixed or elastic supports).
//! - [`calibrate()`]: the matrix method on runs of a known truck.
//! - [`cost323`]: accuracy classes from test statistics.
//!
//! Units: x in m from the bridge entrance, time in window seconds (sample k at k/fs), strain
//! in µε (tension positive), weights in kN, influence lines in µε per kN.

mod calibrate;
pub mod cost323;
mod error;
mod influence;
pub mod moses;
mod nnls;
mod signal;
mod stats;
pub mod theory;
mod trajectory;

pub use calibrate::{CalibrationRun, calibrate};
pub use error::WeighError;
pub use influence::IlTable;
pub use moses::{Fallback, SignalsUsed, WeighFlag, WeighResult, Weigher, lines_with_fallback};
pub use nnls::{NnlsSolution, nnls};
pub use signal::Window;
pub use stats::{normal_cdf, student_t_cdf, student_t_quantile};
pub use theory::{BeamModel, moment_influence, theoretical_influence_line};
pub use trajectory::VehicleAxles;
