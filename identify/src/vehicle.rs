//! The identification's output: one record per vehicle.

use bwim_site::SpeedMethod;

/// Quality figures of one vehicle's identification.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Quality {
    /// Per reported position: fitted load amplitude over its standard error (the fit's
    /// prominence relative to noise; for the paper's methods the stacked peak's prominence in
    /// noise σ).
    pub prominence_sigma: Vec<f64>,
    /// RMS over axles and consecutive VSSB pairs of the relative difference between the pair's
    /// speed (Eq. 14 on each VSSB's own passage times) and the reported speed.
    pub vssb_speed_rms_rel: f64,
    /// RMS over axles and VSSBs of the difference between each VSSB's own spacings (Eq. 15)
    /// and the reported ones (m).
    pub vssb_spacing_rms_m: f64,
    /// sqrt(RSS / Σy²) of the final fit on the lane's chain (0 for the paper's methods).
    pub fit_residual_rel: f64,
    /// Estimated white-noise σ of the chain's isolated strains (µε).
    pub noise_sigma_ue: f64,
    /// Standard error of the speed from the fit (m/s; 0 for the paper's methods).
    pub speed_se_mps: f64,
    /// Ratio of this vehicle's amplitude on the strongest other chain to its own chain's (the
    /// lane decision's margin: small is clear).
    pub cross_lane_ratio: f64,
    /// `Some(lane)` when every position passes with a position of lane `lane`'s vehicle and
    /// reads on this chain below `identify.cross_lane_ratio` of it on that vehicle's chain:
    /// the record may be that vehicle's strain on this lane's girder (an echo), or a light
    /// vehicle beside it axle by axle.
    pub echo_of_lane: Option<u32>,
    /// Lateral position of the vehicle (m from the left kerb) from every channel with lines
    /// at the lane's lateral stations (`identify.lateral_stations`); `None` where not
    /// estimated.
    pub lateral_y_m: Option<f64>,
    /// The lateral estimate ran and the model's residual was smallest at the lane's first or
    /// last station: no position of the lane explains how the vehicle's strain is shared
    /// across the girders (a part of another lane's vehicle read on this lane, vehicles read
    /// as one, or a vehicle beyond the stations' reach). `lateral_y_m` is then `None`.
    pub lateral_unplaced: bool,
}

/// One identified vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleAxles {
    /// Lane id.
    pub lane: u32,
    /// Speed (m/s).
    pub speed_mps: f64,
    /// Acceleration (m/s²); 0 while the model is constant-speed.
    pub accel_mps2: f64,
    /// Window time (s from the window's first sample) at which the first axle is at the lane
    /// entrance.
    pub t0_s: f64,
    /// Number of reported axle positions: every axle, also those of a group closer than the
    /// VSSB resolution, found by the sub-axle fit (`identify.report_group_axles`, default);
    /// with it off, such a group is one position (it counts once).
    pub axle_count: usize,
    /// Per reported position, the window time (s) it passes each VSSB centre (O), chain order.
    pub passage_times_s: Vec<Vec<f64>>,
    /// Distance of each position behind the first (m; the first is 0).
    pub offsets_m: Vec<f64>,
    /// Spacings between consecutive positions (m).
    pub spacings_m: Vec<f64>,
    /// The positions making up each axle group, a partition of the positions in order:
    /// consecutive axles closer than the VSSB resolution (`identify.group_max_spacing_m`) are
    /// one group; every other position is a group of its own.
    pub groups: Vec<Vec<usize>>,
    /// Whether each position belongs to a group closer than the VSSB resolution: an axle of
    /// a group of two or more positions, or (with `report_group_axles` off) a whole group
    /// reported at its load-weighted (static-equivalent, Eq. 17) position.
    pub is_group: Vec<bool>,
    /// Fitted load amplitude of each position on the lane's chain (arbitrary units, relative
    /// loads; a whole-group position holds the sum of its sub-axles).
    pub amplitudes: Vec<f64>,
    /// Method that produced the speed and times.
    pub method: SpeedMethod,
    /// Quality figures.
    pub quality: Quality,
}

impl VehicleAxles {
    /// Each axle group at its static-equivalent position (He et al. Eq. 17, the positions'
    /// offsets weighted by their fitted amplitudes; the plain mean when those are not
    /// positive): offsets behind the first position (m), one per group, in order. With every
    /// position its own group these are the offsets.
    pub fn group_equivalent_offsets_m(&self) -> Vec<f64> {
        let singles: Vec<Vec<usize>>;
        let groups = if self.groups.is_empty() {
            singles = (0..self.offsets_m.len()).map(|p| vec![p]).collect();
            &singles
        } else {
            &self.groups
        };
        groups
            .iter()
            .map(|g| {
                let off = |p: usize| self.offsets_m.get(p).copied().unwrap_or(f64::NAN);
                let amp = |p: usize| self.amplitudes.get(p).copied().unwrap_or(0.0);
                let w: f64 = g.iter().map(|&p| amp(p)).sum();
                if g.iter().all(|&p| amp(p) > 0.0) && w > 0.0 {
                    g.iter().map(|&p| amp(p) * off(p)).sum::<f64>() / w
                } else {
                    g.iter().map(|&p| off(p)).sum::<f64>() / g.len() as f64
                }
            })
            .collect()
    }

    /// Spacings between consecutive groups at their static-equivalent positions (m), see
    /// [`Self::group_equivalent_offsets_m`].
    pub fn group_equivalent_spacings_m(&self) -> Vec<f64> {
        self.group_equivalent_offsets_m().windows(2).map(|w| w[1] - w[0]).collect()
    }
}
