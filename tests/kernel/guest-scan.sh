#!/usr/bin/env bash
# The whole-scan group of the kernel-driver tests: rigd in the guest runs a colour scan twice —
# a stepper table on gpio-sim lines, homed on an index line that the index-sensor emulator
# (guest_index_emu, a background process following the STEP/DIR edges) drives, started by a
# press of the button line (driven through gpio-sim's pull attribute, debounced by rigd, then
# SIGTERM once the scan is done), then a GRBL
# table on the UART (/dev/ttyS1, the GRBL simulator on the host at the other end) with --scan —
# with lights on gpio-sim lines and the vivid camera, spooling to the shared folder. The host then ingests both spools (etex receive --from-spool)
# and `etex info` must find each capture sound and complete.
# Usage: guest-scan.sh TESTS_KERNEL_DIR BIN_DIR GUEST_DIR SHARE
set -euo pipefail
here=$1 bin=$2 guest=$3 share=$4
src=$(cd "$here/../.." && pwd)
mkdir -p "$share/cfg" "$share/spool"

# The two rig-configs, derived from the simulated rig's so the calibration and profiles match.
/usr/bin/python3 - "$src/rig-config/sim.json" "$share/cfg" <<'EOF'
import json, sys
base = json.load(open(sys.argv[1]))
lines = {"step": 0, "dir": 1, "enable": 2, "laser_left": 4, "light0": 5, "light1": 6, "led": 8,
         "laser_right": 9}
def rig(name, table):
    c = json.loads(json.dumps(base))
    c["name"] = name
    c["lines"] = {k: {"backend": "gpiod", "chip": "gpiochip0", "offset": o, "direction": "output",
                      **({"active_low": True} if k == "enable" else {})} for k, o in lines.items()}
    c["turntable"] = table
    c["camera"].update({"backend": "v4l2", "device": "/dev/video0", "width": 640, "height": 480,
                        "pixel_format": "RGB24", "timeout_ms": 5000.0})
    c.pop("button", None)
    if table["backend"] == "stepper":
        c["lines"]["index"] = {"backend": "gpiod", "chip": "gpiochip0", "offset": 3,
                               "direction": "input"}
        c["lines"]["button"] = {"backend": "gpiod", "chip": "gpiochip0", "offset": 7,
                                "direction": "input", "active_low": True, "bias": "pull-up"}
        c["button"] = {"line": "button", "debounce_ms": 30.0, "long_press_ms": 1500.0}
    c["profiles"] = {"default": {"passes": [{"pass": "colour", "count": 8, "step_deg": 45.0,
                                           "lights": [0, 1]}]}}
    c["uplink"]["spool_dir"] = "/mnt/host/spool"
    c.pop("sim", None)
    return c
# Whole steps (1.8 deg) and 20 steps/s at most: the index emulator wakes from trace_pipe
# milliseconds to tens of milliseconds after an edge under TCG, and must stay within a step
# interval of the motor. The 10 ms STEP high time delays the stepper's index reads while homing;
# a 2-step index tolerance (4 deg) absorbs a late emulator, never a real slip of more.
stepper = {"backend": "stepper", "step_line": "step", "dir_line": "dir", "enable_line": "enable",
           "index_line": "index", "steps_per_rev": 200, "microsteps": 1, "gear_ratio": 1.0,
           "max_speed_dps": 36.0, "accel_dps2": 72.0, "pulse_us": 10000.0, "settle_ms": 50.0,
           "index_tolerance_deg": 4.0}
grbl = {"backend": "grbl", "port": "/dev/ttyS1", "baud": 115200, "axis": "X",
        "steps_per_rev": 200, "microsteps": 16, "gear_ratio": 1.0, "units_per_degree": 1.0,
        "max_speed_dps": 600.0, "accel_dps2": 1000.0, "settle_ms": 50.0}
for n, t in (("guest-stepper", stepper), ("guest-grbl", grbl)):
    json.dump(rig(n, t), open(f"{sys.argv[2]}/{n}.json", "w"), indent=2)
EOF

for cfg in guest-stepper guest-grbl; do
  "$bin/rigd" --config "$share/cfg/$cfg.json" --check-config >/dev/null ||
    { echo "kernel-guest: $cfg.json does not validate:"; "$bin/rigd" --config "$share/cfg/$cfg.json" --check-config; exit 1; } >&2
done

