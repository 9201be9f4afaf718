#!/usr/bin/env bash
# One command from a fresh Debian 12 machine to a result: installs what is
# missing, builds fogmap, and runs the main job on the bundled sample map.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)"
build/fogmap convolve data/city.exr -o out/city --tsv 0.5
echo
echo "Results are in out/city/: fogged.exr is the map seen through fog (Tsv = 0.5),"
echo "airlight.exr its glow, irradiance.exr and specular_s*.exr the prefiltered lighting,"
echo "report.json what was done and what it cost. View them with any EXR viewer, or on"
echo "spheres with: build/fogview out/city   (build/fogview data/city.exr adds a live Tsv slider)."
