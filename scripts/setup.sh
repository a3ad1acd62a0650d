#!/usr/bin/env bash
# Installs exactly the Debian 12 packages smalab's build, tests and main job use.
# Idempotent: when everything is already installed it only checks and returns.
set -euo pipefail
PACKAGES=(
  build-essential cmake pkg-config clang libclang-rt-14-dev
  libopencv-core-dev libopencv-imgproc-dev
  libavformat-dev libavcodec-dev libswscale-dev libavutil-dev
  libapriltag-dev
  libsundials-dev
  libosmesa6-dev libfreetype-dev libfontconfig-dev fonts-dejavu-core libpng-dev
  libxgboost-dev
  libyaml-dev libcjson-dev libcsv-dev
  liblapacke-dev
  libblas-dev
  libgsl-dev
)
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PACKAGES[@]} packages present"
  exit 0
fi
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}"
