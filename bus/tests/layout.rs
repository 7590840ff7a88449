//! The byte layout of every wire type, measured with `offset_of!`/`size_of`, must equal the
//! tables in CONTRACT.md (so the document other languages follow cannot drift), and the type
//! names must be the versioned ones.

use std::mem::{align_of, offset_of, size_of};

use bwim_bus::iceoryx2::prelude::ZeroCopySend;
use bwim_bus::{
    AxleQuality, AxlesRecord, EventHeader, MAX_AXLES, RawHeader, StageStamp, TRACE_STAGES, Trace,
    VehicleRecord,
};

#[derive(Debug, PartialEq, Eq, Clone)]
struct Field {
    name: String,
    offset: usize,
    size: usize,
    ty: String,
}

#[derive(Debug, PartialEq, Eq, Clone)]
struct Layout {
    rust: String,
    type_name: String,
    size: usize,
    align: usize,
    fields: Vec<Field>,
}

macro_rules! layout {
    ($t:ty, $( $f:ident : $ty:expr ),* $(,)?) => {{
        let fields = vec![$(Field {
            name: stringify!($f).to_string(),
            offset: offset_of!($t, $f),
            size: size_of_field(|v: &$t| &v.$f),
            ty: $ty.to_string(),
        }),*];
        Layout {
            rust: stringify!($t).to_string(),
            // SAFETY: `type_name` is `unsafe` only because implementors promise a matching
            // layout across languages; calling it just returns the derive's string literal.
            type_name: unsafe { <$t as ZeroCopySend>::type_name() }.to_string(),
            size: size_of::<$t>(),
            align: align_of::<$t>(),
            fields,
        }
    }};
}

fn size_of_field<T, F>(_: fn(&T) -> &F) -> usize {
    size_of::<F>()
}

fn measured() -> Vec<Layout> {
    let a = format!("[f64; {MAX_AXLES}]");
    let g = format!("[u8; {MAX_AXLES}]");
    vec![
        layout!(StageStamp, in_ns: "u64", out_ns: "u64"),
        layout!(Trace, stamps: format!("[StageStamp; {TRACE_STAGES}]")),
        layout!(RawHeader,
            stream_id: "u32", channels: "u32", sequence: "u64", first_sample: "u64",
            samples: "u32", epoch: "u32", sample_rate_hz: "f64", last_sample_mono_ns: "u64",
            first_sample_wall_ns: "u64", trace: "Trace"),
        layout!(EventHeader,
            event_id: "u64", first_sample: "u64", samples: "u32", channels: "u32",
            sample_rate_hz: "f64", cutoff_hz: "f64", filter_order: "u32", flags: "u32",
            stream_id: "u32", epoch: "u32", first_sample_wall_ns: "u64", trace: "Trace"),
        layout!(AxleQuality,
            speed_spread_m_s: "f32", peak_correlation: "f32", min_prominence_ue: "f32",
            confidence: "f32", lateral_y_m: "f32", reserved0: "f32"),
        layout!(AxlesRecord,
            event_id: "u64", vehicle_index: "u32", lane: "u32", speed_m_s: "f64",
            accel_m_s2: "f64", t0_s: "f64", axle_count: "u32", flags: "u32",
            axle_times_s: a, axle_offsets_m: a, axle_groups: g, group_count: "u32",
            unresolved_mask: "u32", quality: "AxleQuality", trace: "Trace"),
        layout!(VehicleRecord,
            event_id: "u64", vehicle_index: "u32", lane: "u32", speed_m_s: "f64",
            accel_m_s2: "f64", t0_s: "f64", axle_count: "u32", flags: "u32",
            axle_times_s: a, axle_offsets_m: a, axle_groups: g, group_count: "u32",
            class_code: "u32", quality: "AxleQuality", t0_wall_ns: "u64",
            axle_weights_kn: a, group_weights_kn: a, gvw_kn: "f64", residual: "f64",
            axle_flags: "u32", unresolved_mask: "u32", trace: "Trace"),
    ]
}

/// Parses CONTRACT.md: a heading ``### `Rust` — `type.name`, N bytes, align A`` followed by
/// a table `| offset | size | field | type |`.
fn documented() -> Vec<Layout> {
    let text = include_str!("../CONTRACT.md");
    let mut out: Vec<Layout> = Vec::new();
    for line in text.lines() {
        if let Some(rest) = line.strip_prefix("### `") {
            let parts: Vec<&str> = rest.split('`').collect();
            let nums: Vec<usize> =
                rest.split(|c: char| !c.is_ascii_digit()).filter_map(|s| s.parse().ok()).collect();
            let (size, align) = (nums[nums.len() - 2], nums[nums.len() - 1]);
            out.push(Layout {
                rust: parts[0].to_string(),
                type_name: parts[2].to_string(),
                size,
                align,
                fields: Vec::new(),
            });
        } else if let Some(last) = out.last_mut()
            && line.starts_with("| ")
        {
            let cells: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
            if let (Ok(offset), Ok(size)) = (cells[0].parse(), cells[1].parse()) {
                last.fields.push(Field {
                    offset,
                    size,
                    name: cells[2].trim_matches('`').to_string(),
                    ty: cells[3].trim_matches('`').to_string(),
                });
            }
        }
    }
    out
}

#[test]
fn contract_md_matches_the_types() {
    let doc = documented();
    let real = measured();
    assert_eq!(doc.len(), real.len(), "CONTRACT.md documents {} types", doc.len());
    for (d, r) in doc.iter().zip(&real) {
        assert_eq!(d, r, "CONTRACT.md vs code for {}", r.rust);
    }
}

#[test]
fn no_implicit_padding() {
    for l in measured() {
        let mut end = 0;
        for f in &l.fields {
            assert_eq!(f.offset, end, "{}: gap before `{}`", l.rust, f.name);
            end = f.offset + f.size;
        }
        assert_eq!(end, l.size, "{}: tail padding", l.rust);
        assert_eq!(l.size % l.align, 0);
    }
}

#[test]
fn type_names_are_versioned() {
    let names: Vec<String> = measured().into_iter().map(|l| l.type_name).collect();
    assert_eq!(
        names,
        [
            "bwim.stage_stamp.v1",
            "bwim.trace.v1",
            "bwim.raw.v1",
            "bwim.event.v1",
            "bwim.axle_quality.v2",
            "bwim.axles.v2",
            "bwim.vehicle.v2"
        ]
    );
}

/// Prints the tables for CONTRACT.md (`cargo test -p bwim-bus --test layout -- --ignored
/// --nocapture print_tables`).
#[test]
#[ignore]
fn print_tables() {
    for l in measured() {
        println!("### `{}` — `{}`, {} bytes, align {}\n", l.rust, l.type_name, l.size, l.align);
        println!("| offset | size | field | type |\n|---:|---:|---|---|");
        for f in &l.fields {
            println!("| {} | {} | `{}` | `{}` |", f.offset, f.size, f.name, f.ty);
        }
        println!();
    }
}
