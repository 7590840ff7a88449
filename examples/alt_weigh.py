#!/usr/bin/env python3
"""An alternative bwim weighing stage in Python (iceoryx2 0.10.0 from PyPI).

Takes the place of `bwim-weigh` (`bwim run --external weigh`): subscribes to **event** and
**axles**, joins them by event id, publishes **vehicle** records (then the end-of-stream
marker), exactly as `bus/CONTRACT.md` describes. Method: the area method for the gross weight,
as `examples/rust/alt_weigh.rs`:

    GVW = v * integral(weighing signal dt) / integral(IL(x) dx)      [kN]

with the weighing signal the sum of the lane's weighing channels (microstrain) of the
baseline-removed event window and IL the lane's weighing influence line (microstrain per kN).

Usage:  python3 alt_weigh.py --site SITE.toml --prefix PREFIX
Prints `READY weigh` once its ports exist; exits 0 on SIGINT/SIGTERM, or after the end of stream
once its readers have left (its records live in its shared memory until they are read).
"""

import argparse
import ctypes
import sys
import time

try:
    import tomllib  # Python >= 3.11
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib  # type: ignore

import iceoryx2 as iox2

MAX_AXLES = 16
EVENT_SAMPLE_SENT = 1

# Flags (bus/CONTRACT.md, "Flags").
EVENT_END_OF_STREAM = 128
AXLES_LAST_OF_EVENT = 32
AXLES_NO_VEHICLE = 64
AXLES_END_OF_STREAM = 128
VEHICLE_WEIGHT_UNRELIABLE = 1
VEHICLE_MULTIPLE_PRESENCE = 8
VEHICLE_END_OF_STREAM = 16

# Longest wait for the readers after the end of stream (s): bwim_bus::linger::DEFAULT_LINGER.
LINGER_MAX_S = 3600.0

WEIGH = 3  # trace stage index


# --- The wire types, field by field as in bus/CONTRACT.md ("Byte layouts"). -----------------

class StageStamp(ctypes.Structure):
    _fields_ = [("in_ns", ctypes.c_uint64), ("out_ns", ctypes.c_uint64)]

    @staticmethod
    def type_name():
        return "bwim.stage_stamp.v1"


class Trace(ctypes.Structure):
    _fields_ = [("stamps", StageStamp * 6)]

    @staticmethod
    def type_name():
        return "bwim.trace.v1"


class EventHeader(ctypes.Structure):
    _fields_ = [
        ("event_id", ctypes.c_uint64),
        ("first_sample", ctypes.c_uint64),
        ("samples", ctypes.c_uint32),
        ("channels", ctypes.c_uint32),
        ("sample_rate_hz", ctypes.c_double),
        ("cutoff_hz", ctypes.c_double),
        ("filter_order", ctypes.c_uint32),
        ("flags", ctypes.c_uint32),
        ("stream_id", ctypes.c_uint32),
        ("epoch", ctypes.c_uint32),
        ("first_sample_wall_ns", ctypes.c_uint64),
        ("trace", Trace),
    ]

    @staticmethod
    def type_name():
        return "bwim.event.v1"


class AxleQuality(ctypes.Structure):
    _fields_ = [
        ("speed_spread_m_s", ctypes.c_float),
        ("peak_correlation", ctypes.c_float),
        ("min_prominence_ue", ctypes.c_float),
        ("confidence", ctypes.c_float),
        ("lateral_y_m", ctypes.c_float),
        ("reserved0", ctypes.c_float),
    ]

    @staticmethod
    def type_name():
        return "bwim.axle_quality.v2"


_IDENT = [
    ("event_id", ctypes.c_uint64),
    ("vehicle_index", ctypes.c_uint32),
    ("lane", ctypes.c_uint32),
    ("speed_m_s", ctypes.c_double),
    ("accel_m_s2", ctypes.c_double),
    ("t0_s", ctypes.c_double),
    ("axle_count", ctypes.c_uint32),
    ("flags", ctypes.c_uint32),
    ("axle_times_s", ctypes.c_double * MAX_AXLES),
    ("axle_offsets_m", ctypes.c_double * MAX_AXLES),
    ("axle_groups", ctypes.c_uint8 * MAX_AXLES),
    ("group_count", ctypes.c_uint32),
]


