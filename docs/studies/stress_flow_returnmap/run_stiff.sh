#!/bin/bash
# The S-shape at phi 0.57 with a ten times stiffer contact spring (kn = 1e7 F_v/a) in
# packings 2 and 3 (packing 1: cases_kn1e7.csv, run.sh), a time-step check at that
# stiffness, and phi 0.60 under stress control. Same box (10.7 a), model (mu = 1,
# critical load, return map, 120 iterations), options and strain (0.5 at E) as run.sh;
# E (--eref) a guess of 1 + eta_r from the kn 1e6 runs of the same packing.
# The commands are in the order they were run; a finished case is not run again.
set -e
T=${T:-runs/stress_flow_returnmap/cases_kn1e7_p23.csv}
R=${R:-runs/stress_flow_returnmap/runs_kn1e7}
O="--dt 1.25e-3 --rate-tol 1e-3 --start-rate 1 --kn 1e7"
S="python -m lubdyn.studies.stress_flow"
# the fall between sigma* 2 and 3 first, then its ends 1.5 and 5
$S --runs $R --table $T $O --strain 0.5 --phis 0.57 --seed 2 --stresses 2 3 --eref 130 270
$S --runs $R --table $T $O --strain 0.5 --phis 0.57 --seed 3 --stresses 2 3 --eref 130 330
$S --runs $R --table $T $O --strain 0.5 --phis 0.57 --seed 2 --stresses 1.5 5 --eref 100 450
$S --runs $R --table $T $O --strain 0.5 --phis 0.57 --seed 3 --stresses 1.5 5 --eref 130 450
# time step at kn 1e7: packing 2, sigma* 3 again at half the step (own folder and table)
$S --runs ${R}_dt --table ${T%.csv}_dt.csv --dt 6.25e-4 --rate-tol 1e-3 --start-rate 1 --kn 1e7 \
    --strain 0.5 --phis 0.57 --seed 2 --stresses 3 --eref 270
# phi 0.60 (N = 120), packing 1, kn 1e7: a low and a high stress (strain 0.3 at the high ones:
# jammed steps cost several times more)
T6=${T6:-runs/stress_flow_returnmap/cases_phi060.csv}
$S --runs ${R}_phi060 --table $T6 $O --strain 0.5 --phis 0.60 --stresses 0.3 --eref 120
$S --runs ${R}_phi060 --table $T6 $O --strain 0.3 --phis 0.60 --stresses 5 --eref 1500
$S --runs ${R}_phi060 --table $T6 $O --strain 0.3 --phis 0.60 --stresses 1 --eref 300
# packing 1 at kn 1e7 at the other two stresses of the check (1, 2, 3 are in cases_kn1e7.csv)
$S --runs ${R}_p1 --table ${T%_p23.csv}_p1.csv $O --strain 0.5 --phis 0.57 --seed 1 --stresses 1.5 5 \
    --eref 110 500
# the time step again at sigma* 5 (packing 2: the end of its fall)
$S --runs ${R}_dt --table ${T%.csv}_dt.csv --dt 6.25e-4 --rate-tol 1e-3 --start-rate 1 --kn 1e7 \
    --strain 0.5 --phis 0.57 --seed 2 --stresses 5 --eref 450
# above the fall: sigma* 10 in packings 2 and 3 (kn 1e7)
$S --runs $R --table $T $O --strain 0.5 --phis 0.57 --seed 2 --stresses 10 --eref 1200
$S --runs $R --table $T $O --strain 0.5 --phis 0.57 --seed 3 --stresses 10 --eref 1000
# phi 0.60: the sigma* 5 run continued for strain 0.3 more (branch cont), and sigma* 10
$S --runs ${R}_phi060 --table $T6 $O --strain 0.3 --phis 0.60 --stresses 5 --eref 1500 \
    --continue-strain 0.3
$S --runs ${R}_phi060 --table $T6 $O --strain 0.3 --phis 0.60 --stresses 10 --eref 3000
# later windows of the falls at kn 1e7: continued at the same stress for strain 0.5 more (branch cont)
$S --runs $R --table $T $O --strain 0.5 --phis 0.57 --seed 2 --stresses 3 5 --eref 270 450 \
    --continue-strain 0.5
$S --runs $R --table $T $O --strain 0.5 --phis 0.57 --seed 3 --stresses 3 10 --eref 330 1000 \
    --continue-strain 0.5
# and packing 1's fall (1.5 -> 2) continued; its sigma* 2 run is that of cases_kn1e7.csv (run.sh),
# its folder copied into ${R}_p1 first (its row then appears in both tables; stiff.py keeps one)
# cp -r RUN_DIR_OF_run.sh_kn1e7/phi0.570_S2_L10.7_s1 ${R}_p1/
$S --runs ${R}_p1 --table ${T%_p23.csv}_p1.csv $O --strain 0.5 --phis 0.57 --seed 1 --stresses 1.5 2 \
    --eref 110 160 --continue-strain 0.5
# then copy the tables next to this script (${T%_p23.csv}_p1.csv as cases_kn1e7_p1.csv, $T as
# cases_kn1e7_p23.csv, ${T%.csv}_dt.csv as cases_kn1e7_dt.csv, $T6 as cases_phi060.csv) and
# python docs/studies/stress_flow_returnmap/stiff.py   (stiff.csv, stiff_dt.csv, phi060.csv, stiff.png)
