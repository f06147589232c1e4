#!/bin/bash
# A long frictional run to a steady window (docs/friction.md, "Steady frictional means"):
# mu = 1, phi = 0.50, box 10.7 a (N = 100), seed 3, dt 5e-3, the scene of the jamming
# study (python -m lubdyn.studies.friction_study --phis 0.50 --mus 1 --box 10.7 --seed 3
# --dt 5e-3) with a longer [run] strain. Run from the repository root; R holds the run folder.
set -e
R=${R:-runs/friction_steady}
D=docs/studies/friction_steady
CASE=phi0.500_mu1_L10.7_s3
STEPS=${STEPS:-}   # the step count the committed tables come from (see summary.csv)
mkdir -p $R
if [ -n "$STEPS" ]; then
  lubdyn run $D/$CASE.toml --out $R/$CASE --steps $STEPS --no-progress
else
  lubdyn run $D/$CASE.toml --out $R/$CASE --no-progress
fi
# summary.csv, windows.csv, prefix.csv, compare.csv
python $D/analyse.py $R/$CASE $D
