#!/bin/bash
# Steady frictional means at phi 0.52, 0.54 and 0.56 (docs/friction.md, "Steady
# frictional means"): mu = 1, box 10.7 a, dt 1.25e-3, the replica study's runs continued.
# The starting folders are those of docs/studies/friction_replicas/run.sh (P holds
# them: phi 0.52 seed 4 at strain 6, seed 3 at strain 2; phi 0.54 seed 4 at strain 4,
# seed 3 at strain 1; phi 0.56 seeds 3 and 2 at strain 1). They were made with the plain iteration; `--resume` with
# today's code continues them with the Anderson-accelerated one (the automatic choice
# with contact laws; same convergence test, so statistically equivalent, not bit for
# bit). Checkpoints now record the solver a run used, and one without that record
# continues with the plain iteration unless the scene names another; so the
# continuation runs from a copy of the run's scene that names acceleration =
# "anderson" (scene_anderson.toml), which replays these segments with today's code
# whether P holds those old folders or folders made afresh (which record Anderson).
# Each folder is copied into R before it is continued, then resumed to each
# step count of its line in STEPS in turn, the segments it was run in here (strain =
# steps * dt * shear rate; 15130 steps per strain unit at 0.52, 0.54 and 0.56).
# Run from the repository root; R holds the run folders (not in git).
set -e
P=${P:-runs/friction_replicas/runs}
R=${R:-runs/friction_steady}
D=docs/studies/friction_steady
mkdir -p $R
# case, then the step counts its segments ended at
STEPS="
phi0.520_mu1_L10.7_s4 332861
phi0.520_mu1_L10.7_s3 302601
phi0.540_mu1_L10.7_s4 242081 302601
phi0.540_mu1_L10.7_s3 211821 212155 272341
phi0.560_mu1_L10.7_s3 126551
phi0.560_mu1_L10.7_s2 30261 45391 60521 75651 90781
"
while read -r CASE SEGMENTS; do
  [ -z "$CASE" ] && continue
  [ -d $R/$CASE ] || cp -a $P/$CASE $R/$CASE
  SC=$R/$CASE/scene_anderson.toml
  [ -f $SC ] || sed 's/^\[integrator\]$/[integrator]\nacceleration = "anderson"/' \
      $R/$CASE/scene.toml > $SC
  for N in $SEGMENTS; do
    done_steps=$(python -c "import json; print(json.load(open('$R/$CASE/summary.json'))['steps'])")
    if [ "$done_steps" -lt "$N" ]; then
      lubdyn run $SC --out $R/$CASE --resume --steps $N --no-progress
    fi
  done
  # summary.csv, windows.csv, prefix.csv (and compare.csv when steady) per run
  mkdir -p $D/$CASE
  python $D/analyse.py $R/$CASE $D/$CASE
done <<< "$STEPS"
# points.csv, means.csv, fit.csv over every run of this folder (phi 0.50 from run.sh)
python $D/collect.py
