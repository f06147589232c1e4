#!/bin/bash
# Rate-controlled critical-load curves (mu = 1, return map) at phi 0.57 and 0.58, to set
# against the stress-controlled curves of docs/studies/stress_flow_returnmap/ (same box
# 10.7 a, packings 1-3, kn 1e6 F_v/a, dt 1.25e-3, strain 0.5 from rest as its fresh runs;
# the iterated step with the integrator's default acceleration, Anderson).
# The commands in the order they were run; a finished case is not run again.
set -e
T=${T:-runs/flow_curves_returnmap/phi057_cases.csv}
R=${R:-runs/flow_curves_returnmap/phi057_runs}
O="--runs $R --table $T --strain 0.5 --workers 1 --dt 1.25e-3"
python -m lubdyn.studies.flow_curve $O --phis 0.57 --rates 0.01          # the cost of one case
python -m lubdyn.studies.flow_curve $O --phis 0.57 --rates 0.005 0.014 0.02 0.007
python -m lubdyn.studies.flow_curve $O --phis 0.58 --rates 0.003 0.008
python -m lubdyn.studies.flow_curve $O --phis 0.57 --rates 0.012 0.016 0.018 0.025 0.03 0.05
python -m lubdyn.studies.flow_curve $O --phis 0.57 --seed 2 --rates 0.005 0.01 0.014 0.017 0.02 0.03
# longer runs (strain 2) at the jump, own table (the strain is not in the case name)
L="--runs ${R}_strain2 --table ${T%.csv}_strain2.csv --strain 2 --workers 1 --dt 1.25e-3"
python -m lubdyn.studies.flow_curve $L --phis 0.57 --rates 0.02
python -m lubdyn.studies.flow_curve $O --phis 0.57 --seed 3 --rates 0.01 0.014 0.02
python -m lubdyn.studies.flow_curve $O --phis 0.58 --rates 0.015
# a rate lowered from a thickened state: the final state at gdot* 0.03 continued at 0.01
# (appends to docs/studies/flow_curves_returnmap/phi057_downjump.csv)
python docs/studies/flow_curves_returnmap/downjump057.py $R 0.03 0.01 1
# then: cp $T ${T%.csv}_strain2.csv docs/studies/flow_curves_returnmap/ and
python docs/studies/flow_curves_returnmap/phi057.py
