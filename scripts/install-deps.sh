#!/usr/bin/env bash
# Installs the Debian 12 packages fogmap needs to build, test and run.
# Idempotent: packages already present are skipped; apt-get update runs at
# most once, and only when something is missing.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libopenimageio-dev libopenexr-dev libopencolorio-dev
  libsharp-dev libfftw3-dev
  libglm-dev libglfw3-dev libepoxy-dev libimgui-dev
  nlohmann-json3-dev
  libembree-dev libassimp-dev assimp-testmodels
  libgtest-dev
  xvfb xauth libgl1-mesa-dri libglx-mesa0
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install-deps: installing ${missing[*]}"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
