"""``python -m beaconpursuit``: the command line of :mod:`beaconpursuit.cli`."""

from __future__ import annotations

from .cli import main

if __name__ == "__main__":
    main()
