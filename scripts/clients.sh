#!/usr/bin/env bash
# Installs the real clients the tests check exported files with: Node.js and npm from Debian when
# missing, then the npm packages pinned in tests/clients/package-lock.json (the Khronos
# glTF-Validator) into tests/clients/node_modules.
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v node > /dev/null || ! command -v npm > /dev/null; then
  echo "genusmap clients: installing nodejs npm" >&2
  sudo_cmd=()
  [ "$(id -u)" -ne 0 ] && sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends nodejs npm >&2
fi
npm ci --prefix tests/clients --no-audit --no-fund --loglevel=error >&2
