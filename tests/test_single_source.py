"""The formulas of eqs. (13), (28), (29) live only in the generated code.

A grep-able rule: characteristic sub-expressions of the generated formulas
must not appear in hand-written package code, and the numeric modules that
need them import ``sea_design._generated``.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "sea_design"

# spaces are removed before matching
FORBIDDEN = [
    r"sqrt\(1\+\(2\*zeta_d\*\*2",  # eq. (13)/(9) inner root
    r"16\*omega_c\*sigma_n",  # bandwidth residual (quartic)
    r"b\*c0\*q0\*\*2",  # Re Z_DOB numerator constant term
    r"c1\*q1\*\*2",  # Re Z_DOB numerator x^2 term
    r"4\*zeta_q\*zeta_d",  # eq. (29) denominator
]


def hand_written_sources():
    return [p for p in PKG.rglob("*.py") if "_generated" not in p.parts]


@pytest.mark.parametrize("pattern", FORBIDDEN)
def test_formula_not_retyped(pattern):
    hits = [
        str(p)
        for p in hand_written_sources()
        if re.search(pattern, re.sub(r"\s+", "", p.read_text()))
    ]
    assert not hits, f"{pattern!r} typed by hand in {hits}: use sea_design._generated"


@pytest.mark.parametrize(
    "module",
    [
        "tuning/paper.py",
        "tuning/vectorized.py",
        "tuning/problem.py",
        "passivity/rational.py",
        "passivity/vectorized.py",
    ],
)
def test_numeric_modules_use_generated_code(module):
    assert "_generated import formulas" in (PKG / module).read_text()


def test_the_rule_can_fail(tmp_path):
    text = "def f(omega_c, sigma_n):\n    return 16 * omega_c * sigma_n\n"
    assert re.search(FORBIDDEN[1], re.sub(r"\s+", "", text))
