"""rotordx: pedestal-looseness simulation and diagnosis for rotating machinery.

The Rust library, from Python: ``simulate`` a rotor with a loose pedestal, extract the
``features`` of a record, ``diagnose`` it (the dict ``rotordx diagnose --json`` prints) and
``generate`` labelled datasets (``dataset.parquet`` for pandas, polars, pyarrow), ``identify``
the looseness parameters and build a ``twin`` of one rotor file. Arrays are
1-D numpy float64 in metres; bad input raises ``ValueError``, internal failures
``RuntimeError``. Every call that computes releases the GIL, so threads run in parallel.

>>> import rotordx
>>> r = rotordx.simulate(rpm=4000.0, kb1_ratio=0.0055, settle_s=1.0, duration_s=1.0)
>>> d = rotordx.diagnose(r["y_m"], z=r["z_m"], fs_hz=r["fs_hz"], rpm=4000.0)
>>> d["severity"] != "tight"
True
"""

from ._rotordx import (
    FEATURE_NAMES,
    FEATURE_SET_VERSION,
    __version__,
    diagnose,
    features,
    generate,
    identify,
    simulate,
    twin,
)

__all__ = [
    "FEATURE_NAMES",
    "FEATURE_SET_VERSION",
    "__version__",
    "diagnose",
    "features",
    "generate",
    "identify",
    "simulate",
    "twin",
]