class AxlesRecord(ctypes.Structure):
    _fields_ = _IDENT + [
        ("unresolved_mask", ctypes.c_uint32),
        ("quality", AxleQuality),
        ("trace", Trace),
    ]

    @staticmethod
    def type_name():
        return "bwim.axles.v2"


class VehicleRecord(ctypes.Structure):
    _fields_ = _IDENT + [
        ("class_code", ctypes.c_uint32),
        ("quality", AxleQuality),
        ("t0_wall_ns", ctypes.c_uint64),
        ("axle_weights_kn", ctypes.c_double * MAX_AXLES),
        ("group_weights_kn", ctypes.c_double * MAX_AXLES),
        ("gvw_kn", ctypes.c_double),
        ("residual", ctypes.c_double),
        ("axle_flags", ctypes.c_uint32),
        ("unresolved_mask", ctypes.c_uint32),
        ("trace", Trace),
    ]

    @staticmethod
    def type_name():
        return "bwim.vehicle.v2"


assert ctypes.sizeof(EventHeader) == 160 and ctypes.sizeof(AxlesRecord) == 448
assert ctypes.sizeof(VehicleRecord) == 736


def now_ns():
    return time.clock_gettime_ns(time.CLOCK_MONOTONIC)


# --- The site: lanes, weighing channels, influence-line areas. --------------------------------

def lane_models(site_path):
    with open(site_path, "rb") as f:
        site = tomllib.load(f)
    lines = list(site.get("weigh", {}).get("influence_line", []))
    il_file = site.get("weigh", {}).get("influence_line_file")
    if il_file:
        import os
        with open(os.path.join(os.path.dirname(site_path), il_file), "rb") as f:
            lines += tomllib.load(f).get("influence_line", [])
    names = [c["name"] for c in site["channel"]]
    models = {}
    for lane in site["lane"]:
        il = next(l for l in lines if l["lane"] == lane["id"] and not l.get("channel"))
        area = sum(il["microstrain_per_kn"]) * il["dx_m"]
        models[lane["id"]] = ([names.index(n) for n in lane["weigh_channels"]], area)
    return models


# --- The stage. --------------------------------------------------------------------------------

