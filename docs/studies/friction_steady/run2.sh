#!/bin/bash
# Steady frictional means at phi 0.52 and 0.54 (docs/friction.md, "Steady frictional
# means"): mu = 1, box 10.7 a, dt 1.25e-3, the replica study's runs continued.
# The starting folders are those of docs/studies/friction_replicas/run.sh (P holds
# them: phi 0.52 seed 4 at strain 6, seed 3 at strain 2; phi 0.54 seed 4 at strain 4,
# seed 3 at strain 1). They were made with the plain iteration; `--resume` with
# today's code continues them with the Anderson-accelerated one (the automatic choice
# with contact laws; same convergence test, so statistically equivalent, not bit for
# bit). Each folder is copied into R before it is continued, then resumed to the
# step count it reached here (STEPS below; strain = steps * dt * shear rate).
# Run from the repository root; R holds the run folders (not in git).
set -e
P=${P:-runs/friction_replicas/runs}
R=${R:-runs/friction_steady}
D=docs/studies/friction_steady
mkdir -p $R
# case and the total step count it was run to
STEPS="
@STEPS@
"
while read -r CASE N; do
  [ -z "$CASE" ] && continue
  [ -d $R/$CASE ] || cp -a $P/$CASE $R/$CASE
  done_steps=$(python -c "import json; print(json.load(open('$R/$CASE/summary.json'))['steps'])")
  if [ "$done_steps" -lt "$N" ]; then
    lubdyn run $R/$CASE/scene.toml --out $R/$CASE --resume --steps $N --no-progress
  fi
  # summary.csv, windows.csv, prefix.csv (and compare.csv when steady) per run
  mkdir -p $D/$CASE
  python $D/analyse.py $R/$CASE $D/$CASE
done <<< "$STEPS"
# points.csv, means.csv, fit.csv over every run of this folder (phi 0.50 from run.sh)
python $D/collect.py
