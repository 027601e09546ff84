#!/usr/bin/env bash
# CVODE from the source of Debian 12's own SUNDIALS package (sundials 6.4.1+dfsg1-3, the version
# libsundials-dev installs), built with SUNDIALS' CMake Release flags (-O3 -DNDEBUG) into
# AERO_SUNDIALS_PREFIX (default /opt/activeaero/sundials-6.4.1); CMakeLists.txt prefers it there.
#
# Why: Debian's binary libsundials_cvode is compiled without optimisation (its disassembly reloads
# every variable from the stack frame: -O0 code), and on the seed loop half of cvode-bdf's
# instructions are that library's own (README, "Performance"). Same sources, same version, same
# soname and ABI: only the compiler flags differ.
#
# Idempotent (exits at once when the build is there). Best effort: without the source package
# (no deb-src reachable) it says so and exits 0, and the build uses Debian's library.
#   scripts/build-sundials.sh        (make deps runs it after scripts/install-deps.sh)
set -euo pipefail

prefix=${AERO_SUNDIALS_PREFIX:-/opt/activeaero/sundials-6.4.1}
version=6.4.1+dfsg1-3
if [ -f "$prefix/lib/cmake/sundials/SUNDIALSConfig.cmake" ]; then exit 0; fi

source "$(dirname "$0")/as-root.sh"
if ! find_as_root; then
  echo "build-sundials: not root and no sudo: keeping Debian's unoptimised libsundials" >&2
  exit 0
fi

give_up() {
  echo "build-sundials: WARNING: $1; keeping Debian's unoptimised libsundials (cvode back ends ~1.7x slower)" >&2
  exit 0
}

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# The source package needs a deb-src entry; Debian 12's default sources list has only deb lines.
if ! (cd "$work" && apt-get source --download-only -qq "sundials=$version" >/dev/null 2>&1); then
  "${as_root[@]}" tee /etc/apt/sources.list.d/activeaero-deb-src.sources >/dev/null <<'EOF'
Types: deb-src
URIs: http://deb.debian.org/debian
Suites: bookworm
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
  "${as_root[@]}" apt-get update -qq || give_up "apt-get update with the deb-src entry failed"
  (cd "$work" && apt-get source --download-only -qq "sundials=$version" >/dev/null 2>&1) ||
    give_up "apt-get source sundials=$version failed"
fi

echo "build-sundials: building CVODE $version with -O3 into $prefix"
tar -xJf "$work"/sundials_6.4.1+dfsg1.orig.tar.xz -C "$work"
cmake -S "$work/sundials-6.4.1" -B "$work/build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX="$prefix" \
  -DBUILD_CVODE=ON -DBUILD_ARKODE=OFF -DBUILD_CVODES=OFF -DBUILD_IDA=OFF -DBUILD_IDAS=OFF -DBUILD_KINSOL=OFF \
  -DBUILD_SHARED_LIBS=ON -DBUILD_STATIC_LIBS=OFF -DEXAMPLES_ENABLE_C=OFF -DEXAMPLES_INSTALL=OFF \
  -DBUILD_FORTRAN_MODULE_INTERFACE=OFF >"$work/configure.log" 2>&1 || { tail -n 20 "$work/configure.log" >&2; give_up "configure failed"; }
cmake --build "$work/build" -j "$(nproc 2>/dev/null || echo 2)" >"$work/build.log" 2>&1 ||
  { tail -n 20 "$work/build.log" >&2; give_up "build failed"; }
"${as_root[@]}" cmake --install "$work/build" >/dev/null 2>&1 || give_up "install into $prefix failed"
echo "build-sundials: done"
