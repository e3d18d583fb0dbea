"""``matplotlib.pyplot`` on the non-interactive Agg backend, for every script in this folder.

A module of its own (not in ``_paper_common``) because ``oscillation_test_case`` needs it and
``_paper_common`` imports ``oscillation_test_case`` at its top. matplotlib is imported only
when :func:`pyplot` is called, so importing this module costs nothing.
"""

from __future__ import annotations

from typing import Any


def pyplot() -> Any:
    """Select the Agg backend (PNG files, no display needed) and return ``matplotlib.pyplot``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
