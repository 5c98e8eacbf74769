"""Write tests/data/recording/roundtrip.mcap again: the round-trip scenario run at its seed and
exported (``cohortsim run`` then ``cohortsim export --mcap``). Run it only in a commit that
changes what the export writes or the scenario, and say so in that commit:

    python -m tests.recordings.make_data
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import cohortsim as cs
from cohortsim.recordings.export import tables_from_run, write_mcap

DATA = Path(__file__).resolve().parents[1] / "data" / "recording"
SCENARIO = DATA / "roundtrip.yaml"
MCAP = DATA / "roundtrip.mcap"


def fresh_tables():  # noqa: ANN201 - cohortsim.formats.tables.Tables
    """The tables of a fresh run of the round-trip scenario, as the export makes them."""
    with tempfile.TemporaryDirectory() as tmp:
        cs.run(cs.load_scenario(SCENARIO), "auction", out_dir=Path(tmp) / "run")
        return tables_from_run(Path(tmp) / "run")


def main() -> None:
    if sys.argv[1:]:
        sys.exit("usage: python -m tests.recordings.make_data")
    n = write_mcap(fresh_tables(), MCAP)
    print(f"wrote {MCAP} ({n} messages, {MCAP.stat().st_size // 1024} KiB)")


if __name__ == "__main__":
    main()