def open_with_retry(builder_fn, what, timeout_s=60.0):
    """Services are created by whichever bwim process starts first: wait for them."""
    t0 = time.monotonic()
    while True:
        try:
            return builder_fn()
        except Exception as e:  # the service does not exist yet
            if time.monotonic() - t0 > timeout_s:
                raise RuntimeError(f"{what}: {e}") from e
            time.sleep(0.05)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--site", required=True)
    ap.add_argument("--prefix", default="bwim_")
    args = ap.parse_args()

    lanes = lane_models(args.site)
    config = iox2.config.global_config()
    config.global_cfg.prefix = iox2.FileName.new(args.prefix)
    node = iox2.NodeBuilder.new().config(config).create(iox2.ServiceType.Ipc)

    def pubsub(name, payload, header=None):
        b = node.service_builder(iox2.ServiceName.new(name)).publish_subscribe(payload)
        if header is not None:
            b = b.user_header(header)
        return open_with_retry(b.open, name)

    def events(name):
        return open_with_retry(node.service_builder(iox2.ServiceName.new(name)).event().open, name)

    ev = pubsub("bwim/event", iox2.Slice[ctypes.c_float], EventHeader)
    ax = pubsub("bwim/axles", AxlesRecord)
    ve = pubsub("bwim/vehicle", VehicleRecord)
    ev_sub, ax_sub = ev.subscriber_builder().create(), ax.subscriber_builder().create()
    ev_lis = events("bwim/event").listener_builder().create()
    ax_lis = events("bwim/axles").listener_builder().create()
    publisher = ve.publisher_builder().create()
    notifier = events("bwim/vehicle").notifier_builder().create()
    print("READY weigh", flush=True)

    pending_events = {}  # event id -> (integral per lane, trace)
    pending_axles = {}  # event id -> [AxlesRecord]
    ended = {"event": False, "axles": False}
    sent = 0

    def send(rec):
        sample = publisher.loan_uninit()
        sample = sample.write_payload(rec)
        sample.send()
        notifier.notify_with_custom_event_id(iox2.EventId.new(EVENT_SAMPLE_SENT))

    def on_event(sample):
        h = sample.user_header().contents
        if h.flags & EVENT_END_OF_STREAM:
            ended["event"] = True
            return
        n, dt = h.samples, 1.0 / h.sample_rate_hz
        values = sample.payload()
        integrals = {}
        for lane, (channels, _) in lanes.items():
            integrals[lane] = sum(values[c * n + i] for c in channels for i in range(n)) * dt
        trace = Trace()
        ctypes.memmove(ctypes.byref(trace), ctypes.byref(h.trace), ctypes.sizeof(Trace))
        pending_events[h.event_id] = (integrals, trace)

    def on_axles(sample):
        a = AxlesRecord()
        ctypes.memmove(ctypes.byref(a), sample.payload(), ctypes.sizeof(AxlesRecord))
        if a.flags & AXLES_END_OF_STREAM:
            ended["axles"] = True
            return
        pending_axles.setdefault(a.event_id, []).append(a)

    def weigh_ready():
        nonlocal sent
        for eid in [e for e, recs in pending_axles.items()
                    if e in pending_events and any(r.flags & AXLES_LAST_OF_EVENT for r in recs)]:
            integrals, etrace = pending_events.pop(eid)
            t_join = now_ns()  # the join became complete: our "in" stamp
            vehicles = [r for r in pending_axles.pop(eid) if not r.flags & AXLES_NO_VEHICLE]
            total_axles = sum(max(v.axle_count, 1) for v in vehicles)
            for v in vehicles:
                rec = VehicleRecord()
                for name, _ in _IDENT:
                    setattr(rec, name, getattr(v, name))
                rec.flags = 0
                rec.quality = v.quality
                rec.axle_flags = v.flags
                rec.unresolved_mask = v.unresolved_mask
                if v.lane in lanes:
                    gvw = abs(v.speed_m_s) * integrals[v.lane] / lanes[v.lane][1]
                    if len(vehicles) > 1:
                        gvw *= max(v.axle_count, 1) / total_axles
                        rec.flags |= VEHICLE_MULTIPLE_PRESENCE | VEHICLE_WEIGHT_UNRELIABLE
                    rec.gvw_kn = gvw
                else:
                    rec.flags |= VEHICLE_WEIGHT_UNRELIABLE
                # Trace: the axles record's stamps, the event's where unset, then ours.
                rec.trace = v.trace
                for i in range(6):
                    s, e = rec.trace.stamps[i], etrace.stamps[i]
                    s.in_ns = s.in_ns or e.in_ns
                    s.out_ns = s.out_ns or e.out_ns
                rec.trace.stamps[WEIGH].in_ns = t_join
                rec.trace.stamps[WEIGH].out_ns = now_ns()
                send(rec)
                sent += 1

    waitset = iox2.WaitSetBuilder.new().create(iox2.ServiceType.Ipc)
    g_ev = waitset.attach_notification(ev_lis)
    g_ax = waitset.attach_notification(ax_lis)
    first = True
    while not (ended["event"] and ended["axles"]):
        result = waitset.wait_and_process_with_timeout(
            iox2.Duration.from_millis(0 if first else 200))
        first = False
        if isinstance(result, tuple):
            _, result = result
        if result in (iox2.WaitSetRunResult.Interrupt, iox2.WaitSetRunResult.TerminationRequest):
            break
        # Notifications first, then data (a sample sent after the drain re-arms the listener).
        ev_lis.try_wait()
        ax_lis.try_wait()
        while (s := ev_sub.receive()) is not None:
            on_event(s)
            s.delete()
        while (s := ax_sub.receive()) is not None:
            on_axles(s)
            s.delete()
        weigh_ready()
    del g_ev, g_ax
    if ended["event"] and ended["axles"]:
        end = VehicleRecord()
        end.flags = VEHICLE_END_OF_STREAM
        send(end)
        # The records live in this publisher's shared memory: stay until every reader (the
        # `bwim run` monitor, a recorder) has taken them and left, as every bwim stage does
        # (bus/CONTRACT.md, "End of stream"); leaving at once can lose them.
        t0 = time.monotonic()
        while (ve.dynamic_config.number_of_subscribers > 0
               and time.monotonic() - t0 < LINGER_MAX_S):
            try:
                node.wait(iox2.Duration.from_millis(20))
            except iox2.NodeWaitFailure:  # SIGINT/SIGTERM
                break
    print(f"alt_weigh.py: {sent} vehicles; {len(pending_events)} events and "
          f"{len(pending_axles)} axle sets unjoined", file=sys.stderr)


if __name__ == "__main__":
    main()
