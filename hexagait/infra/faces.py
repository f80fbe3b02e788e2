"""The packages' faces: each layer's ``__init__`` names what other layers may import, and
loads each name from its owning module on first use (PEP 562), so that importing one light
module of a layer (the command line's options, say) does not import the whole layer."""

from __future__ import annotations

from collections.abc import Callable
from importlib import import_module
from typing import Any


def lazy_names(package: str, owners: dict[str, str]) -> Callable[[str], Any]:
    """A face's module ``__getattr__``: ``owners`` maps each public name to the module that
    defines it. (Submodules need no entry: ``from package import module`` imports them.)"""

    def __getattr__(name: str) -> Any:
        owner = owners.get(name)
        if owner is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        return getattr(import_module(owner), name)

    return __getattr__
