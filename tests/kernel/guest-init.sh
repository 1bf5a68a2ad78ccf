#!/bin/sh
# /init of the kernel-driver test guest: loads the drivers, creates a gpio-sim chip, mounts the
# host's share (9p) at /mnt/host, runs the script named by er.run= (a path inside the share) and
# reports its exit code on the console as "ER-GUEST-EXIT <rc>", then powers off.
export PATH=/bin:/sbin
mount -t proc proc /proc
mount -t sysfs sysfs /sys
mount -t devtmpfs devtmpfs /dev
mount -t tmpfs tmpfs /tmp
for m in $(cat /lib/modules/order); do
  insmod "/lib/modules/$m" || echo "ER-GUEST: insmod $m failed"
done
mount -t configfs configfs /sys/kernel/config
mount -t tracefs tracefs /sys/kernel/tracing 2>/dev/null || true
# One gpio-sim bank of 16 lines (the rig's step, dir, enable, index, two lasers, lights, button, LED).
g=/sys/kernel/config/gpio-sim/rig
mkdir -p $g/bank0 && echo 16 > $g/bank0/num_lines && echo rig-bank0 > $g/bank0/label && echo 1 > $g/live ||
  echo "ER-GUEST: gpio-sim setup failed"
mkdir -p /mnt/host
mount -t 9p -o trans=virtio,version=9p2000.L,msize=262144 host /mnt/host || echo "ER-GUEST: 9p mount failed"
run=$(sed -n 's/.*er\.run=\([^ ]*\).*/\1/p' /proc/cmdline)
rc=99
if [ -n "$run" ] && [ -f "/mnt/host/$run" ]; then
  echo "ER-GUEST-START $run"
  (cd /mnt/host && sh "/mnt/host/$run")
  rc=$?
else
  echo "ER-GUEST: no script er.run=$run in the share"
fi
sync
echo "ER-GUEST-EXIT $rc"
poweroff -f
