#!/bin/bash
# the frictional jamming study redone with the Coulomb return map (mu > 0 only;
# the frictionless rows do not depend on it)


T=docs/studies/friction_returnmap/cases_mu_gt_0.csv
R=runs/friction_returnmap
python -m lubdyn.studies.friction_study --runs $R --table $T --phis 0.45 0.50 --mus 0.5 1 --box 10.7 --strain 2 --workers 2 --dt 5e-3
python -m lubdyn.studies.friction_study --runs $R --table $T --phis 0.52 --mus 0.5 1 --box 10.7 --strain 2 --workers 2 --dt 1.25e-3
python -m lubdyn.studies.friction_study --runs $R --table $T --phis 0.54 0.56 --mus 0.5 1 --box 10.7 --strain 1 --workers 2 --dt 1.25e-3
python -m lubdyn.studies.friction_study --runs $R --table $T --phis 0.50 --mus 1 --box 10.7 --strain 2 --seed 2 --workers 2 --dt 5e-3
python -m lubdyn.studies.friction_study --runs $R --table $T --phis 0.54 --mus 1 --box 10.7 --strain 1 --seed 2 --workers 2 --dt 1.25e-3
echo done
