#!/usr/bin/env bash
# One kernel-driver test group, as CTest runs it (label "kernel"): builds (or reuses) the guest,
# stages the test binaries with the shared libraries they need into a share folder, boots the
# guest on it and returns the guest's verdict.
# Usage: tests/kernel/run-tier.sh GROUP BIN_DIR [GUEST_DIR]
#   GROUP: gpio | v4l2 | serial | scan        BIN_DIR: the build's bin folder
# Exit 0 pass, 77 skipped (no QEMU / guest cannot be built here), anything else fails.
set -euo pipefail
group=$1
bin=$(realpath "$2")
here=$(cd "$(dirname "$0")" && pwd)
build=$(dirname "$bin")
guest=$(realpath -m "${3:-$build/kernel-guest}")
share="$build/kernel-share/$group"

# Building the guest needs apt and a few minutes once; parallel CTest runs share one build.
(
  flock 9
  "$here/build-guest.sh" "$guest"
) 9>"$build/.kernel-guest.lock" || exit $?

rm -rf "$share"
mkdir -p "$share/bin" "$share/lib" "$share/out"
# Binaries run in the guest through the host's dynamic loader and libraries (same Debian 12).
stage() {
  local b
  for b in "$@"; do
    cp "$b" "$share/bin/"
    ldd "$b" | awk '/=> \// {print $3} /^\s*\/lib.*ld-linux/ {print $1}' | while read -r lib; do
      [ -f "$share/lib/$(basename "$lib")" ] || cp -L "$lib" "$share/lib/"
    done
  done
  cp -L /lib64/ld-linux-x86-64.so.2 "$share/lib/"
}
run_in_guest() {  # ARGS of the guest_tests binary
  cat > "$share/run.sh" <<EOF
export ER_LOG=warn
echo "ER-GUEST-UPTIME \$(cat /proc/uptime)"
/mnt/host/lib/ld-linux-x86-64.so.2 --library-path /mnt/host/lib /mnt/host/bin/guest_tests $*
EOF
}

# A guest run only counts when every test it ran really ran: a skip inside the guest (a driver
# that did not load, a device that is not there) fails the group instead of passing quietly.
require_ran() {  # gtest JSON file
  /usr/bin/python3 - "$1" <<'PY'
import json, sys
try:
    j = json.load(open(sys.argv[1]))
except Exception as e:
    sys.exit(f"kernel-guest: no test report {sys.argv[1]}: {e}")
tests = [t for s in j["testsuites"] for t in s["testsuite"]]
skipped = [t["name"] for t in tests if t.get("result") == "SKIPPED"]
if not tests or skipped:
    sys.exit(f"kernel-guest: {sys.argv[1]}: {len(tests)} tests, skipped in the guest: {skipped}")
print(f"kernel-guest: {len(tests)} guest tests ran", file=sys.stderr)
PY
}

t0=$(date +%s.%N)
case "$group" in
  gpio)
    stage "$bin/guest_tests"
    run_in_guest "--gtest_filter='GuestGpio.*' --gtest_output=json:/mnt/host/out/gpio.json"
    "$here/run-guest.sh" "$guest" "$share" run.sh 600
    require_ran "$share/out/gpio.json"
    ;;
  v4l2)
    stage "$bin/guest_tests"
    run_in_guest "--gtest_filter='GuestV4l2.*' --gtest_output=json:/mnt/host/out/v4l2.json"
    "$here/run-guest.sh" "$guest" "$share" run.sh 600
    require_ran "$share/out/v4l2.json"
    ;;
  serial)
    stage "$bin/guest_tests"
    declare -A test=([clean]=CleanLinkHandshakeAndScan [lossy]=LossyLinkIsRiddenOut
                     [silent]=SilentBoardIsAFaultNotAHang [alarm]=AlarmMidScanIsReported)
    declare -A spec=([clean]="sim:grbl?seed=3" [lossy]="sim:grbl?drop=0.005&garble=0.03&seed=5"
                     [silent]="sim:grbl?silent_after_moves=3&seed=7" [alarm]="sim:grbl?alarm_after=2&seed=9")
    for c in clean lossy silent alarm; do
      # The simulator's defaults (3200 steps and 600 deg/s per turn) match the guest test's table.
      fifo="$share/out/$c.stdin"
      mkfifo "$fifo"
      "$bin/grbl_sim_host" "${spec[$c]}" --stats "$share/out/$c.board.json" \
        < "$fifo" > "$share/out/$c.pty" 2> "$share/out/$c.board.log" &
      sim=$!
      exec 8> "$fifo"  # held open: the simulator runs until this closes
      for _ in $(seq 50); do [ -s "$share/out/$c.pty" ] && break; sleep 0.1; done
      pty=$(head -1 "$share/out/$c.pty")
      [ -n "$pty" ] || { echo "kernel-guest: grbl_sim_host did not start: $(cat "$share/out/$c.board.log")" >&2; exit 1; }
      cat > "$share/run.sh" <<EOF
export ER_LOG=warn ER_GUEST_GRBL_CASE=$c
/mnt/host/lib/ld-linux-x86-64.so.2 --library-path /mnt/host/lib /mnt/host/bin/guest_tests --gtest_filter='GuestGrbl.${test[$c]}' --gtest_output=json:/mnt/host/out/serial-$c.json
EOF
      set +e
      "$here/run-guest.sh" "$guest" "$share" run.sh 600 -- -serial "$pty"
      rc=$?
      set -e
      exec 8>&-
      wait "$sim" || true
      echo "kernel-guest: serial case $c: exit $rc; board $(cat "$share/out/$c.board.json" 2>/dev/null)" >&2
      [ "$rc" = 0 ] || exit "$rc"
      require_ran "$share/out/serial-$c.json"
    done
    ;;
  scan)
    stage "$bin/guest_tests" "$bin/rigd" "$bin/guest_index_emu"
    "$here/guest-scan.sh" "$here" "$bin" "$guest" "$share"
    ;;
  *) echo "run-tier.sh: unknown group $group" >&2; exit 2 ;;
esac
echo "kernel-guest: group $group took $(echo "$(date +%s.%N) - $t0" | bc) s" >&2
