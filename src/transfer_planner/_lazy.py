"""Lazy re-exports of a package's public names (PEP 562 ``__getattr__``).

A package's ``__init__`` names what it exports and from which submodule; the submodule is imported
on first use of one of its names, so ``import transfer_planner.robot`` costs nothing until
``transfer_planner.robot.solve_pad_ik`` (scipy) is used, and ``plan`` never pays for a module it
does not run.

Usage, at the end of a package's ``__init__.py``::

    __getattr__, __dir__ = lazy_exports(__name__, {"solve_pad_ik": "ik", ...})

A name that is also a submodule's name (``timing.retime``, the function in ``timing/retime.py``)
stays the function, as with eager re-exports: ``keep_functions`` installs a module class whose
``__setattr__`` ignores the import system binding the submodule over it.
"""

from __future__ import annotations

import importlib
import sys
import types
from collections.abc import Callable, Mapping


def lazy_exports(package: str, exports: Mapping[str, str], *, keep_functions: bool = False) -> tuple[Callable, Callable]:
    """``(__getattr__, __dir__)`` of ``package`` that import ``package.<exports[name]>`` on first use of ``name``."""
    exports = dict(exports)

    def __getattr__(name: str):
        module = exports.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f"{package}.{module}"), name)
        sys.modules[package].__dict__[name] = value  # cached: later look-ups do not come here
        return value

    def __dir__() -> list[str]:
        return sorted(set(sys.modules[package].__dict__) | set(exports))

    if keep_functions:
        shadowed = {name for name, module in exports.items() if name == module}

        class _Package(types.ModuleType):
            def __setattr__(self, name, value):
                if name in shadowed and isinstance(value, types.ModuleType):
                    return  # the submodule ``package.name`` was imported: ``package.name`` stays its function
                super().__setattr__(name, value)

        sys.modules[package].__class__ = _Package
    return __getattr__, __dir__
