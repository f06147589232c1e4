"""Behaviour is unchanged: short runs of every example scene and integrator (one and
two threads) reproduce their recorded digests bit for bit.

A change that is meant to alter behaviour (a new default, a corrected formula)
re-records the file in the same commit and says why
(``python -m lubdyn.testing.golden record tests/golden/hashes.json``)."""

from pathlib import Path

import pytest

from lubdyn.testing import golden

HASHES = Path(__file__).resolve().parents[1] / "golden" / "hashes.json"
# this checkout's examples, also when lubdyn is installed from a wheel
golden.EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_every_example_and_integrator_is_a_case():
    names = {c.name for c in golden.golden_cases()}
    assert names, f"no example scenes in {golden.EXAMPLES}"
    scenes = {p.stem for p in golden.EXAMPLES.glob("*.toml") if not p.stem.startswith("sweep")}
    assert {n.split(":")[0] for n in names} == scenes
    assert {n.split(":")[1] for n in names} == set(golden.INTEGRATORS)
    assert {n.split(":")[2] for n in names} == {"t1", "t2"}


def test_golden_hashes_match():
    same_platform, diffs = golden.compare(HASHES)
    if diffs and not same_platform:
        pytest.skip("goldens recorded on another platform (bit-identity is per platform)")
    assert not diffs, "behaviour changed:\n" + "\n".join(diffs)


def test_the_digest_sees_one_ulp():
    """The check can fail: one ulp in one coordinate changes the digest."""
    import numpy as np

    x = np.random.default_rng(1).normal(size=(7, 3))
    y = x.copy()
    y[3, 1] = np.nextafter(y[3, 1], np.inf)
    assert golden._digest([x]) != golden._digest([y])
    assert golden._digest([x]) == golden._digest([x.copy()])
