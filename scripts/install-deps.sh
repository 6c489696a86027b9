#!/usr/bin/env bash
# Installs the Debian packages sensorimotor needs, only those that are missing:
#   libmujoco-dev      MuJoCo 2.2.2 headers + library (bindgen and linking)
#   libclang-dev       libclang for bindgen
#   libmujoco-samples  mujoco-testspeed (the speed reference of benches/mujoco.rs)
#   fonts-dejavu-core  the font the plots are drawn with
#   python3            scripts/claims_table.py (the README's claims table; its --check is a test)
#                      and scripts/heldout_error.py (tested without --sklearn, which needs scikit-learn)
set -euo pipefail
pkgs=(libmujoco-dev libclang-dev libmujoco-samples fonts-dejavu-core python3)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ "${#missing[@]}" -eq 0 ]; then
  echo "install-deps: all Debian packages present (${pkgs[*]})"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
