//! `bwim-sim`: a vehicle–bridge interaction simulator with ground truth, for bwim.
//!
//! - Bridge ([`bridge`], [`fe`], [`modal`], [`statics`]): a plane grillage of Euler–Bernoulli
//!   girders and transverse deck strips on any supports; strains at gauges by end-force
//!   recovery; influence surfaces.
//! - Vehicles ([`vehicle`]), roads ([`road`]), traffic ([`traffic`]), measurement noise
//!   ([`measure`]) and ground truth ([`truth`]).
//! - Coupling ([`coupling`]): Newmark-β on bridge and vehicles, tyre forces from a Schur
//!   complement on the tyres, lift-off; modal (mode-acceleration) or direct bridge solution.
//! - Streaming ([`stream`]): [`Simulation`] (block by block, unbounded) and
//!   [`simulate_scenario`] (finite run with truth); [`site`]: the default site and theoretical
//!   influence lines.
//!
//! Units: SI inside (m, s, N, Pa, kg), strain in µε (tension positive), kN in records.
//! Vertical displacements are positive upward; x from the bridge entrance, y from the left kerb.
//! Pure library: no file I/O.

pub mod bridge;
pub mod coupling;
mod error;
pub mod fe;
pub mod measure;
pub mod modal;
pub mod road;
pub mod site;
pub mod statics;
pub mod stream;
pub mod traffic;
pub mod truth;
pub mod vehicle;

pub use bridge::BridgeModel;
pub use coupling::BridgeSolver;
pub use error::SimError;
pub use site::{
    InfluenceLineSettings, default_site, default_site_with_lines,
    theoretical_channel_influence_line, theoretical_influence_line, theoretical_lines,
};
pub use stream::{SimRun, SimSettings, Simulation, simulate_scenario};
