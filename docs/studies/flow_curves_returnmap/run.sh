#!/bin/bash
# Critical-load flow curves (mu = 1) redone with the Coulomb return map; the
# frictionless (gdot* = 0) rows of phi 0.50, 0.54, 0.56 are those of
# docs/studies/flow_curves/cases.csv (they do not depend on the stick-slip rule).
T=runs/flow_curves_returnmap/cases.csv
R=runs/flow_curves_returnmap/runs
python -m lubdyn.studies.flow_curve --runs $R --table $T --phis 0.50 --rates 0.02 0.05 0.1 0.3 1 inf --strain 2 --workers 2 --dt 5e-3
python -m lubdyn.studies.flow_curve --runs $R --table $T --phis 0.54 --rates 0.02 0.05 0.1 0.3 1 inf --strain 1 --workers 2 --dt 1.25e-3
python -m lubdyn.studies.flow_curve --runs $R --table $T --phis 0.56 --rates 0.02 0.05 0.1 0.3 1 inf --strain 1 --workers 2 --dt 1.25e-3
python -m lubdyn.studies.flow_curve --runs $R --table $T --phis 0.52 --rates 0.02 0.05 0.1 0.3 1 inf --strain 2 --workers 2 --dt 1.25e-3
python -m lubdyn.studies.flow_curve --runs $R --table $T --phis 0.52 --rates 0 --strain 2 --workers 1 --dt 5e-3
# then: the gdot* = 0 rows above and this table in docs/studies/flow_curves_returnmap/cases.csv,
python -m lubdyn.studies.flow_curve_report docs/studies/flow_curves_returnmap
