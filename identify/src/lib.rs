//! `bwim-identify`: vehicle speed, axle count, axle spacings and lanes from the strains of a
//! bridge's weighing gauges (nothing on the road), after He et al. (2017), "Novel virtual simply
//! supported beam method", made model-based.
//!
//! Pure library: no I/O, no IPC. [`Identifier::new`] prepares a site; [`Identifier::identify`]
//! turns one event [`Window`] into [`VehicleAxles`] records.
//!
//! # Method (what is used when)
//! - **Isolated strains** (Eq. 13) of every VSSB of each lane's gauge chain (n gauges give
//!   n − 2 VSSBs, all used) — [`chain`].
//! - **Detection** ([`detect`]): speed seed from the cross-correlation lag of consecutive VSSBs
//!   (sub-sample parabola), the VSSBs stacked at that speed, peaks with prominence relative to
//!   the largest and to the noise, at least `min_axle_spacing` apart; per axle, the paper's
//!   Eq. 14 peak-time speed.
//! - **Model fit** ([`fit`], default `speed_method = model_fit`): the exact single-axle response
//!   of every isolated signal (triangles with kinks at the gauges), all signals and axles
//!   jointly, by variable projection (amplitudes by least squares, speed and passage times by
//!   Levenberg–Marquardt), the number of axles by a BIC-like criterion, axle groups closer than
//!   the VSSB resolution by a split test (judged over the residual's effective rows, at the
//!   fitted speed), each of their axles reported (flagged, sharing one
//!   group) when they are plausible axles of one group, else the group at its load-weighted
//!   position (Eq. 17; always with `report_group_axles` off). Optional: bridge-mode
//!   shapes projected out of the chain (`nuisance_modes`), a low-pass applied to data and model
//!   alike (`fit_lowpass_cycles`), axle-load variation in time (`load_variation_order`), and a
//!   refinement on the global strains against the 1-D beam's influence lines
//!   (`fit_signal = isolated_then_global`, [`beam`]). The outer-axle test's gauge fits carry
//!   the bridge's vibration as a nuisance ([`vibration`], `outer_axle_vibration`).
//! - **Paper's estimators** (`peak_times`: Eq. 14/15; `cross_correlation`: Kalin's lag) are kept
//!   for comparison; they report the detection's figures without a fit.
//! - **Lanes** ([`identifier`]): every chain's axles merged, amplitudes compared across chains;
//!   see the rule there. Another lane's vehicle's echoes are dropped or marked ([`echo`]).
//!
//! Times are window times (s from the window's first sample); positions are travel
//! coordinates (m from the lane's entrance); strains µε, positive in tension.

pub mod beam;
pub mod chain;
pub mod detect;
pub mod echo;
mod error;
pub mod fit;
pub mod identifier;
pub mod lateral;
pub mod lowpass;
pub mod motion;
pub mod pwl;
mod sparse;
mod vehicle;
pub mod vibration;
mod window;
pub mod xcorr;

pub use error::IdentifyError;
pub use identifier::Identifier;
pub use vehicle::{Quality, VehicleAxles};
pub use window::{Filtered, Window};
