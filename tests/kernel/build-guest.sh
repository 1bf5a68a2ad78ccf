#!/usr/bin/env bash
# Builds the QEMU guest the kernel-driver tests run in, from Debian 12 packages only, and caches
# it in OUT (default build/kernel-guest): the Debian kernel image, the modules the tests need
# (configfs, vivid and its dependencies, 9p over virtio), gpio-sim built out of tree from
# Debian's linux-source-6.1 (Debian's kernel does not ship it), and a busybox initramfs whose
# /init loads them and runs the command given on the kernel command line.
# Usage: tests/kernel/build-guest.sh [OUT]     Exit 0 built (or cached), 77 cannot be built here.
set -euo pipefail
KVER=6.1.0-58-amd64
out=$(realpath -m "${1:-build/kernel-guest}")
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$out"
stamp="$out/.built-$KVER-$(sha1sum "$0" "$here/guest-init.sh" | sha1sum | cut -c1-12)"
[ -f "$stamp" ] && exit 0

skip() { echo "kernel-guest: cannot build the guest: $*" >&2; exit 77; }
pkgs=(qemu-system-x86 busybox-static linux-source-6.1 "linux-headers-$KVER" kmod cpio xz-utils
      bc flex bison)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo=""
  [ "$(id -u)" != 0 ] && { command -v sudo >/dev/null || skip "need root or sudo for ${missing[*]}"; sudo=sudo; }
  echo "kernel-guest: installing ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  { $sudo apt-get update -qq && $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null; } ||
    skip "apt-get could not install ${missing[*]}"
fi

# The kernel image package is only unpacked, never installed on the host.
work="$out/work"
rm -rf "$work"; mkdir -p "$work"
( cd "$work" && apt-get download "linux-image-$KVER" >/dev/null 2>&1 ) || skip "apt-get download linux-image-$KVER failed"
dpkg-deb -x "$work"/linux-image-"$KVER"_*.deb "$work/root"
cp "$work/root/boot/vmlinuz-$KVER" "$out/vmlinuz"
/sbin/depmod -b "$work/root" "$KVER"

# gpio-sim, out of tree: the kernel does not export irq_to_desc, so the one call irq_sim.c makes
# through it becomes generic_handle_irq_safe (same effect for a simple interrupt).
mkdir -p "$work/gsim" "$work/mod"
tar -xJf /usr/src/linux-source-6.1.tar.xz -C "$work/gsim" --strip-components=1 \
  linux-source-6.1/drivers/gpio/gpio-sim.c linux-source-6.1/drivers/gpio/gpiolib.h \
  linux-source-6.1/kernel/irq/irq_sim.c
cp "$work/gsim/drivers/gpio/gpio-sim.c" "$work/gsim/drivers/gpio/gpiolib.h" \
   "$work/gsim/kernel/irq/irq_sim.c" "$work/mod/"
sed -i 's/handle_simple_irq(irq_to_desc(irqnum));/generic_handle_irq_safe(irqnum);/' "$work/mod/irq_sim.c"
grep -q generic_handle_irq_safe "$work/mod/irq_sim.c" || skip "irq_sim.c did not take the patch"
printf 'obj-m := gpio-sim-mod.o\ngpio-sim-mod-y := gpio-sim.o irq_sim.o\n' > "$work/mod/Kbuild"
make -s -C "/usr/src/linux-headers-$KVER" M="$work/mod" modules >/dev/null 2>&1 || skip "gpio-sim module build failed"

# initramfs: busybox, the modules in load order, /init.
ir="$work/initramfs"
mkdir -p "$ir"/{bin,sbin,dev,proc,sys,mnt,tmp,lib/modules}
cp /bin/busybox "$ir/bin/busybox"
for a in sh mount umount mkdir echo cat ls insmod poweroff sleep grep sed ln chmod mknod dmesg seq head tr; do
  ln -sf busybox "$ir/bin/$a"
done
: > "$ir/lib/modules/order"
for m in configfs virtio_pci 9pnet_virtio 9p vivid; do
  /sbin/modprobe -d "$work/root" -S "$KVER" --show-depends "$m" | awk '$1 == "insmod" {print $2}'
done | awk '!seen[$0]++' | while read -r ko; do
  cp "$ko" "$ir/lib/modules/"
  basename "$ko" >> "$ir/lib/modules/order"
done
cp "$work/mod/gpio-sim-mod.ko" "$ir/lib/modules/"
echo gpio-sim-mod.ko >> "$ir/lib/modules/order"
cp "$here/guest-init.sh" "$ir/init"
chmod +x "$ir/init"
( cd "$ir" && find . | cpio -o -H newc 2>/dev/null | gzip -1 ) > "$out/initrd.gz"
rm -rf "$work"
rm -f "$out"/.built-*
touch "$stamp"
echo "kernel-guest: built $out (vmlinuz, initrd.gz)" >&2
