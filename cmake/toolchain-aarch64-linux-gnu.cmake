# Cross-building rigd for a 64-bit Raspberry Pi (arm64) on a Debian amd64 host with Debian's cross
# toolchain (crossbuild-essential-arm64), against either (docs/board.md):
# - a sysroot: -DER_SYSROOT=DIR, an arm64 root made by scripts/board-chroot sysroot SUITE arm64
#   (scripts/board-build cross SUITE does it all). The tests then run under qemu-user
#   (CMAKE_CROSSCOMPILING_EMULATOR), so CTest runs them as usual;
# - or, without ER_SYSROOT, the arm64 multiarch packages installed on the host.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)
# try_compile projects read this file again without the cache: pass ER_SYSROOT on to them.
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES ER_SYSROOT)
if(ER_SYSROOT)
  set(CMAKE_SYSROOT "${ER_SYSROOT}")
  set(CMAKE_FIND_ROOT_PATH "${ER_SYSROOT}")
  set(ENV{PKG_CONFIG_SYSROOT_DIR} "${ER_SYSROOT}")
  set(ENV{PKG_CONFIG_LIBDIR}
      "${ER_SYSROOT}/usr/lib/aarch64-linux-gnu/pkgconfig:${ER_SYSROOT}/usr/share/pkgconfig")
  find_program(ER_QEMU_AARCH64 NAMES qemu-aarch64-static qemu-aarch64 REQUIRED)
  set(CMAKE_CROSSCOMPILING_EMULATOR "${ER_QEMU_AARCH64};-L;${ER_SYSROOT}")
else()
  # Multiarch: the arm64 libraries and their pkg-config files live beside the host's.
  set(CMAKE_FIND_ROOT_PATH /usr/aarch64-linux-gnu /usr/lib/aarch64-linux-gnu)
  set(ENV{PKG_CONFIG_LIBDIR} "/usr/lib/aarch64-linux-gnu/pkgconfig:/usr/share/pkgconfig")
endif()
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
set(ENV{PKG_CONFIG_PATH} "")
# The Pi 3/4/5 cores all run armv8-a; the Pi 5 (Cortex-A76) gains little from more.
set(CMAKE_C_FLAGS_INIT "-march=armv8-a")
set(CMAKE_CXX_FLAGS_INIT "-march=armv8-a")
