#!/bin/bash
# Long frictional runs to a steady window (docs/friction.md, "Steady frictional means"):
# mu = 1, phi = 0.50, box 10.7 a (N = 100), dt 5e-3: the scene of the jamming study
# (python -m lubdyn.studies.friction_study --phis 0.50 --mus 1 --box 10.7 --seed S --dt 5e-3)
# with a longer [run] strain: seed 3 to strain 40; seed 1 to strain 20, where the
# steady test asked for 3.4 more, then continued (bit for bit) to step 89000 (strain 23.5).
# Run from the repository root; R holds the run folders (not in git).
set -e
R=${R:-runs/friction_steady}
D=docs/studies/friction_steady
mkdir -p $R
for CASE in phi0.500_mu1_L10.7_s3 phi0.500_mu1_L10.7_s1; do
  [ -f $R/$CASE/summary.json ] || lubdyn run $D/$CASE.toml --out $R/$CASE --no-progress
done
S1=$R/phi0.500_mu1_L10.7_s1
steps=$(python -c "import json; print(json.load(open('$S1/summary.json'))['steps'])")
if [ "$steps" -lt 89000 ]; then
  lubdyn run $D/phi0.500_mu1_L10.7_s1.toml --out $S1 --resume --steps 89000 --no-progress
fi
# summary.csv, windows.csv, prefix.csv, compare.csv (seed 3 here, seed 1 in s1/)
python $D/analyse.py $R/phi0.500_mu1_L10.7_s3 $D
mkdir -p $D/s1
python $D/analyse.py $S1 $D/s1
