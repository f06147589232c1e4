#!/bin/bash
# Stress-controlled critical-load flow curves (mu = 1) with the Coulomb return map and
# the frictional default of 120 iterations. Each case imposes sigma = eta GDOT E with
# E a guess of 1 + eta_r at its (phi, sigma*) (--eref, one per stress), so that the
# rate stays near the rate-controlled study's; the iteration tolerance is that study's
# (1e-3 GDOT a, --rate-tol); a fresh case starts at rest at the rate GDOT (--start-rate 1).
# dt 1.25e-3 as in docs/studies/flow_curves_returnmap/ (dt check in docs/friction.md).
# The commands are in the order they were run; a finished case is not run again.
set -e
T=${T:-runs/stress_flow_returnmap/cases.csv}
R=${R:-runs/stress_flow_returnmap/runs}
O="--dt 1.25e-3 --rate-tol 1e-3 --start-rate 1 --strain 0.5 --stresses 0.3 1 3 10"
python -m lubdyn.studies.stress_flow --runs $R --table $T $O --phis 0.57 --eref 50 150 500 1000
python -m lubdyn.studies.stress_flow --runs $R --table $T $O --phis 0.58 --eref 60 200 800 1500
python -m lubdyn.studies.stress_flow --runs $R --table $T $O --phis 0.56 --eref 40 100 300 600
python -m lubdyn.studies.stress_flow --runs $R --table $T $O --phis 0.57 --sweep 0.57 --chain-strain 0.3 \
    --eref 50 150 500 1000
# finer stresses and a second packing at phi 0.57, overlaps with the rate-controlled curves
python -m lubdyn.studies.stress_flow --runs $R --table $T $O --phis 0.57 --stresses 0.5 1.5 2 5 \
    --eref 50 100 300 700
python -m lubdyn.studies.stress_flow --runs $R --table $T $O --phis 0.57 --seed 2 --stresses 0.3 1 2 3 10 \
    --eref 45 60 300 500 900
python -m lubdyn.studies.stress_flow --runs $R --table $T $O --phis 0.54 --stresses 0.5 3 10 30 \
    --eref 27 100 190 260
python -m lubdyn.studies.stress_flow --runs $R --table $T $O --phis 0.56 --stresses 30 --eref 634
# later windows (steadiness) of the points around the fall of the rate at phi 0.57 and 0.56
python -m lubdyn.studies.stress_flow --runs $R --table $T $O --phis 0.57 --stresses 1 3 --eref 150 500 \
    --continue-strain 1
python -m lubdyn.studies.stress_flow --runs $R --table $T $O --phis 0.56 --stresses 1 3 --eref 100 300 \
    --continue-strain 1
# more packings: a third at phi 0.57 around the fall, a second at 0.58 and 0.56
python -m lubdyn.studies.stress_flow --runs $R --table $T $O --phis 0.57 --seed 3 --stresses 1 1.5 2 3 5 \
    --eref 60 100 160 300 540
python -m lubdyn.studies.stress_flow --runs $R --table $T $O --phis 0.58 --seed 2 --eref 60 150 400 1500
python -m lubdyn.studies.stress_flow --runs $R --table $T $O --phis 0.56 --seed 2 --stresses 1 3 10 \
    --eref 60 170 400
# later windows at phi 0.54 (closer in strain to the rate-controlled windows, strain 0.5-1)
python -m lubdyn.studies.stress_flow --runs $R --table $T $O --phis 0.54 --stresses 0.5 10 30 \
    --eref 27 190 260 --continue-strain 0.5
# a ten times stiffer spring across the fall of the rate at phi 0.57 (own table: kn is not a column)
python -m lubdyn.studies.stress_flow --runs ${R}_kn1e7 --table ${T%.csv}_kn1e7.csv $O --phis 0.57 \
    --stresses 1 2 3 --eref 60 160 480 --kn 1e7
# then: cp $T docs/studies/stress_flow_returnmap/cases.csv (and the _kn1e7 table)
python -m lubdyn.studies.stress_flow_report docs/studies/stress_flow_returnmap docs/studies/flow_curves_returnmap
# The dt check (docs/friction.md, "The time step"): phi 0.58, sigma* 10, E 1500, strain 0.15,
# at dt 1.25e-3 and 2.5e-3 (its rows are not in cases.csv):
# python -c "from lubdyn.studies.stress_flow import StressCase, run_stress_case as r
# for dt in (1.25e-3, 2.5e-3): print(r((StressCase(0.58, 10.0, strain=0.15, e_guess=1500.0,
#     start_rate=1.0, sample_strain=0.005, dt=dt, rate_tol=1e-3), f'runs/dtcheck_{dt:g}')))"
