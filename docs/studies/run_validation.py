"""Run (or continue) the validation study as committed in docs/validation.md.

From the repository root: ``python docs/studies/run_validation.py GROUP [GROUP ...]``.
Box-32 runs use the iterated semi-implicit step at dt = 5e-3 (iteration tolerance
1e-3): the accuracy-cost study at phi = 0.40 puts it within 0.01 % of the converged
reference in eta_r at about a fifth of the cost of dt = 1e-3. Box-16 runs were made
at dt = 1e-3 in the first session and are kept.
"""

import sys

from lubdyn.studies.validation import validation_study

groups = sys.argv[1:] or ["main"]
validation_study("examples/shear_phi040.toml", "docs/validation", workers=1,
                 only_groups=groups)  # dt: lubdyn.studies.validation.default_dt
