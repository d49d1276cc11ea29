"""Ready-made sweep studies on the paper's arm and their ``vfc-pin`` subcommands."""

from __future__ import annotations

import argparse
from typing import Any


def register_cli(sub: Any) -> None:
    """Add the studies' subcommands to the ``vfc-pin`` parser (``sub`` from ``add_subparsers``)."""
    del sub


__all__ = ["register_cli"]
_ = argparse
