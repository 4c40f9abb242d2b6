#!/usr/bin/env python3
"""An independent MAVLink peer for `alight fly`: pymavlink (PyPI) plays a PX4 vehicle on the
ground and checks what alight sends.

    python3 scripts/pymavlink_vehicle.py PORT [SECONDS]

Binds udpin:127.0.0.1:PORT as system 1, component 1 (a PX4 autopilot), streams HEARTBEAT
(1 Hz) and ODOMETRY (50 Hz, at rest), answers TIMESYNC requests and PARAM_REQUEST_READ
(COM_OF_LOSS_T = 1), accepts every COMMAND_LONG and reports OFFBOARD in its heartbeat once asked
for it. After SECONDS (default 4) it checks:

- alight's HEARTBEAT: MAV_TYPE_ONBOARD_CONTROLLER, MAV_AUTOPILOT_INVALID, component 191;
- SET_ATTITUDE_TARGET: at least 40 Hz, normalised quaternions, thrust in [0, 1], the PX4 type
  mask (roll and pitch rates ignored: 3), addressed to system 1 component 1;
- the order: the parameter read (COM_OF_LOSS_T) before the first attitude target, the OFFBOARD
  request (MAV_CMD_DO_SET_MODE 1, 6, 0) no sooner than 1 s after the
  first attitude target, an arm request, SET_MESSAGE_INTERVAL for ODOMETRY, TIMESYNC requests.

Prints one line per check and exits 1 if any fails.
"""
import math
import os
import sys
import time

os.environ["MAVLINK20"] = "1"  # ODOMETRY (331) needs MAVLink 2
from pymavlink import mavutil  # noqa: E402


def main():
    port = int(sys.argv[1])
    seconds = float(sys.argv[2]) if len(sys.argv) > 2 else 4.0
    m = mavutil.mavlink_connection(
        f"udpin:127.0.0.1:{port}", source_system=1, source_component=1, dialect="common"
    )
    mav = m.mav
    start = time.monotonic()
    boot = start - 12.0
    offboard = False
    next_odometry = next_heartbeat = start
    targets, heartbeats, modes, arms, intervals, syncs = [], [], [], [], [], 0
    params = []
    while time.monotonic() - start < seconds:
        now = time.monotonic()
        if now >= next_heartbeat and getattr(m, "clients", None):
            next_heartbeat += 1.0
            custom = (6 << 16) if offboard else (3 << 16)
            mav.heartbeat_send(
                mavutil.mavlink.MAV_TYPE_HEXAROTOR,
                mavutil.mavlink.MAV_AUTOPILOT_PX4,
                mavutil.mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                custom,
                mavutil.mavlink.MAV_STATE_ACTIVE,
            )
        if now >= next_odometry and getattr(m, "clients", None):
            next_odometry += 0.02
            usec = int((now - boot) * 1e6)
            nan = [float("nan")] * 21
            mav.odometry_send(
                usec, mavutil.mavlink.MAV_FRAME_LOCAL_NED, mavutil.mavlink.MAV_FRAME_BODY_FRD,
                0.0, 0.0, -0.2, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, nan, nan,
            )
        msg = m.recv_match(blocking=True, timeout=0.002)
        if msg is None:
            continue
        t = time.monotonic() - start
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            heartbeats.append((msg.type, msg.autopilot, msg.get_srcComponent()))
        elif kind == "SET_ATTITUDE_TARGET":
            targets.append((t, msg))
        elif kind == "TIMESYNC" and msg.tc1 == 0:
            syncs += 1
            mav.timesync_send(int((time.monotonic() - boot) * 1e9), msg.ts1)
        elif kind == "PARAM_REQUEST_READ":
            name = msg.param_id.rstrip("\x00") if isinstance(msg.param_id, str) else msg.param_id
            params.append((t, name))
            if name == "COM_OF_LOSS_T":
                mav.param_value_send(
                    b"COM_OF_LOSS_T", 1.0, mavutil.mavlink.MAV_PARAM_TYPE_REAL32, 1, 0
                )
        elif kind == "COMMAND_LONG":
            if msg.command == mavutil.mavlink.MAV_CMD_DO_SET_MODE:
                modes.append((t, msg.param1, msg.param2, msg.param3))
                offboard = offboard or msg.param2 == 6
            elif msg.command == mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
                arms.append((t, msg.param1))
            elif msg.command == mavutil.mavlink.MAV_CMD_SET_MESSAGE_INTERVAL:
                intervals.append(int(msg.param1))
            mav.command_ack_send(msg.command, mavutil.mavlink.MAV_RESULT_ACCEPTED)

    failures = 0

    def check(ok, what):
        nonlocal failures
        print(("ok   " if ok else "FAIL ") + what)
        failures += 0 if ok else 1

    check(
        bool(heartbeats)
        and all(h == (mavutil.mavlink.MAV_TYPE_ONBOARD_CONTROLLER,
                      mavutil.mavlink.MAV_AUTOPILOT_INVALID, 191) for h in heartbeats),
        f"heartbeat: onboard controller, autopilot invalid, component 191 ({heartbeats[:1]})",
    )
    check(len(targets) > 10, f"attitude targets: {len(targets)}")
    if len(targets) > 10:
        span = targets[-1][0] - targets[0][0]
        rate = (len(targets) - 1) / span if span > 0 else 0.0
        check(rate >= 40.0, f"attitude target rate {rate:.1f} Hz (≥ 40)")
        norms = [math.sqrt(sum(q * q for q in m.q)) for _, m in targets]
        check(all(abs(n - 1.0) < 1e-3 for n in norms),
              f"quaternions normalised (worst {max(abs(n - 1) for n in norms):.1e})")
        check(all(0.0 <= m.thrust <= 1.0 for _, m in targets), "thrust in [0, 1]")
        check(all(m.type_mask == 3 for _, m in targets), "type mask 3 (PX4: roll, pitch rates ignored)")
        check(all((m.target_system, m.target_component) == (1, 1) for _, m in targets),
              "addressed to system 1, component 1")
        first = targets[0][0]
        asked = [t for t, n in params if n == "COM_OF_LOSS_T"]
        check(bool(asked) and asked[0] < first,
              f"COM_OF_LOSS_T read before the first target ({asked[:1]}, first target {first:.2f} s)")
        check(bool(modes) and modes[0][0] - first >= 1.0,
              f"OFFBOARD requested {modes[0][0] - first if modes else float('nan'):.2f} s after the first target (≥ 1 s)")
        check(bool(modes) and modes[0][1:] == (1.0, 6.0, 0.0), f"DO_SET_MODE params {modes[:1]}")
    check(any(p == 1.0 for _, p in arms), f"arm requested ({arms[:1]})")
    check(331 in intervals, f"SET_MESSAGE_INTERVAL for ODOMETRY ({intervals})")
    check(syncs > 2, f"TIMESYNC requests: {syncs}")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
