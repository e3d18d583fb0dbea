"""Provoke a corpus case and judge its error (plain asserts, usable without pytest).

``python -m bad_models.runner CASE_ID`` (with ``tests/`` on ``sys.path``) runs one case in
a fresh process, so that a case that spins can be killed at its timeout; exit status 0
when the error is as expected, 1 with the reason on stdout otherwise.
"""

from __future__ import annotations

import contextlib
import io
import sys
from dataclasses import dataclass

import acausal as ac
from acausal.errors import AcausalError
from tests.bad_models import BY_ID, FORBIDDEN, Case


class CaseTimeout(BaseException):
    """Raised by the test's alarm when a case runs too long (never judged as the case's
    error: it derives from BaseException and is re-raised by :func:`provoke`)."""


@dataclass
class Outcome:
    """What happened: the exception (None if none escaped), its message, and the stage."""

    exc: BaseException | None
    message: str
    type_name: str
    stage: str
    returned: object = None


def _expected_stage(case: Case) -> str:
    return {"simulate": "run", "initialize": "run"}.get(case.trigger, case.trigger)


def provoke(case: Case) -> Outcome:
    """Run the case's trigger and capture what comes out."""
    stage = case.trigger
    try:
        if case.trigger == "flatten":
            value = ac.flatten(case.model, dict(case.overrides))
        elif case.trigger == "compile":
            value = ac.compile(case.model, dict(case.overrides), **dict(case.kwargs))
        elif case.trigger in ("simulate", "initialize"):
            m = ac.compile(case.model, dict(case.overrides))
            stage = "run"
            if case.trigger == "simulate":
                value = m.simulate(case.stop_time, **dict(case.kwargs))
            else:
                value = m.initialize(**dict(case.kwargs))
        elif case.trigger == "call":
            value = case.call()
        elif case.trigger == "cli":
            from acausal.cli import main

            err = io.StringIO()
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                rc = main(list(case.argv))
            text = err.getvalue()
            if rc == 2 and text.startswith("acausal: error: "):
                name, _, message = text[len("acausal: error: "):].partition(": ")
                return Outcome(None, message.strip(), name, "cli", rc)
            return Outcome(None, text, "", "cli", rc)
        else:
            raise ValueError(f"unknown trigger {case.trigger!r}")
    except CaseTimeout:
        raise
    except BaseException as exc:  # noqa: BLE001 - we judge whatever comes out
        if isinstance(exc, (SystemExit, KeyboardInterrupt)) and case.trigger != "cli":
            raise
        return Outcome(exc, str(exc), type(exc).__name__, stage)
    return Outcome(None, "", "", stage, value)


def judge(case: Case) -> None:
    """Raise AssertionError unless the case fails the way its registry entry says."""
    out = provoke(case)
    if case.trigger == "cli":
        assert out.exc is None, (
            f"the command line let {out.type_name} escape (a bare traceback): {out.message}")
        assert out.returned == 2, f"exit status {out.returned}, stderr {out.message!r}"
        allowed = {c.__name__ for c in _subclasses(case.exception) | {case.exception}}
        assert out.type_name in allowed, (
            f"expected {case.exception.__name__}, got {out.type_name}: {out.message}")
    else:
        assert out.exc is not None, (
            f"no error: {case.trigger} returned {out.returned!r}")
        assert out.stage == _expected_stage(case), (
            f"failed at the {out.stage} stage instead of {_expected_stage(case)}: "
            f"{out.type_name}: {out.message}")
        assert isinstance(out.exc, AcausalError), (
            f"bare {out.type_name} from inside the library (not an acausal.errors "
            f"exception): {out.message}")
        assert isinstance(out.exc, case.exception), (
            f"expected {case.exception.__name__}, got {out.type_name}: {out.message}")
    msg = out.message
    assert msg.strip(), "empty message"
    for s in case.contains:
        assert s in msg, f"message lacks {s!r}:\n{msg}"
    for s in case.not_contains + FORBIDDEN:
        assert s not in msg, f"message contains {s!r}:\n{msg}"
    if case.check is not None and out.exc is not None:
        result = case.check(out.exc)
        assert result is None or result, f"attribute check failed for:\n{msg}"


def _subclasses(cls: type) -> set[type]:
    out = set()
    for c in cls.__subclasses__():
        out.add(c)
        out |= _subclasses(c)
    return out


def main(argv: list[str]) -> int:
    case = BY_ID[argv[0]]
    try:
        judge(case)
    except AssertionError as err:
        print(err)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
