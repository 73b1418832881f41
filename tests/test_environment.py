"""The environment is the lock: every pinned package imports, and nothing is missing."""

import importlib
import importlib.metadata
import re
from pathlib import Path

import pytest

LOCK = Path(__file__).resolve().parent.parent / "environment.txt"
PINS = [tuple(line.split("==")) for line in LOCK.read_text(encoding="utf-8").splitlines()
        if line and not line.startswith("#")]


def top_level_modules(package):
    """The importable top-level modules a distribution installs (from its RECORD)."""
    files = importlib.metadata.distribution(package).files or []
    names = set()
    for file in files:
        first = file.parts[0]
        if first.endswith((".dist-info", ".data")) or first in ("..", "__pycache__", "bin"):
            continue
        name = first.removesuffix(".py")
        if re.fullmatch(r"[A-Za-z_]\w*", name) and (len(file.parts) > 1 or first.endswith(".py")):
            names.add(name)
    return sorted(names)


@pytest.mark.filterwarnings("ignore::DeprecationWarning")  # what a package warns of on import
@pytest.mark.parametrize(("package", "version"), PINS, ids=[name for name, _ in PINS])
def test_every_pinned_package_is_installed_at_its_version_and_imports(package, version):
    assert importlib.metadata.version(package) == version
    modules = top_level_modules(package)
    files = importlib.metadata.distribution(package).files or []
    if not any(str(f).endswith(".py") for f in files):  # a metapackage (jupyter): its parts
        pinned = {re.sub(r"[-_.]+", "-", name).lower() for name, _ in PINS}
        for requirement in importlib.metadata.requires(package) or []:
            name = re.match(r"[A-Za-z0-9_.-]+", requirement)[0]
            assert re.sub(r"[-_.]+", "-", name).lower() in pinned, requirement
        return
    assert modules, f"{package} installs no importable module"
    for module in modules:
        if module.startswith("_") or module in ("tests", "test", "testing"):
            continue
        importlib.import_module(module)


def test_the_packages_left_out_of_the_lock_are_not_installed():
    for package in ("rfc3987-syntax", "lark"):
        with pytest.raises(importlib.metadata.PackageNotFoundError):
            importlib.metadata.version(package)
