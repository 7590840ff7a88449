//! The event figure: panels stacked vertically over a common time axis (s from the
//! recording's first sample), each with a title, axis units and a legend column on its right.
//!
//! 1. raw strain of every gauge (baseline removed, µε);
//! 2. the same after the event's zero-phase low-pass;
//! 3. per lane, the isolated strain of each VSSB of its chain (Eq. 13), with each identified
//!    axle position's passage time over each VSSB centre marked (a dashed line and a dot in the
//!    VSSB's colour, labelled A1, A2, …; `G` marks an axle of a group closer than the VSSB
//!    resolution, or a whole such group read as one position);
//! 4. per lane with a vehicle, the measured (filtered) weighing signal, the Moses fit rebuilt
//!    from the weights ([`super::fitted`]) and their difference.
//!
//! A caption on top states the event (window, trigger, cut-off, flags) and each vehicle's
//! identified lane, speed, axle spacings, axle weights and GVW; a stage that failed is stated
//! there in red instead. Long series are reduced to at most [`MAX_POINTS`] points per series
//! by keeping each bucket's minimum and maximum, so peaks survive.

use plotters::coord::Shift;
use plotters::prelude::*;

use bwim_site::Site;
use bwim_weigh::{SignalsUsed, WeighFlag};

use super::analysis::EventAnalysis;
use super::font::FAMILY;

/// Points per drawn series at most (min–max decimation above).
pub const MAX_POINTS: usize = 3000;

/// Figure width (px).
pub const WIDTH: u32 = 1400;
const LEGEND_W: u32 = 250;
const SIGNAL_PANEL_H: u32 = 330;
const VSSB_PANEL_H: u32 = 320;
const FIT_PANEL_H: u32 = 340;
const CAPTION_LINE_H: u32 = 22;
const CAPTION_CHARS: usize = 150;

/// Matplotlib's "tab10" colours.
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];
const ERROR_RED: RGBColor = RGBColor(190, 0, 0);
const GREY: RGBColor = RGBColor(120, 120, 120);

fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// One caption line and whether it reports a failure.
struct CaptionLine {
    text: String,
    error: bool,
    size: u32,
}

/// Splits `text` into lines of at most `width` characters at spaces.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = Vec::new();
    let mut cur = String::new();
    for word in text.split(' ') {
        if !cur.is_empty() && cur.chars().count() + 1 + word.chars().count() > width {
            lines.push(std::mem::take(&mut cur));
            cur.push_str("    ");
        }
        if !cur.is_empty() && !cur.ends_with("    ") {
            cur.push(' ');
        }
        cur.push_str(word);
    }
    if !cur.trim().is_empty() {
        lines.push(cur);
    }
    lines
}

fn fmt_list(v: &[f64], digits: usize) -> String {
    v.iter().map(|x| format!("{x:.digits$}")).collect::<Vec<_>>().join(", ")
}

