#!/usr/bin/env bash
# Boots the kernel-driver test guest (tests/kernel/build-guest.sh) under QEMU and runs one script
# of SHARE in it; SHARE is the guest's /mnt/host (9p, read-write). The guest has no network.
# Usage: tests/kernel/run-guest.sh GUEST_DIR SHARE SCRIPT [TIMEOUT_S] [-- extra qemu args]
# Exit: the script's exit code; 77 when QEMU or the guest is missing; 124 on timeout.
set -euo pipefail
guest=$1 share=$2 script=$3 timeout_s=${4:-300}
shift 3; [ $# -gt 0 ] && [ "$1" != "--" ] && shift
[ "${1:-}" = "--" ] && shift
command -v qemu-system-x86_64 >/dev/null || { echo "kernel-guest: no qemu-system-x86_64" >&2; exit 77; }
[ -f "$guest/vmlinuz" ] && [ -f "$guest/initrd.gz" ] || { echo "kernel-guest: no guest in $guest" >&2; exit 77; }
log="$share/console.log"
start=$(date +%s.%N)
# TCG only: KVM is not reliable on these machines (and often absent).
set +e
timeout --kill-after=10 "$timeout_s" qemu-system-x86_64 -machine q35 -accel tcg -cpu max -m 1024 -smp 2 \
  -kernel "$guest/vmlinuz" -initrd "$guest/initrd.gz" \
  -append "console=ttyS0 panic=-1 loglevel=4 er.run=$script" \
  -nographic -serial mon:stdio -no-reboot -nic none \
  -virtfs "local,path=$share,mount_tag=host,security_model=none,id=host" \
  "$@" > "$log" 2>&1
qrc=$?
set -e
end=$(date +%s.%N)
echo "kernel-guest: $script: QEMU ran $(echo "$end - $start" | bc) s" >&2
[ $qrc = 124 ] && { echo "kernel-guest: timeout after $timeout_s s; console in $log" >&2; tail -20 "$log" >&2; exit 124; }
rc=$(sed -n 's/^ER-GUEST-EXIT \([0-9]*\).*/\1/p' "$log" | tr -d '\r' | tail -1)
if [ -z "$rc" ]; then
  echo "kernel-guest: the guest did not report (QEMU exit $qrc); console in $log" >&2
  tail -30 "$log" >&2
  exit 1
fi
grep -a "ER-GUEST:" "$log" >&2 || true
exit "$rc"
