#!/usr/bin/env bash
# Installs the real clients the tests check exported files with: Node.js and npm from Debian when
# missing, Debian's Chromium (headless WebGL through SwiftShader, for tests/clients/render_gltf.js)
# when no chromium binary is present, then the npm packages pinned in
# tests/clients/package-lock.json (the Khronos glTF-Validator, three.js, gltfpack) into
# tests/clients/node_modules, and Debian's Blender.
set -euo pipefail
cd "$(dirname "$0")/.."
sudo_cmd=()
[ "$(id -u)" -ne 0 ] && sudo_cmd=(sudo)
apt_updated=0
apt_install() {
  echo "genusmap clients: installing $*" >&2
  if [ "$apt_updated" -eq 0 ]; then
    "${sudo_cmd[@]}" apt-get update -qq
    apt_updated=1
  fi
  # No recommends: Chromium's (fonts, GPU drivers, desktop integration) are not needed to render
  # WebGL screenshots headlessly with SwiftShader, which ships inside the chromium package.
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "$@" >&2
}
if ! command -v node > /dev/null || ! command -v npm > /dev/null; then
  apt_install nodejs npm
fi
if ! command -v chromium > /dev/null; then  # the binary render_gltf.js runs (or $CHROMIUM)
  apt_install chromium
fi
# Blender (Debian's 3.4, whose glTF add-on needs numpy) for tests/blender_import_test.cpp: about
# 170 packages; GENUSMAP_BLENDER=0 leaves it out (the test then skips with a message).
if [ "${GENUSMAP_BLENDER:-1}" = 1 ] && ! command -v blender > /dev/null; then
  apt_install blender python3-numpy
fi
npm ci --prefix tests/clients --no-audit --no-fund --loglevel=error >&2
