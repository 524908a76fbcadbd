"""Checkpoint files: the case (TOML) and the world's full state, in one .npz.

A world made from the same case and loaded with the saved state continues
bitwise as the world that saved it (sph_world_load_state), so a restarted run
ends in exactly the state of an uninterrupted one. The file holds only plain
arrays (no pickles): the format tag, the library version, the case text, the
state bytes and a small TOML table of run progress (what the run that wrote
it needs to go on: its rows, its snapshots, its time spent).
"""
from __future__ import annotations

import os
import tomllib
from typing import Any

import numpy
import tomli_w

from .cases import Case
from .files import atomic_write
from .library import version
from .simulation import Simulation

FORMAT = "sphwall-checkpoint-1"


def write_checkpoint(path: str | os.PathLike, sim: Simulation, **progress: Any) -> None:
    """Write sim's case and state to `path`; `progress` (TOML-able values) is stored alongside.
    The file is replaced atomically, so a run killed while writing leaves the previous one."""
    if sim.case is None:
        raise ValueError("a checkpoint stores the case: this simulation was not made from one")
    state = sim.save_state()
    with atomic_write(path) as f:
        numpy.savez(
            f,
            format=numpy.array(FORMAT),
            library=numpy.array(version()),
            case=numpy.array(sim.case.to_toml()),
            progress=numpy.array(tomli_w.dumps(progress)),
            state=numpy.frombuffer(state, dtype=numpy.uint8),
        )


def read_checkpoint(path: str | os.PathLike, *, n_threads: int | None = None) -> tuple[Simulation, dict]:
    """(Simulation, progress dict) from a checkpoint file; the simulation continues
    bitwise as the one that saved it, on any thread count."""
    with numpy.load(path, allow_pickle=False) as data:
        if "format" not in data or str(data["format"]) != FORMAT:
            raise ValueError(f"{path}: not a {FORMAT} file")
        case = Case.from_toml(str(data["case"]))
        progress = tomllib.loads(str(data["progress"]))
        state = data["state"].tobytes()
        saved_by = str(data["library"])
    sim = Simulation(case, n_threads=n_threads)
    try:
        sim.load_state(state)
    except Exception as e:
        e.add_note(f"checkpoint {path} was written by libsph {saved_by}, this is {version()}")
        raise
    return sim, progress
