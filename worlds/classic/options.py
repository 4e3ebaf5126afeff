"""Deprecated location of :func:`worlds.options.check_option`; import it from :mod:`worlds.options`.

Kept for one version so that world files written from the old ``becca new-world``
template keep importing.
"""

import warnings

from worlds.options import check_option

__all__ = ["check_option"]

warnings.warn(
    "worlds.classic.options is deprecated; import check_option from worlds.options",
    DeprecationWarning,
    stacklevel=2,
)
