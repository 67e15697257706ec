"""Type stubs of the native module (python/src/lib.rs)."""

import os
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

__version__: str
FEATURE_SET_VERSION: int
FEATURE_NAMES: list[str]

FloatArray = npt.NDArray[np.float64]
PathLike = str | os.PathLike[str]

def simulate(
    *,
    preset: str | None = None,
    rotor: PathLike | None = None,
    rpm: float = 4000.0,
    ramp: tuple[float, float] | None = None,
    kb1_ratio: float | None = None,
    kb_n_m: float | None = None,
    delta1_m: float | None = None,
    cbl_ns_m: float | None = None,
    law: Literal["continuous", "secant"] | None = None,
    steps_per_rev: int = 512,
    settle_s: float = 2.0,
    duration_s: float = 2.0,
    fs_hz: float = 10240.0,
    from_steady_state: bool = False,
    solver: Literal["auto", "reference", "modal", "reduced"] = "auto",
    probes: list[str] | None = None,
) -> dict[str, Any]:
    """Simulate the rotor with the loose pedestal; see ``help(rotordx.simulate)``."""

def features(
    y: FloatArray,
    *,
    fs_hz: float,
    z: FloatArray | None = None,
    rpm: float | None = None,
    probe_angles: tuple[float, float] | None = None,
) -> dict[str, float]:
    """The feature vector of a record (name -> value, nan where absent)."""

def diagnose(
    y: FloatArray,
    *,
    fs_hz: float,
    z: FloatArray | None = None,
    rpm: float | None = None,
    last_revs: int | None = None,
    spin: Literal["auto", "y-to-z", "z-to-y"] = "auto",
    probe_angles: tuple[float, float] | None = None,
    baseline: tuple[FloatArray, FloatArray | None, float] | None = None,
    baseline_rpm: float | None = None,
    model: PathLike | None = None,
    ranges: PathLike | None = None,
    baseline_model: PathLike | None = None,
) -> dict[str, Any]:
    """Diagnose a record: the dict ``rotordx diagnose --json`` prints."""

def generate(
    spec: PathLike,
    out: PathLike,
    threads: int | None = None,
    *,
    shard: tuple[int, int] | None = None,
    count: int | None = None,
    signals: Literal["npy", "csv", "none"] = "npy",
) -> str:
    """Generate a labelled dataset; returns its directory."""

def identify(
    y: FloatArray,
    *,
    fs_hz: float,
    z: FloatArray | None = None,
    rpm: float | None = None,
    spin: Literal["auto", "y-to-z", "z-to-y"] = "auto",
    probe_angles: tuple[float, float] | None = None,
    model: PathLike | None = None,
    refine: bool = False,
    rotor: PathLike | None = None,
    preset: str | None = None,
    baseline: tuple[FloatArray, FloatArray | None, float] | None = None,
    budget_s: float = 30.0,
) -> dict[str, Any]:
    """k_b1/k_b, delta1 and c_bl with 90 % intervals: the dict ``rotordx identify --json`` prints
    (``refine=True``: with stage 2, a fit by simulation of ``rotor``/``preset``, against the
    tight record ``baseline`` when given, as ``identify --refine [--baseline]``)."""

def twin(
    rotor: PathLike,
    out: PathLike,
    *,
    rpm_range: tuple[float, float] | None = None,
    baseline: PathLike | None = None,
    rpm: float | None = None,
    signals: int = 2000,
    seed: int = 42,
    threads: int | None = None,
) -> dict[str, Any]:
    """Build a machine twin of a rotor file (design-only or calibrated) and write it to ``out``."""
