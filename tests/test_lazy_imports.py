"""Lazy package exports (``transfer_planner._lazy``): every public name resolves to what the eager
imports gave, importing a package costs nothing until a name is used, and ``timing.retime`` stays
the function although ``timing/retime.py`` is also a submodule. Each check runs in a fresh
interpreter (what is imported depends on what ran before)."""

import subprocess
import sys

import pytest

PACKAGES = ("transfer_planner.robot", "transfer_planner.timing", "transfer_planner.report")


def _run(code: str) -> str:
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    return r.stdout.strip()


@pytest.mark.parametrize("package", PACKAGES)
def test_every_public_name_resolves_from_its_module(package):
    out = _run(
        "import importlib, inspect\n"
        f"pkg = importlib.import_module({package!r})\n"
        "bad = []\n"
        "for name in pkg.__all__:\n"
        "    value = getattr(pkg, name)\n"
        "    home = getattr(value, '__module__', None)\n"
        "    if name not in dir(pkg) or (inspect.isclass(value) or inspect.isfunction(value)) and not home.startswith(pkg.__name__):\n"
        "        bad.append(name)\n"
        "print(len(pkg.__all__), bad)\n")
    n, bad = out.split(" ", 1)
    assert int(n) > 5 and bad == "[]"


def test_packages_import_nothing_heavy_until_used():
    out = _run(
        "import sys\n"
        "import transfer_planner.robot, transfer_planner.timing, transfer_planner.report\n"
        "print([m for m in ('scipy.optimize', 'toppra', 'ruckig', 'pinocchio', 'plotly', 'yourdfpy') if m in sys.modules])\n")
    assert out == "[]"


def test_retime_stays_the_function_whichever_import_comes_first():
    out = _run(
        "import transfer_planner.timing.retime as first\n"  # the submodule, imported as such
        "from transfer_planner.timing import retime, RetimeSettings\n"
        "from transfer_planner.timing.retime import retime as direct\n"
        "import sys\n"
        "print(callable(retime) and retime is direct and first is direct, sys.modules['transfer_planner.timing.retime'].retime is direct)\n")
    assert out == "True True"
