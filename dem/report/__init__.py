"""Layer 8 — the self-contained HTML report of a pipeline run (:mod:`.html`).

The public names of :mod:`.html` are re-exported here: ``from dem import report``.

May import: layers 0–7.
"""
from .html import *  # noqa: F401,F403
from .html import __all__  # noqa: F401