/// The caption: event, then each vehicle, then failures.
fn caption(a: &EventAnalysis, site: &Site, title: &str) -> Vec<CaptionLine> {
    let ev = &a.event;
    let mut out = vec![CaptionLine { text: title.to_string(), error: false, size: 22 }];
    let t0 = a.time_s(0);
    let t1 = a.time_s(ev.len);
    let mut line = format!(
        "Window {t0:.2}–{t1:.2} s (samples {}–{}, {} channels at {} Hz); trigger peak {:.1} µε (on threshold {:.2} µε, noise σ {:.3} µε); crossing time {:.2} s",
        ev.start_sample,
        ev.end_sample(),
        ev.channels,
        ev.fs,
        ev.trigger_peak,
        ev.on_threshold,
        ev.noise_sigma,
        ev.crossing_time_s
    );
    match &a.filtered {
        Ok(f) => line += &format!("; low-pass {:.2} Hz, order {}", f.cutoff_hz, f.order),
        Err(e) => line += &format!("; {e}"),
    }
    let fl = ev.flags;
    let mut flags = Vec::new();
    for (on, name) in [
        (fl.truncated, "truncated"),
        (fl.clipped_start, "clipped start"),
        (fl.clipped_end, "clipped end"),
        (fl.gap, "stream gap"),
        (fl.end_of_stream, "end of stream"),
        (fl.missing, "missing values filled"),
    ] {
        if on {
            flags.push(name);
        }
    }
    if !flags.is_empty() {
        line += &format!("; event flags: {}", flags.join(", "));
    }
    out.extend(wrap(&line, CAPTION_CHARS).into_iter().map(|text| CaptionLine {
        text,
        error: false,
        size: 16,
    }));
    let push = |out: &mut Vec<CaptionLine>, text: &str, error: bool| {
        out.extend(wrap(text, CAPTION_CHARS).into_iter().map(|text| CaptionLine {
            text,
            error,
            size: 16,
        }));
    };
    match &a.vehicles {
        Err(e) => push(&mut out, &format!("Identification failed: {e}"), true),
        Ok(v) if v.is_empty() => push(&mut out, "Identification found no vehicle.", true),
        Ok(vehicles) => {
            let weights = a.weights.as_ref().ok();
            for (j, v) in vehicles.iter().enumerate() {
                // Groups of closely spaced axles: "A3–A5" when read axle by axle, "A3" when a
                // flagged position stands for the whole group.
                let groups: Vec<String> = v
                    .groups
                    .iter()
                    .filter(|g| g.iter().any(|&p| v.is_group.get(p).copied().unwrap_or(false)))
                    .map(|g| match (g.first(), g.last()) {
                        (Some(a), Some(b)) if a != b => format!("A{}–A{} one group", a + 1, b + 1),
                        (Some(a), _) => format!("A{} unresolved group", a + 1),
                        _ => String::new(),
                    })
                    .collect();
                let mut s = format!(
                    "Vehicle {}: lane {}, speed {:.2} m/s ({:.1} km/h), accel {:.2} m/s², enters the bridge at {:.3} s; {} axle position(s)",
                    j + 1,
                    v.lane,
                    v.speed_mps,
                    v.speed_mps * 3.6,
                    v.accel_mps2,
                    a.to_recording_time(v.t0_s),
                    v.axle_count
                );
                if !v.spacings_m.is_empty() {
                    s += &format!(", spacings {} m", fmt_list(&v.spacings_m, 2));
                }
                if !groups.is_empty() {
                    s += &format!(" ({})", groups.join(", "));
                }
                if let Some(w) = weights.and_then(|w| w.get(j)) {
                    s += &format!(
                        "; GVW {:.1} kN, axles {} kN; fit residual {:.3} µε rms, condition {:.1}",
                        w.gvw_kn,
                        fmt_list(&w.axle_weights_kn, 1),
                        w.residual_rms_microstrain,
                        w.condition_number
                    );
                    if let Some(c) = w.reduced_chi2 {
                        s += &format!(", reduced χ² {c:.2}");
                    }
                    if !w.flags.is_empty() {
                        let f: Vec<String> = w.flags.iter().map(flag_text).collect();
                        s += &format!("; weighing flags: {}", f.join(", "));
                    }
                }
                s += &format!(
                    "; VSSB speed spread {:.2} %, axle-fit residual {:.3}",
                    100.0 * v.quality.vssb_speed_rms_rel,
                    v.quality.fit_residual_rel
                );
                push(&mut out, &s, false);
            }
            if let Err(e) = &a.weights {
                push(&mut out, &format!("Weighing failed: {e}"), true);
            }
        }
    }
    if site.weigh.influence_lines.is_empty() {
        push(&mut out, "The site has no influence lines: nothing can be weighed.", true);
    }
    out
}

/// A weighing flag in words (axles numbered from 1, as A1, A2, … in the figure).
fn flag_text(f: &WeighFlag) -> String {
    match f {
        WeighFlag::AtBound { axle } => format!("A{} at the 0 kN bound", axle + 1),
        WeighFlag::NotObserved { axle } => format!("A{} not observed", axle + 1),
        WeighFlag::PartialCrossing { axle, fraction } => {
            format!("A{} only {:.0} % in the window", axle + 1, 100.0 * fraction)
        }
        WeighFlag::IllConditioned { condition_number } => {
            format!("ill-conditioned ({condition_number:.3e})")
        }
        WeighFlag::HighResidual { residual_rms_microstrain, .. } => {
            format!("high residual ({residual_rms_microstrain:.3} µε rms)")
        }
        WeighFlag::NoNoiseEstimate => "no noise estimate".into(),
        other => format!("{other:?}"),
    }
}

