"""The examples in the public docstrings run and print what they say (doctest).

Every name of ``sea_design.__all__`` is searched (its docstring and, for a
class, its methods'); the expected outputs in the docstrings were computed
independently of these tests and are checked here, so a changed result fails.
"""

from __future__ import annotations

import doctest

import pytest

import sea_design as sd

FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE
#: Public names whose docstrings must carry at least one example (the entry points).
MUST_HAVE_EXAMPLES = (
    "Actuator",
    "DobFilter",
    "tune_pd",
    "alpha_max",
    "check_passivity",
    "discretize",
    "DiscreteController",
    "design_export",
    "render_export",
    "step_response",
)


def _tests(name: str) -> list[doctest.DocTest]:
    finder = doctest.DocTestFinder(exclude_empty=True)
    obj = getattr(sd, name)
    module = getattr(obj, "__module__", None)
    if not isinstance(module, str) or not module.startswith("sea_design"):
        return []  # a constant (float, str): no docstring of its own
    tests = finder.find(obj, name=f"sea_design.{name}", globs={"sd": sd})
    # keep the examples defined in sea_design (not inherited from Exception, float, ...)
    return [t for t in tests if t.examples and (t.filename or "").find("sea_design") >= 0]


ALL = {name: _tests(name) for name in sd.__all__}


@pytest.mark.parametrize("name", [n for n, t in ALL.items() if t])
def test_docstring_examples(name):
    runner = doctest.DocTestRunner(optionflags=FLAGS)
    for t in ALL[name]:
        runner.run(t)
    res = runner.summarize(verbose=False)
    assert res.failed == 0, f"{res.failed} of {res.attempted} examples of {name} failed"


def test_entry_points_have_examples():
    missing = [n for n in MUST_HAVE_EXAMPLES if not ALL[n]]
    assert not missing, f"no docstring examples: {missing}"
