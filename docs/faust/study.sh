#!/usr/bin/env bash
# Re-runs the FAUST study of docs/faust.md: each config of docs/faust/configs/ trained on a
# FAUST dataset prepared by `limp prepare --layout faust`, then evaluated on the test subjects.
#
#   docs/faust/study.sh DATA RUNS [NAME ...]
#
# DATA: the prepared dataset (outside the repository: FAUST may not be redistributed);
# RUNS: where the runs go; NAME: config names (default: all of them, in the study's order).
set -euo pipefail
cd "$(dirname "$0")/../.."
data=${1:?usage: study.sh DATA RUNS [NAME ...]}
runs=${2:?usage: study.sh DATA RUNS [NAME ...]}
shift 2
names=("$@")
if [ ${#names[@]} -eq 0 ]; then
    names=(r_rel r_sq r_abs a_lr1e3 a_norot a_pts1 L_abs L_abs_p01 D_ones B_plain B_A B_B X1_local
        X2_decay Y_long)
fi
cargo build --release --package limp-cli --bin limp
limp=target/release/limp
mkdir -p "$runs"
for name in "${names[@]}"; do
    config=docs/faust/configs/$name.toml
    start=$(date +%s)
    "$limp" train --config "$config" --data "$data" --out "$runs/$name" > "$runs/$name.train.log" 2>&1
    echo "$name: trained in $(( $(date +%s) - start )) s"
    "$limp" eval --run "$runs/$name" --split test --no-figures > "$runs/$name.eval.log"
    grep -E '^\| (interpolation error|disentanglement error|… baseline|reconstruction error|frame)' "$runs/$name.eval.log"
done
