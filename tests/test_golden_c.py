"""Golden files of the rendered C (and Makefile): a change to emitted text shows in review.

Each case renders a fixed design (fixed gains and alpha, so the text depends
only on the discretization and the renderer) and compares every file with
``tests/golden/<case>/``. To accept a deliberate change, regenerate with
``SEA_DESIGN_REGENERATE_GOLDEN=1 python -m pytest tests/test_golden_c.py`` and
review the diff of ``tests/golden`` in the commit.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from sea_design import Actuator, DobFilter, PDGains
from sea_design.discrete import discretize, discretize_general
from sea_design.export import render_all, render_all_sos

GOLDEN = Path(__file__).parent / "golden"
REGENERATE = os.environ.get("SEA_DESIGN_REGENERATE_GOLDEN") == "1"

TABLE_I = Actuator.symbitron()
#: corrected gains of Table I at 30 Hz, zeta_d = 1 (rounded: fixed inputs of the golden files)
GAINS = PDGains(2.8272, 0.09787)
#: a fixed three-section DOB filter (two real poles, a resonant pair), Q(0) = 1
Q_SOS = np.array(
    [
        [0.0, 0.0, 40.0, 0.0, 1.0, 40.0],
        [0.0, 0.0, 3600.0, 1.0, 90.0, 3600.0],
        [0.0, 2.0, 300.0, 0.0, 1.0, 300.0],
    ]
)


#: how GAINS were tuned (the summary names it; the other cases record nothing)
CORRECTED = {"method": "corrected", "bandwidth_hz": 30.0, "damping": 1.0}
#: implemented gains of Table I at 30 Hz, zeta_d = 1, 1 kHz (rounded), and how they were tuned
IMPLEMENTED_GAINS = PDGains(0.3576, 0.05634)
IMPLEMENTED = {
    "method": "implemented",
    "rate_hz": 1000.0,
    "bandwidth_hz": 30.0,
    "damping": 1.0,
    "bandwidth_hz_achieved": 30.0,
    "ti": 0.001,
    "to": 0.002,
}


def _cases():
    q = DobFilter(10.0, 1.0 / np.sqrt(2.0))
    no_limit = Actuator(TABLE_I.jm, TABLE_I.bm, TABLE_I.k)
    return {
        "butterworth_double": lambda: render_all(
            discretize(TABLE_I, GAINS, 0.6485, q, 1000.0), "knee", "double", CORRECTED
        ),
        # gains tuned on the loop that runs: the summary names the method, the rate and
        # what the prewarping frequency (the delay-free bandwidth of the gains) is
        "implemented_double": lambda: render_all(
            discretize(TABLE_I, IMPLEMENTED_GAINS, 0.7649, q, 1000.0),
            "knee",
            "double",
            IMPLEMENTED,
        ),
        "butterworth_float": lambda: render_all(
            discretize(TABLE_I, GAINS, 0.6485, q, 1000.0), "knee", "float"
        ),
        "butterworth_no_limit": lambda: render_all(
            discretize(no_limit, GAINS, 0.5, DobFilter(8.0, 0.9), 2000.0, 300.0), "hip", "double"
        ),
        "sections_double": lambda: render_all_sos(
            discretize_general(TABLE_I, GAINS, 0.8, Q_SOS, 1000.0), "ankle", "double"
        ),
        # the runtime passivity layer (PREFIX_step_pc), default parameters
        "butterworth_layer_double": lambda: render_all(
            discretize(TABLE_I, GAINS, 0.6485, q, 1000.0, passivity_layer=True), "knee", "double"
        ),
        "butterworth_layer_float": lambda: render_all(
            discretize(TABLE_I, GAINS, 0.6485, q, 1000.0, passivity_layer=True), "knee", "float"
        ),
    }


@pytest.mark.parametrize("case", sorted(_cases()))
def test_rendered_files_match_golden(case):
    files = _cases()[case]()
    folder = GOLDEN / case
    if REGENERATE:
        folder.mkdir(parents=True, exist_ok=True)
        for old in folder.iterdir():
            old.unlink()
        for name, text in files.items():
            (folder / name).write_text(text, encoding="utf-8", newline="\n")
    expected = sorted(p.name for p in folder.iterdir())
    assert sorted(files) == expected, f"{case}: file set changed"
    for name, text in files.items():
        golden = (folder / name).read_text(encoding="utf-8")
        assert text == golden, (
            f"{case}/{name} differs from tests/golden (regenerate with "
            f"SEA_DESIGN_REGENERATE_GOLDEN=1 if deliberate)"
        )