/// Min–max decimation of (t, y) to at most about `max` points.
fn decimate(t: &[f64], y: &[f64], max: usize) -> Vec<(f64, f64)> {
    let n = t.len().min(y.len());
    if n <= max || max < 4 {
        return t.iter().zip(y).map(|(a, b)| (*a, *b)).collect();
    }
    let buckets = max / 2;
    let mut out = Vec::with_capacity(max + 2);
    for b in 0..buckets {
        let (s, e) = (b * n / buckets, ((b + 1) * n / buckets).min(n));
        if s >= e {
            continue;
        }
        let (mut imin, mut imax) = (s, s);
        for k in s..e {
            if y[k] < y[imin] {
                imin = k;
            }
            if y[k] > y[imax] {
                imax = k;
            }
        }
        let (i1, i2) = if imin <= imax { (imin, imax) } else { (imax, imin) };
        out.push((t[i1], y[i1]));
        if i2 != i1 {
            out.push((t[i2], y[i2]));
        }
    }
    out
}

/// The y range over the series, padded by 6 % (±1 µε if flat).
fn y_range<'a>(series: impl IntoIterator<Item = &'a [f64]>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in series {
        for v in s.iter().filter(|v| v.is_finite()) {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return (-1.0, 1.0);
    }
    let span = (hi - lo).max(1e-9);
    if span < 1e-6 * hi.abs().max(1.0) {
        return (lo - 1.0, hi + 1.0);
    }
    (lo - 0.06 * span, hi + 0.06 * span)
}

/// A legend entry: colour, width, dashed, label.
struct Entry {
    colour: RGBColor,
    width: u32,
    dashed: bool,
    marker: bool,
    label: String,
}

impl Entry {
    fn line(colour: RGBColor, width: u32, label: impl Into<String>) -> Self {
        Entry { colour, width, dashed: false, marker: false, label: label.into() }
    }
}

type DrawResult = Result<(), String>;

fn err<E: std::fmt::Display>(e: E) -> String {
    format!("drawing the figure: {e}")
}

/// Draws the legend `entries` into the column `area`.
fn draw_legend<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, entries: &[Entry]) -> DrawResult {
    let font = (FAMILY, 14).into_font();
    let top = 40;
    let row = 20;
    for (i, e) in entries.iter().enumerate() {
        let y = top + row * i as i32;
        let style = e.colour.stroke_width(e.width);
        if e.dashed {
            for k in 0..4 {
                let x = 8 + 8 * k;
                area.draw(&PathElement::new(vec![(x, y), (x + 5, y)], style)).map_err(err)?;
            }
        } else {
            area.draw(&PathElement::new(vec![(8, y), (38, y)], style)).map_err(err)?;
        }
        if e.marker {
            area.draw(&Circle::new((23, y), 4, e.colour.filled())).map_err(err)?;
        }
        area.draw(&Text::new(e.label.clone(), (46, y - 8), font.clone())).map_err(err)?;
    }
    Ok(())
}

/// A chart over `area` with time axis `t` and y range `y`, titled.
fn chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    title: &str,
    t: (f64, f64),
    y: (f64, f64),
    y_desc: &str,
) -> Result<
    ChartContext<
        'a,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    String,
> {
    // The title's font shrinks until the title fits the panel.
    let width = area.dim_in_pixel().0.saturating_sub(20);
    let mut size = 18.0;
    while size > 11.0 {
        match area.estimate_text_size(title, &TextStyle::from((FAMILY, size).into_font())) {
            Ok((w, _)) if w > width => size -= 1.0,
            _ => break,
        }
    }
    let mut c = ChartBuilder::on(area)
        .caption(title, (FAMILY, size))
        .margin_left(10)
        .margin_right(15)
        .margin_top(6)
        .margin_bottom(4)
        .x_label_area_size(42)
        .y_label_area_size(72)
        .build_cartesian_2d(t.0..t.1, y.0..y.1)
        .map_err(err)?;
    let span = (y.1 - y.0).abs();
    let digits = if span >= 30.0 {
        0
    } else if span >= 3.0 {
        1
    } else if span >= 0.3 {
        2
    } else {
        3
    };
    let y_fmt = move |v: &f64| {
        let s = format!("{v:.digits$}");
        // No "-0.0": a tick at zero reads 0.
        if s.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
            s.trim_start_matches('-').to_string()
        } else {
            s
        }
    };
    c.configure_mesh()
        .y_label_formatter(&y_fmt)
        .x_desc("time (s from the recording's start)")
        .y_desc(y_desc)
        .label_style((FAMILY, 14))
        .axis_desc_style((FAMILY, 15))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(210, 210, 210))
        .draw()
        .map_err(err)?;
    Ok(c)
}

