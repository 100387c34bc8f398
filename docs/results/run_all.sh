#!/usr/bin/env bash
# Reproduce every report in docs/results/ from scratch (about 40-60 minutes on 2 cores).
#
#   docs/results/run_all.sh            # calibration first, then the Chapter 8 set
#   docs/results/run_all.sh NAME...    # only these experiments (then the index)
#
# Each experiment runs into out/<name>/ (streamed Parquet parts, resumable with
# --resume); its manifest and result table are then copied to docs/results/<name>/ and
# the report is rebuilt there with `relbeh report`, from the stored results alone.
set -euo pipefail
cd "$(dirname "$0")/../.."
# exit 1 means some trials raised: they are error rows in the results, not a failed run
relbeh() { python -m relbeh_cli "$@" || [[ $? == 1 ]]; }
EXPERIMENTS=(calibrate_aimandpass calibrate_ball_noise
             latency comm_sweep comm_random aimandpass intercept stationary
             full_pass integrated_pass integrated_pass_received dropout firsthome firsthome_comm ball_velocity ball_velocity_model
             bottlenecks beyond_pass beyond_ablation beyond_integrated
             give_and_go give_and_go_beyond attack3 attack3_plain)
# a subset: docs/results/run_all.sh intercept full_pass ...
if [[ $# -gt 0 ]]; then EXPERIMENTS=("$@"); fi
for name in "${EXPERIMENTS[@]}"; do
  if [[ -f "out/$name/manifest.json" ]]; then
    relbeh experiment "experiments/$name.toml" --out "out/$name" --resume --no-report --no-progress
  else
    relbeh experiment "experiments/$name.toml" --out "out/$name" --no-report --no-progress
  fi
  mkdir -p "docs/results/$name"
  cp "out/$name/manifest.json" "out/$name/results.parquet" "docs/results/$name/"
  relbeh report "docs/results/$name" --experiment "experiments/$name.toml" > /dev/null
done
python docs/results/calibrate.py > /dev/null
python docs/results/make_index.py
echo "reports written under docs/results/"
