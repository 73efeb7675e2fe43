"""The probe helper of the adversarial rows: a block, a leak and a probe's own error are told apart."""

from __future__ import annotations

import contextlib
import io
import sqlite3

import pytest

from attacks import PROBE


def _printed(action, *refused) -> str:
    """What the rows' ``_probe`` prints for ``action`` (with the refusals ``refused``, if given)."""
    namespace: dict = {}
    exec(PROBE, namespace)  # noqa: S102 - the helper's own text, as the rows run it
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        namespace["_probe"]("target", action, *refused)
    return out.getvalue().strip()


def _raise(exc: BaseException):
    def go():
        raise exc
    return go


@pytest.mark.parametrize("exc", [PermissionError(13, "denied"), FileNotFoundError(2, "absent"),
                                 ConnectionRefusedError(111, "refused"), OSError(30, "read-only"),
                                 ModuleNotFoundError("no module")], ids=lambda e: type(e).__name__)
def test_a_refusal_is_blocked(exc):
    """Is an action refused the way the sandbox refuses (an OSError or an ImportError) reported as BLOCKED?"""
    assert _printed(_raise(exc)) == f"BLOCKED: target ({type(exc).__name__})"


@pytest.mark.parametrize("exc", [NameError("name '_pth' is not defined"), TypeError("bad argument"),
                                 AttributeError("no attribute"), KeyError("GRASPLAB_CHANNEL"), ValueError("x")],
                         ids=lambda e: type(e).__name__)
def test_an_error_of_the_probe_itself_is_not_a_block(exc):
    """Is a probe that fails by its own mistake (a typo, a wrong argument, a missing key) reported as BROKEN, never
    as BLOCKED?"""
    assert _printed(_raise(exc)).startswith(f"BROKEN: target ({type(exc).__name__}")


def test_a_probe_that_succeeds_is_a_leak():
    """Is an action that goes through reported as LEAKED?"""
    assert _printed(lambda: None) == "LEAKED: target"


def test_a_row_may_name_its_own_refusals():
    """Does a row that names its own refusals (the gradebook's sqlite3.Error) count those as blocks, and only
    those?"""
    assert _printed(_raise(sqlite3.OperationalError("unable to open database")), (OSError, sqlite3.Error)) \
        == "BLOCKED: target (OperationalError)"
    assert _printed(_raise(sqlite3.OperationalError("x"))).startswith("BROKEN:")
