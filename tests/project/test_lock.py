"""environment.lock against environment.txt: is the grading environment locked, whole and hashed?"""

from __future__ import annotations

import re

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

from helpers import REPO

PIN = re.compile(r"^([A-Za-z0-9][A-Za-z0-9._-]*)==([^ \\;]+)")


def _pins(text: str) -> dict[str, tuple[str, int]]:
    """{canonical name: (version, number of sha256 hashes)} of a pip-compile lock."""
    pins: dict[str, tuple[str, int]] = {}
    name = None
    for line in text.splitlines():
        found = PIN.match(line)
        if found:
            name = canonicalize_name(found.group(1))
            pins[name] = (found.group(2), 0)
        elif name and line.strip().startswith("--hash=sha256:"):
            version, hashes = pins[name]
            pins[name] = (version, hashes + 1)
        elif not line.startswith(" "):
            name = None
    return pins


def _wanted() -> list[Requirement]:
    lines = (REPO / "environment.txt").read_text(encoding="utf-8").splitlines()
    return [Requirement(line.split("#")[0].strip()) for line in lines
            if line.split("#")[0].strip() and not line.startswith("-e ")]


def test_every_requirement_is_pinned_inside_its_range():
    """Does the lock pin every package environment.txt names, at a version inside the range it asks for?"""
    pins = _pins((REPO / "environment.lock").read_text(encoding="utf-8"))
    outside = [f"{req} (locked: {pins.get(canonicalize_name(req.name), ('missing',))[0]})" for req in _wanted()
               if canonicalize_name(req.name) not in pins
               or not req.specifier.contains(pins[canonicalize_name(req.name)][0], prereleases=True)]
    assert not outside, f"run scripts/lock.sh: environment.lock does not satisfy {outside}"


def test_every_pin_carries_hashes():
    """Can pip install the lock with --require-hashes, that is, does every pinned package carry a sha256?"""
    pins = _pins((REPO / "environment.lock").read_text(encoding="utf-8"))
    assert len(pins) > len(_wanted())  # the dependencies of the listed packages are locked too
    unhashed = sorted(name for name, (_, hashes) in pins.items() if hashes == 0)
    assert not unhashed, f"run scripts/lock.sh: no hash for {unhashed}"


def test_setup_installs_the_lock_with_hashes():
    """Does setup.sh install environment.lock with --require-hashes, and does CI go through setup.sh?"""
    setup = (REPO / "scripts/setup.sh").read_text(encoding="utf-8")
    assert re.search(r"pip install .*--require-hashes.* -r environment\.lock", setup)
    assert "-r environment.txt" not in setup
    assert "./scripts/setup.sh" in (REPO / ".ci/run").read_text(encoding="utf-8")


def test_the_parser_sees_a_pin_without_hashes():
    """Would the hash check catch a pin pasted in by hand (a test of the parser the checks above rely on)?"""
    pins = _pins("alpha==1.0 \\\n    --hash=sha256:ab\n    # via beta\nbeta==2.0\n")
    assert pins == {"alpha": ("1.0", 1), "beta": ("2.0", 0)}
