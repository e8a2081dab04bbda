#!/usr/bin/env bash
# Installs the Debian 12 packages skeletond builds and tests with, if any is missing.
# Needs root (or sudo) only when something has to be installed.
set -euo pipefail
packages=(cmake ninja-build g++ libasio-dev libeigen3-dev libprotobuf-dev protobuf-compiler
          libspdlog-dev libfmt-dev libgtest-dev libgmock-dev libbenchmark-dev
          libtomlplusplus-dev libcli11-dev python3 python3-protobuf python3-numpy)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
echo "installing: ${missing[*]}"
as_root=()
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "error: need root (or sudo) to install: ${missing[*]}" >&2; exit 1; }
  as_root=(sudo)
fi
"${as_root[@]}" apt-get update -qq
DEBIAN_FRONTEND=noninteractive "${as_root[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