/// Draws the whole figure for `a` on `root` (which must be [`WIDTH`] × [`height`] px).
pub fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    a: &EventAnalysis,
    site: &Site,
    title: &str,
) -> DrawResult {
    root.fill(&WHITE).map_err(err)?;
    let cap = caption(a, site, title);
    let cap_h = caption_height(&cap);
    let (top, rest) = root.split_vertically(cap_h);
    let mut y = 10;
    for l in &cap {
        let colour = if l.error { ERROR_RED } else { BLACK };
        top.draw(&Text::new(l.text.clone(), (14, y), (FAMILY, l.size).into_font().color(&colour)))
            .map_err(err)?;
        y += if l.size > 18 { CAPTION_LINE_H as i32 + 6 } else { CAPTION_LINE_H as i32 };
    }

    let n = a.event.len;
    let times: Vec<f64> = (0..n).map(|k| a.time_s(k)).collect();
    let t_range = (a.time_s(0), a.time_s(n.saturating_sub(1)).max(a.time_s(0) + 1e-3));
    let names: Vec<&str> = site.channels.iter().map(|c| c.name.as_str()).collect();
    let channel_entries: Vec<Entry> =
        names.iter().enumerate().map(|(c, n)| Entry::line(colour(c), 2, *n)).collect();

    let mut area = rest;
    let mut next = |h: u32| {
        let (p, r) = area.split_vertically(h);
        area = r;
        p.split_horizontally(WIDTH - LEGEND_W)
    };

    // 1. raw
    let (p, l) = next(SIGNAL_PANEL_H);
    let raw: Vec<&[f64]> = (0..a.event.channels).map(|c| a.event.channel(c)).collect();
    let mut c = chart(
        &p,
        "Raw strain of every gauge (baseline removed)",
        t_range,
        y_range(raw.iter().copied()),
        "strain (µε)",
    )?;
    for (i, s) in raw.iter().enumerate() {
        c.draw_series(LineSeries::new(decimate(&times, s, MAX_POINTS), colour(i).stroke_width(1)))
            .map_err(err)?;
    }
    draw_legend(&l, &channel_entries)?;

    // 2. filtered
    let (p, l) = next(SIGNAL_PANEL_H);
    match &a.filtered {
        Ok(f) => {
            let filt: Vec<&[f64]> = (0..f.channels).map(|c| f.channel(c)).collect();
            let title = format!(
                "Low-pass filtered strain (zero-phase Butterworth, {:.2} Hz, order {})",
                f.cutoff_hz, f.order
            );
            let mut c = chart(&p, &title, t_range, y_range(filt.iter().copied()), "strain (µε)")?;
            for (i, s) in filt.iter().enumerate() {
                c.draw_series(LineSeries::new(
                    decimate(&times, s, MAX_POINTS),
                    colour(i).stroke_width(2),
                ))
                .map_err(err)?;
            }
            draw_legend(&l, &channel_entries)?;
        }
        Err(e) => {
            chart(
                &p,
                &format!("Low-pass filtered strain: {e}"),
                t_range,
                (-1.0, 1.0),
                "strain (µε)",
            )?;
        }
    }

    // 3. VSSBs per lane
    let vehicles = a.vehicles.as_ref().map(Vec::as_slice).unwrap_or(&[]);
    for lane in &a.lanes {
        let (p, l) = next(VSSB_PANEL_H);
        let lane_vehicles: Vec<(usize, &bwim_identify::VehicleAxles)> =
            vehicles.iter().enumerate().filter(|(_, v)| v.lane == lane.lane).collect();
        let vssbs = match &lane.vssbs {
            Ok(v) => v,
            Err(e) => {
                chart(
                    &p,
                    &format!("Lane {}: no VSSB ({e})", lane.lane),
                    t_range,
                    (-1.0, 1.0),
                    "isolated strain (µε)",
                )?;
                continue;
            }
        };
        let who = if lane_vehicles.is_empty() {
            "no vehicle identified in this lane".to_string()
        } else {
            lane_vehicles
                .iter()
                .map(|(j, v)| format!("vehicle {} at {:.2} m/s", j + 1, v.speed_mps))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let title = format!(
            "Lane {}: isolated strain of each VSSB (Eq. 13) and the identified axle passages ({who})",
            lane.lane
        );
        let (ylo, yhi) = y_range(vssbs.iter().map(|v| v.strain.as_slice()));
        let mut c = chart(&p, &title, t_range, (ylo, yhi), "isolated strain (µε)")?;
        let mut entries = Vec::new();
        for (k, v) in vssbs.iter().enumerate() {
            let col = colour(k);
            c.draw_series(LineSeries::new(
                decimate(&times, &v.strain, MAX_POINTS),
                col.stroke_width(2),
            ))
            .map_err(err)?;
            entries.push(Entry::line(
                col,
                2,
                format!("VSSB {}: {}–{}–{}", k + 1, v.gauges[0], v.gauges[1], v.gauges[2]),
            ));
        }
        let label_font = (FAMILY, 14).into_font();
        for (_, v) in &lane_vehicles {
            for (ax, per_vssb) in v.passage_times_s.iter().enumerate() {
                let group = v.is_group.get(ax).copied().unwrap_or(false);
                for (k, &tp) in per_vssb.iter().enumerate() {
                    let Some(vs) = vssbs.get(k) else { continue };
                    let t = a.to_recording_time(tp);
                    let col = colour(k);
                    c.draw_series(DashedLineSeries::new(
                        vec![(t, ylo), (t, yhi)],
                        6,
                        4,
                        col.stroke_width(1),
                    ))
                    .map_err(err)?;
                    let idx =
                        ((tp * a.event.fs).round().max(0.0) as usize).min(n.saturating_sub(1));
                    if let Some(yv) = vs.strain.get(idx) {
                        c.draw_series(std::iter::once(Circle::new((t, *yv), 4, col.filled())))
                            .map_err(err)?;
                    }
                    if k == 0 {
                        let text = format!("A{}{}", ax + 1, if group { " G" } else { "" });
                        c.draw_series(std::iter::once(Text::new(
                            text,
                            (t, yhi - 0.02 * (yhi - ylo)),
                            label_font.clone(),
                        )))
                        .map_err(err)?;
                    }
                }
            }
        }
        if !lane_vehicles.is_empty() {
            entries.push(Entry {
                colour: GREY,
                width: 1,
                dashed: true,
                marker: true,
                label: "axle passage over O".into(),
            });
            entries.push(Entry {
                colour: WHITE,
                width: 1,
                dashed: false,
                marker: false,
                label: "(A3 G: axle of a closely spaced group)".into(),
            });
        }
        draw_legend(&l, &entries)?;
    }

    // 4. Moses fit per lane with a vehicle
    for fit in &a.fits {
        let (p, l) = next(FIT_PANEL_H);
        let lane_ids = fit.lanes.iter().map(u32::to_string).collect::<Vec<_>>().join(", ");
        let lane_word = if fit.lanes.len() > 1 { "Lanes" } else { "Lane" };
        let channels =
            fit.lanes
                .first()
                .and_then(|l| site.lane(*l))
                .map(|ln| {
                    let w = ln.weigh_weights();
                    ln.weigh_channels
                        .iter()
                        .zip(w)
                        .map(|(c, w)| {
                            if (w - 1.0).abs() < 1e-12 { c.clone() } else { format!("{w:.3}·{c}") }
                        })
                        .collect::<Vec<_>>()
                        .join(" + ")
                })
                .unwrap_or_default();
        let mut entries = vec![Entry::line(BLACK, 2, "measured (filtered)")];
        match &fit.fit {
            Ok(f) => {
                let resid: Vec<f64> =
                    fit.measured.iter().zip(&f.fitted).map(|(m, y)| m - y).collect();
                let rms =
                    (resid.iter().map(|r| r * r).sum::<f64>() / resid.len().max(1) as f64).sqrt();
                let mut title = format!(
                    "{lane_word} {lane_ids} weighing signal ({channels}), measured and Moses fit: residual {rms:.3} µε rms"
                );
                let per_channel = matches!(&a.weights,
                    Ok(w) if w.iter().any(|r| r.signals == SignalsUsed::Channels));
                if !f.unmodelled_lanes.is_empty() {
                    title += &format!(
                        " (lane(s) {:?} not modelled: no influence line)",
                        f.unmodelled_lanes
                    );
                }
                let yr = y_range([fit.measured.as_slice(), f.fitted.as_slice(), resid.as_slice()]);
                let mut c = chart(&p, &title, t_range, yr, "strain (µε)")?;
                c.draw_series(LineSeries::new(
                    decimate(&times, &fit.measured, MAX_POINTS),
                    BLACK.stroke_width(2),
                ))
                .map_err(err)?;
                c.draw_series(LineSeries::new(
                    decimate(&times, &f.fitted, MAX_POINTS),
                    PALETTE[3].stroke_width(2),
                ))
                .map_err(err)?;
                c.draw_series(LineSeries::new(
                    decimate(&times, &resid, MAX_POINTS),
                    GREY.stroke_width(1),
                ))
                .map_err(err)?;
                entries.push(Entry::line(PALETTE[3], 2, "Moses fit Σ W·IL(x(t))"));
                entries.push(Entry::line(GREY, 1, "residual (measured − fit)"));
                // Where each vehicle of this lane is on the bridge.
                let length = site.bridge.length_m();
                for v in vehicles.iter().filter(|v| fit.lanes.contains(&v.lane)) {
                    let last = v.offsets_m.last().copied().unwrap_or(0.0);
                    let on = a.to_recording_time(v.t0_s);
                    let off = a.to_recording_time(v.t0_s + (length + last) / v.speed_mps);
                    for t in [on, off] {
                        c.draw_series(DashedLineSeries::new(
                            vec![(t, yr.0), (t, yr.1)],
                            3,
                            5,
                            GREY.stroke_width(1),
                        ))
                        .map_err(err)?;
                    }
                }
                entries.push(Entry {
                    colour: GREY,
                    width: 1,
                    dashed: true,
                    marker: false,
                    label: "first axle on, last axle off".into(),
                });
                if per_channel {
                    for text in ["Moses fitted each weighing", "channel; their sum is shown"] {
                        entries.push(Entry::line(WHITE, 1, text));
                    }
                }
            }
            Err(e) => {
                let title =
                    format!("{lane_word} {lane_ids} weighing signal ({channels}): no fit ({e})");
                let mut c =
                    chart(&p, &title, t_range, y_range([fit.measured.as_slice()]), "strain (µε)")?;
                c.draw_series(LineSeries::new(
                    decimate(&times, &fit.measured, MAX_POINTS),
                    BLACK.stroke_width(2),
                ))
                .map_err(err)?;
            }
        }
        draw_legend(&l, &entries)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

fn caption_height(cap: &[CaptionLine]) -> u32 {
    20 + cap
        .iter()
        .map(|l| if l.size > 18 { CAPTION_LINE_H + 6 } else { CAPTION_LINE_H })
        .sum::<u32>()
}

/// Height (px) of the figure for `a`.
pub fn height(a: &EventAnalysis, site: &Site, title: &str) -> u32 {
    caption_height(&caption(a, site, title))
        + 2 * SIGNAL_PANEL_H
        + VSSB_PANEL_H * a.lanes.len() as u32
        + FIT_PANEL_H * a.fits.len() as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_every_extreme_and_bounds_the_points() {
        let n = 20_000;
        let t: Vec<f64> = (0..n).map(|k| k as f64).collect();
        let mut y: Vec<f64> = (0..n).map(|k| (k as f64 * 0.01).sin()).collect();
        y[12_345] = 7.0;
        y[777] = -5.0;
        let d = decimate(&t, &y, 1000);
        assert!(d.len() <= 1000, "{} points", d.len());
        assert!(d.contains(&(12_345.0, 7.0)) && d.contains(&(777.0, -5.0)));
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0), "time order kept");
        assert_eq!(decimate(&t[..10], &y[..10], 1000).len(), 10, "short series untouched");
    }

    #[test]
    fn wrapping_respects_the_width_and_keeps_every_word() {
        let text = "one two three four five six seven eight nine ten";
        let lines = wrap(text, 15);
        assert!(lines.iter().all(|l| l.chars().count() <= 15 + 4), "{lines:?}");
        let words: Vec<&str> = lines.iter().flat_map(|l| l.split_whitespace()).collect();
        assert_eq!(words.join(" "), text);
    }
}
