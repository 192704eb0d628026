"""Count the public callables of dpcopt and formulations and how well their docstrings follow numpydoc.

``python tools/docstring_census.py`` prints the totals; ``--missing`` lists what lacks what.
A callable is public when its module and its name have no leading underscore and, if the
module has an ``__all__``, it is listed there; for classes, their public methods count too. "Full" means: a summary line, every
parameter documented under Parameters, a Returns (or Yields) section for functions that
return something, and an Examples section.
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import os
import pkgutil
import sys
from pathlib import Path

from numpydoc.docscrape import FunctionDoc

# DPCOPT_ROOT: census another checkout with this script (default: the one it lives in)
ROOT = Path(os.environ.get("DPCOPT_ROOT", Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(ROOT))
PACKAGES = ("dpcopt", "formulations")


def modules():
    for name in PACKAGES:
        pkg = importlib.import_module(name)
        yield pkg
        for info in pkgutil.walk_packages(pkg.__path__, prefix=f"{name}."):
            if any(part.startswith("_") for part in info.name.split(".")[1:]):
                continue
            if ".cli." in info.name or info.name.endswith(".__main__"):
                continue
            yield importlib.import_module(info.name)


def callables():
    seen = set()
    for mod in modules():
        public = getattr(mod, "__all__", None)
        for name, obj in vars(mod).items():
            if name.startswith("_") or getattr(obj, "__module__", None) != mod.__name__:
                continue
            if public is not None and name not in public:
                continue  # a module's __all__, when it has one, says what is public
            if not (inspect.isfunction(obj) or inspect.isclass(obj)):
                continue
            key = f"{mod.__name__}.{name}"
            if key in seen:
                continue
            seen.add(key)
            yield key, obj
            if inspect.isclass(obj):
                for mname, member in vars(obj).items():
                    if mname.startswith("_"):
                        continue
                    if inspect.isfunction(member):
                        yield f"{key}.{mname}", member


def parameters(obj) -> list[str]:
    """The parameters a docstring must describe (for a class: those of its own ``__init__``).

    A class that inherits its ``__init__`` (an exception subclass, say) documents
    nothing new: its parent's docstring does.
    """
    if inspect.isclass(obj):
        if "__init__" not in vars(obj) or getattr(obj, "_is_protocol", False):
            return []  # inherited, or a typing.Protocol's placeholder
        target = obj.__init__
    else:
        target = obj
    try:
        sig = inspect.signature(target)
    except (TypeError, ValueError):
        return []
    names = []
    for p in sig.parameters.values():
        if p.name in ("self", "cls"):
            continue
        if p.kind is p.VAR_POSITIONAL:
            names.append("*" + p.name)
        elif p.kind is p.VAR_KEYWORD:
            names.append("**" + p.name)
        else:
            names.append(p.name)
    return names


def documented(obj) -> set[str]:
    doc = FunctionDoc(obj) if not inspect.isclass(obj) else FunctionDoc(obj, role="class")
    names = set()
    sections = ["Parameters", "Other Parameters"]
    if inspect.isclass(obj):
        sections.append("Attributes")  # a frozen dataclass's fields are its parameters
    for section in sections:
        for item in doc[section]:
            for n in item.name.replace(" ", "").split(","):
                names.add(n)
                names.add(n.lstrip("*"))
    return names


def missing(obj) -> list[str]:
    """What the docstring of ``obj`` lacks for full numpydoc."""
    text = inspect.getdoc(obj) or ""
    if not text.strip():
        return ["docstring"]
    try:
        doc = FunctionDoc(obj) if not inspect.isclass(obj) else FunctionDoc(obj, role="class")
    except Exception as exc:  # a docstring numpydoc cannot parse
        return [f"parse error: {exc}"]
    lacks = []
    have = documented(obj)
    undocumented = [p for p in parameters(obj) if p not in have and p.lstrip("*") not in have]
    if undocumented:
        lacks.append("Parameters: " + ", ".join(undocumented))
    if inspect.isfunction(obj) and not isinstance(obj, property):
        ret = inspect.signature(obj).return_annotation
        returns_none = ret in (None, "None") or obj.__name__ in ("__init__",)
        if not returns_none and not (doc["Returns"] or doc["Yields"]):
            lacks.append("Returns")
    if not doc["Examples"]:
        lacks.append("Examples")
    return lacks


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--missing", action="store_true", help="list what each callable lacks")
    args = ap.parse_args()
    rows = [(key, missing(obj), parameters(obj)) for key, obj in callables()]
    full = sum(1 for _, lacks, _ in rows if not lacks)
    params_ok = sum(
        1
        for _, lacks, _ in rows
        if not any(x.startswith(("Parameters", "docstring", "parse")) for x in lacks)
    )
    print(f"public callables: {len(rows)}")
    print(f"every parameter documented: {params_ok}")
    print(f"full numpydoc (parameters, returns, examples): {full}")
    if args.missing:
        for key, lacks, _ in rows:
            if lacks:
                print(f"{key}: {'; '.join(lacks)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
