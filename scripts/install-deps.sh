#!/usr/bin/env bash
# Installs the Debian 12 packages fogmap needs to build, test and run, and
# the npm package its tests read KTX2 with.
# Idempotent: packages already present are skipped; apt-get update runs at
# most once, and only when something is missing.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  build-essential cmake pkg-config
  libopenimageio-dev libopenexr-dev libopencolorio-dev
  libsharp-dev libfftw3-dev
  libglm-dev libglfw3-dev libepoxy-dev libimgui-dev
  nlohmann-json3-dev
  libembree-dev libassimp-dev assimp-testmodels
  libgtest-dev
  xvfb xauth libgl1-mesa-dri libglx-mesa0
  libfilament-dev libfilament-tools
  nodejs npm
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

# node may come from elsewhere (nodesource, nvm): then its Debian packages are not needed.
if command -v node >/dev/null && command -v npm >/dev/null; then
  kept=()
  for p in "${missing[@]}"; do [ "$p" = nodejs ] || [ "$p" = npm ] || kept+=("$p"); done
  missing=("${kept[@]}")
fi

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
else
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  echo "install-deps: installing ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# The tests' independent KTX2 reader (ktx-parse, pinned in tests/js/package.json).
if [ ! -f tests/js/node_modules/ktx-parse/package.json ]; then
  echo "install-deps: installing ktx-parse for the tests (npm)"
  npm install --prefix tests/js --no-audit --no-fund --silent
fi
