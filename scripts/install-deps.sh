#!/usr/bin/env bash
# Installs the Debian packages ActiveAero builds against, only those that are missing.
# Idempotent and silent when everything is present; uses sudo only when not root.
#   scripts/install-deps.sh             the build's packages (make deps)
#   scripts/install-deps.sh PACKAGE...  those packages instead (scripts/install-fuzz-deps.sh)
set -euo pipefail

packages=(build-essential cmake libsundials-dev libeigen3-dev libboost-dev catch2
          libbenchmark-dev libcli11-dev libtomlplusplus-dev nlohmann-json3-dev libfmt-dev
          gnuplot-nox pybind11-dev python3-dev python3-numpy python3-pandas python3-pytest
          python3-matplotlib libslicot-dev xz-utils)
[ $# -gt 0 ] && packages=("$@")

missing=()
for p in "${packages[@]}"; do
  if [ "$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null)" != "install ok installed" ]; then
    missing+=("$p")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

source "$(dirname "$0")/as-root.sh"
if ! find_as_root; then
  echo "install-deps: missing packages (${missing[*]}) and not root, and sudo is not available" >&2
  exit 1
fi

echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${as_root[@]}" apt-get update -qq
"${as_root[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
