"""Descriptions of the fixed scene keys, for the generated scene-file reference.

The keys, their kinds and defaults come from ``lubdyn.scene.schema.SECTIONS`` at build
time; only the sentences below are written by hand. A key the schema gains without a
sentence here still appears (with an empty description), and the build log names it.
"""

SECTION_TITLES = {
    "box": "The simulation box. x and y are always periodic; ``boundary`` decides z.",
    "flow": "The imposed flow: simple shear, flow along x, gradient along z.",
    "fluid": "The suspending Newtonian fluid.",
    "particles": "The spheres: how many and where (exactly one of ``phi``, ``n`` or "
                 "``positions``), their sizes, and their initial velocities.",
    "run": "How long to run (give ``steps`` or ``strain``, not both).",
    "output": "What :func:`lubdyn.runner.run_scene` writes, and the steady-state window of "
              "the summary.",
}

SECTION_DOCS = {
    "box": {
        "lengths": "``[Lx, Ly, Lz]``; give this or ``size``.",
        "size": "One length for a cube (``Lx = Ly = Lz``).",
        "boundary": '``"walls"`` (walls at z = 0 and z = Lz sliding at -/+ gdot Lz / 2), '
                    '``"lees_edwards"`` (bulk shear, sliding periodic images in z) or '
                    '``"none"`` (periodic, no flow).',
    },
    "flow": {
        "shear_rate": "Imposed (input) shear rate gdot. The walls move at -/+ gdot Lz / 2 "
                      "along x. Stresses divided by ``eta * shear_rate`` are the ``*_in`` "
                      "columns.",
        "shear_stress": "Imposed total shear stress sigma (instead of ``shear_rate``; "
                        "needs ``[fluid] viscosity``): the walls, or the Lees-Edwards rate, "
                        "move so that the stress is sigma; the rate is an output. See "
                        "docs/stress-control.md.",
    },
    "fluid": {
        "viscosity": "Fluid viscosity eta; the default of every interaction's "
                     "``viscosity`` and the scale of the relative viscosities.",
    },
    "particles": {
        "phi": "Target volume fraction; the spheres are packed at random "
               "(N = round(phi V / (4/3 pi a^3)) for one radius).",
        "n": "Number of spheres, packed at random.",
        "positions": "Start positions: a file (``.csv``, ``.txt``, ``.npy``, ``.npz`` such "
                     "as a previous run's ``final_state.npz``, ``.xyz``) or an inline list of "
                     "``[x, y, z]`` rows. Relative to the scene file.",
        "radius": "Sphere radius, or a list with one radius per sphere; with "
                  "``size_distribution`` the reference radius of the distribution.",
        "size_distribution": "Draw the radii from a distribution "
                             '(``{type = "bidisperse" | "uniform" | "lognormal", ...}``, '
                             "see :doc:`/polydisperse`).",
        "density": "Particle mass density (masses 4/3 pi a^3 density).",
        "min_gap": "Smallest surface gap between two spheres in the random packing.",
        "wall_gap": "Smallest sphere-wall gap in the random packing (default ``min_gap``).",
        "seed": "Seed of the random packing (and radii): same seed, same packing, bit for "
                "bit.",
        "max_iter": "Largest number of overlap-removal sweeps of the packing.",
        "rotation": "Simulate angular velocities (needed for the pump and twist terms).",
        "initial_velocity": '``"linear"`` (the imposed shear profile) or ``"rest"``.',
        "velocities": "Explicit initial velocities (file or rows), instead of "
                      "``initial_velocity``.",
        "omegas": "Explicit initial angular velocities (file or rows).",
    },
    "run": {
        "steps": "Number of time steps.",
        "strain": "Total strain gdot t; the steps follow from ``dt``.",
        "threads": "Threads of the compiled kernels (absent: one).",
    },
    "output": {
        "sample_every": "Steps between samples of the observables (the default ``every`` of "
                        "each observable).",
        "trajectory_every": "Steps between GSD trajectory frames (0: no trajectory).",
        "checkpoint_every": "Steps between checkpoints (0: only at the end).",
        "plots": "Write the quick-look plots ``observables.png`` and "
                 "``velocity_profile.png``.",
        "steady_fraction": "The summary averages over the last fraction of the samples.",
        "steady_strain": "Or: the summary averages over the samples from this strain on.",
    },
}
