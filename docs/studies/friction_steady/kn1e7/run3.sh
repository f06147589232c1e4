#!/bin/bash
# A ten times stiffer spring at phi 0.52 (docs/friction.md, "Steady frictional means"):
# the packing of phi 0.52, mu 1, box 10.7, seed 3 made afresh with kn = 1e7 F_v/a,
# everything else as in the kn = 1e6 run of run2.sh (its scene, from the replica
# study, with only [[interactions]] contact kn multiplied by ten; dt 1.25e-3, the
# automatic solver choice, i.e. Anderson with contact laws). The run goes in segments,
# each ending at a checkpoint (a usable result), to the step counts of SEGMENTS
# (15130 steps per strain unit), and analyse.py redoes the tables after each one;
# pair.py then sets the run against the kn = 1e6 run of run2.sh (SOFT: its folder)
# over the same strain window (pair.csv) and tabulates spring loads and gaps
# (health.csv).
# The tables go two levels down (kn1e7/<case>/), out of collect.py's reach: its
# points, means and fit are of the kn = 1e6 runs only. Run from the repository
# root; SRC is the replica study's kn = 1e6 run folder of this packing, whose
# scene is copied, and R holds the run folder (not in git).
set -e
SRC=${SRC:-runs/friction_replicas/runs/phi0.520_mu1_L10.7_s3}
R=${R:-runs/friction_steady_stiff}
SOFT=${SOFT:-runs/friction_steady/phi0.520_mu1_L10.7_s3}
K=docs/studies/friction_steady/kn1e7
D=$K/phi0.520_mu1_L10.7_s3
CASE=phi0.520_mu1_L10.7_s3_kn1e7
SEGMENTS=${SEGMENTS:-"15130 45390 90780 151300 181560"}
mkdir -p $R/$CASE $D
SC=$R/scene_kn1e7.toml
[ -f $SC ] || sed 's/^kn = 8431830.478712521$/kn = 84318304.78712521/' $SRC/scene.toml > $SC
grep -q '^kn = 84318304.78712521$' $SC   # the stiffer spring is in the scene
for N in $SEGMENTS; do
  if [ -f $R/$CASE/summary.json ]; then
    done_steps=$(python -c "import json; print(json.load(open('$R/$CASE/summary.json'))['steps'])")
    [ "$done_steps" -ge "$N" ] && continue
    lubdyn run $SC --out $R/$CASE --resume --steps $N --no-progress
  else
    lubdyn run $SC --out $R/$CASE --steps $N --no-progress
  fi
  python $K/../analyse.py $R/$CASE $D
  python $K/pair.py $R/$CASE $SOFT $D
done