cat > "$share/run.sh" <<'EOF'
export ER_LOG=info
ld=/mnt/host/lib/ld-linux-x86-64.so.2
run_rigd() { $ld --library-path /mnt/host/lib /mnt/host/bin/rigd "$@"; }
rc=0
# 1. Stepper table on gpio-sim, started from the button: rigd waits, a short press (pull-down
#    for about a second through gpio-sim, with contact chatter first; busybox sleeps whole
#    seconds, and a long press is 1.5 s) starts the default profile.
log=/mnt/host/out/guest-stepper.log
# The emulated table: 200 steps a turn, index asserted within 3 steps of 0, powered on 15 steps
# below it (rigd homes from there).
emu_log=/mnt/host/out/index-emu.log
$ld --library-path /mnt/host/lib /mnt/host/bin/guest_index_emu 0 1 3 200 3 -15 > $emu_log 2>&1 &
emu=$!
i=0
while ! grep -q "index-emu: running" $emu_log && [ $i -lt 60 ]; do sleep 1; i=$((i+1)); done
grep -q "index-emu: running" $emu_log || { echo "the index emulator did not start:"; cat $emu_log; exit 1; }
# Started directly (not through the shell function), so $! is rigd itself and gets the SIGTERM.
$ld --library-path /mnt/host/lib /mnt/host/bin/rigd --config /mnt/host/cfg/guest-stepper.json > $log 2>&1 &
pid=$!
i=0
while ! grep -q "waiting for the button" $log && [ $i -lt 120 ]; do sleep 1; i=$((i+1)); done
pull=$(ls -d /sys/devices/platform/gpio-sim.0/gpiochip*/sim_gpio7)/pull
for b in 1 2 3; do echo pull-down > $pull; echo pull-up > $pull; done
echo pull-down > $pull; sleep 1; echo pull-up > $pull
i=0
# The sequencer logs its state changes at once (rigd's summary line comes at exit).
while ! grep -q -- "-> done" $log && [ $i -lt 300 ]; do sleep 1; i=$((i+1)); done
kill -TERM $pid
wait $pid
r=$?
echo "rigd guest-stepper (button) exit $r"
tail -3 $log
kill -TERM $emu
wait $emu
cat $emu_log
grep -q -- "-> done" $log || rc=1
# Homed on the emulated index, and the once-per-revolution check found nothing to correct.
grep -q -- "-> homing" $log && ! grep -q "no homing" $log || { echo "the stepper did not home"; rc=1; }
! grep -q "steps lost" $log || { echo "the index check corrected the count: $(grep "steps lost" $log)"; rc=1; }
n=$(sed -n 's/.* \([0-9]*\) index changes.*/\1/p' $emu_log)
[ "${n:-0}" -ge 5 ] || { echo "the index changed ${n:-0} times: homing alone makes 4, the return pass 1 more"; rc=1; }
[ $(grep -c "\[seq\] session .*: profile" $log) = 1 ] || { echo "expected exactly one scan from one press"; rc=1; }
# 2. GRBL table on the UART, run at once with --scan.
log=/mnt/host/out/guest-grbl.log
run_rigd --config /mnt/host/cfg/guest-grbl.json --scan default --drain-timeout 1 > $log 2>&1
r=$?
echo "rigd guest-grbl exit $r"
tail -3 $log
# No network in the guest: the frames stay in the spool, which is the point.
grep -q "complete:" $log || rc=1
exit $rc
EOF

fifo="$share/out/grbl.stdin"
mkfifo "$fifo"
"$bin/grbl_sim_host" "sim:grbl?seed=11" --stats "$share/out/grbl.board.json" \
  < "$fifo" > "$share/out/grbl.pty" 2> "$share/out/grbl.board.log" &
sim=$!
exec 8> "$fifo"
for _ in $(seq 50); do [ -s "$share/out/grbl.pty" ] && break; sleep 0.1; done
pty=$(head -1 "$share/out/grbl.pty")
[ -n "$pty" ] || { echo "kernel-guest: grbl_sim_host did not start" >&2; exit 1; }
set +e
"$here/run-guest.sh" "$guest" "$share" run.sh 900 -- -serial "$pty"
rc=$?
set -e
exec 8>&-
wait "$sim" || true
cat "$share/out/guest-stepper.log" "$share/out/guest-grbl.log" 2>/dev/null | grep -E "session|fault|error" | tail -8 >&2 || true
[ "$rc" = 0 ] || { echo "kernel-guest: the guest scan failed (exit $rc)" >&2; exit "$rc"; }

# The stepper scan's session end must record 0 missed steps (rigd prints its summary only with
# --scan; the button-started scan's record is in the spool).
sid=$(sed -n 's/.*session \([0-9A-Za-z-]*\): profile.*/\1/p' "$share/out/guest-stepper.log" | head -1)
grep -aq '"missed_steps":0,' "$share/spool/$sid"/*.msg 2>/dev/null ||
  { echo "kernel-guest: the stepper session ${sid:-?} does not record 0 missed steps" >&2; exit 1; }
echo "kernel-guest: the stepper scan homed on the emulated index; 0 missed steps" >&2

# The host's side: ingest the spools, then every capture must be sound and complete.
"$bin/etex" receive --from-spool "$share/spool" --out "$share/datasets" | tee "$share/out/ingest.log" >&2
n=0
for d in "$share"/datasets/*/; do
  "$bin/etex" info "$d" >&2 || { echo "kernel-guest: etex info found problems in $d" >&2; exit 1; }
  n=$((n + 1))
done
[ "$n" = 2 ] || { echo "kernel-guest: expected 2 captures, found $n" >&2; exit 1; }
echo "kernel-guest: both guest scans ingested and complete" >&2
