#!/bin/bash
# Replicas, a larger box and longer strains for the frictional jamming fractions
# (docs/friction.md, "Results"). Run from the repository root; R holds the run folders.
set -e
R=${R:-runs/friction_replicas}
D=docs/studies/friction_replicas
RAW=$R/cases_raw.csv
mkdir -p $R
S="python -m lubdyn.studies.friction_study --runs $R/runs --table $RAW --workers 1"

# the earlier rows of mu = 0 and 1 (seed 1 at every phi, seed 2 at 0.50 and 0.54;
# the return map for mu = 1); mu = 0.5 was not replicated and is left out
[ -f $RAW ] || awk -F, '$3 != "0.5"' docs/studies/friction_returnmap/cases.csv > $RAW

# 1. replicas at box 10.7: seeds up to 3 at every phi, mu = 1 and mu = 0
$S --phis 0.50 --mus 1 --box 10.7 --strain 2 --seed 3 --dt 5e-3
$S --phis 0.54 --mus 1 --box 10.7 --strain 1 --seed 3 --dt 1.25e-3
for s in 2 3; do
  $S --phis 0.45 --mus 1 --box 10.7 --strain 2 --seed $s --dt 5e-3
  $S --phis 0.52 --mus 1 --box 10.7 --strain 2 --seed $s --dt 1.25e-3
  $S --phis 0.56 --mus 1 --box 10.7 --strain 1 --seed $s --dt 1.25e-3
done
$S --phis 0.50 --mus 0 --box 10.7 --strain 2 --seed 3
$S --phis 0.54 --mus 0 --box 10.7 --strain 1 --seed 3
for s in 2 3; do
  $S --phis 0.45 0.52 --mus 0 --box 10.7 --strain 2 --seed $s
  $S --phis 0.56 --mus 0 --box 10.7 --strain 1 --seed $s
done

# 2. a larger box (15 a, N = 275-307): mu = 1 with two packings, mu = 0 with one
for s in 1 2; do
  $S --phis 0.50 --mus 1 --box 15 --strain 2 --seed $s --dt 5e-3
  $S --phis 0.52 --mus 1 --box 15 --strain 2 --seed $s --dt 1.25e-3
  $S --phis 0.54 --mus 1 --box 15 --strain 1 --seed $s --dt 1.25e-3
done
$S --phis 0.56 --mus 1 --box 15 --strain 1 --seed 1 --dt 1.25e-3
for s in 1 2; do
  $S --phis 0.50 --mus 0 --box 15 --strain 2 --seed $s
  $S --phis 0.54 0.56 --mus 0 --box 15 --strain 1 --seed $s
done

# 3. longer strains where the steady test asked for a few more (a fourth packing each)
$S --phis 0.54 --mus 1 --box 10.7 --strain 4 --seed 4 --dt 1.25e-3
$S --phis 0.52 --mus 1 --box 10.7 --strain 6 --seed 4 --dt 1.25e-3
$S --phis 0.50 --mus 0 --box 10.7 --strain 20 --seed 4
$S --phis 0.56 --mus 0 --box 10.7 --strain 10 --seed 4

# 4. frictionless points nearer their jamming fraction
for s in 1 2 3; do
  $S --phis 0.58 0.60 --mus 0 --box 10.7 --strain 1 --seed $s
done

# the table with the current columns (more_strain from the run folders), the report
python -c "from lubdyn.studies.friction_replicas import recollect_table as r; r('$RAW', ['$R/runs'], '$D/cases.csv')"
python -m lubdyn.studies.friction_replicas $D
# unit-strain windows of the long runs (windows.csv)
python -c "from lubdyn.studies.friction_replicas import strain_windows as w; w(['$R/runs/phi0.540_mu1_L10.7_s4', '$R/runs/phi0.520_mu1_L10.7_s4', '$R/runs/phi0.500_mu0_L10.7_s4', '$R/runs/phi0.560_mu0_L10.7_s4'], '$D/windows.csv')"
