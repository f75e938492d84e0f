"""Start-up stays cheap: importing gustwing, ``--version`` and ``models`` load no heavy library.

Each check runs in a fresh interpreter (``sys.modules`` of this test process
already holds everything the other tests imported).
"""

from __future__ import annotations

import importlib
import json
import subprocess
import sys

import pytest

HEAVY = ("matplotlib", "sympy", "distributed", "dask", "casadi", "pyarrow", "control", "scipy")
PACKAGES = (
    "gustwing",
    "gustwing.aero",
    "gustwing.analysis",
    "gustwing.bondgraph",
    "gustwing.experiments",
    "gustwing.gusts",
    "gustwing.models",
    "gustwing.signals",
    "gustwing.simulate",
    "gustwing.sweep",
)


def _loaded_after(code: str) -> set[str]:
    """Top-level package names in ``sys.modules`` after running ``code`` in a fresh Python."""
    report = "import json, sys\nprint(json.dumps(sorted({m.split('.')[0] for m in sys.modules})))"
    probe = f"{code}\n{report}"
    out = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, check=True, timeout=120
    ).stdout
    return set(json.loads(out.splitlines()[-1]))


@pytest.mark.parametrize("package", PACKAGES)
def test_importing_a_package_loads_no_heavy_library(package):
    loaded = _loaded_after(f"import {package}")
    assert not loaded & set(HEAVY), f"import {package} loads {sorted(loaded & set(HEAVY))}"


def test_import_gustwing_loads_no_numpy():
    assert "numpy" not in _loaded_after("import gustwing")


def test_version_loads_no_numpy():
    code = (
        "import contextlib, io\nfrom gustwing.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n    main(['--version'])"
    )
    loaded = _loaded_after(code)
    assert not loaded & {"numpy", *HEAVY}, sorted(loaded & {"numpy", *HEAVY})


def test_building_the_builtin_models_needs_no_scipy():
    # `gustwing models` builds all five to count their states: the state
    # count comes from causality, not from the (SciPy) sparse state space
    code = (
        "import contextlib, io\nfrom gustwing.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n    main(['models'])"
    )
    loaded = _loaded_after(code)
    assert not loaded & set(HEAVY), sorted(loaded & set(HEAVY))


@pytest.mark.parametrize("package", PACKAGES)
def test_lazy_exports_resolve(package):
    mod = importlib.import_module(package)
    for name in mod.__all__:
        assert getattr(mod, name) is not None, name
    assert set(mod.__all__) <= set(dir(mod))
    with pytest.raises(AttributeError):
        mod.no_such_name  # noqa: B018


def test_star_import_and_identity():
    ns: dict[str, object] = {}
    exec("from gustwing.simulate import *", ns)
    from gustwing.simulate._simulate import simulate

    assert ns["simulate"] is simulate
    import gustwing
    from gustwing.bondgraph._graph import BondGraph

    assert gustwing.BondGraph is BondGraph


def test_a_plain_signal_spec_needs_no_gust_library():
    # a step needs neither SciPy nor the gusts; a gust spec brings both in
    step = "from gustwing.simulate import parse_signal\nparse_signal('step:1', name='F')"
    assert "scipy" not in _loaded_after(step)
    gust = step.replace("'step:1'", "'one-minus-cosine:H=9,V=8'")
    assert "scipy" in _loaded_after(gust)
