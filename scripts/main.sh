#!/usr/bin/env bash
# The main job: install what is missing, build (release), inspect the PR2 model, babble,
# and run every experiment at its default seeds (claims table, CSVs under runs/).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cargo build --release
bin=target/release/sensorimotor
"$bin" model info models/pr2_right_arm.xml
mkdir -p runs
"$bin" babble --model models/pr2_right_arm.xml --samples 20 --seed 0 --out runs/babble_pr2_seed0.csv
echo "wrote runs/babble_pr2_seed0.csv"
"$bin" run all --out runs
