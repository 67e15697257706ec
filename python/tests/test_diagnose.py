"""simulate -> features -> diagnose on the paper's cases, the CLI's answer on the same
record, errors and the GIL.

References: Ma et al. (2011), the k_b1/k_b = 0.0055 case at 4000 rev/min is loose (a P-3
response); a tight pedestal (k_b1 = k_b, the linear rotor) reads tight. The CLI
(`rotordx diagnose --json` on the same samples) is the reference for the dict."""

import json
import math
import subprocess
import threading
import time

import numpy as np
import pytest

import rotordx

RPM = 4000.0


@pytest.fixture(scope="module")
def loose():
    return rotordx.simulate(preset="ma2011", rpm=RPM, kb1_ratio=0.0055, settle_s=1.0, duration_s=1.0)


@pytest.fixture(scope="module")
def tight():
    return rotordx.simulate(preset="ma2011", rpm=RPM, kb1_ratio=1.0, settle_s=1.0, duration_s=1.0)


def test_simulate_returns_the_probe_channels(loose):
    n = len(loose["t_s"])
    assert n == round(1.0 * loose["fs_hz"])
    for k in ("t_s", "y_m", "z_m"):
        assert loose[k].dtype == np.float64 and loose[k].shape == (n,)
    assert set(loose["channels"]) == {"n6y", "n6z"}
    assert np.array_equal(loose["channels"]["n6y"], loose["y_m"])
    assert loose["t_s"][1] - loose["t_s"][0] == pytest.approx(1.0 / loose["fs_hz"])
    # the summary is `rotordx simulate --json`: its p-p is the array's
    pp = {p["name"]: p["pp_um"] for p in loose["summary"]["probes"]}
    assert pp["n6y"] == pytest.approx(np.ptp(loose["y_m"]) * 1e6, rel=1e-12)
    assert loose["motion_form"] is not None


def test_loose_case_reads_loose_and_tight_case_reads_tight(loose, tight):
    d = rotordx.diagnose(loose["y_m"], z=loose["z_m"], fs_hz=loose["fs_hz"], rpm=RPM)
    assert d["severity"] != "tight", d["severity"]
    assert d["loose_probability"] >= 0.5
    assert d["nonlinearity"]["significant"]
    t = rotordx.diagnose(tight["y_m"], z=tight["z_m"], fs_hz=tight["fs_hz"], rpm=RPM)
    assert t["severity"] == "tight"
    assert not t["nonlinearity"]["significant"]
    assert t["loose_probability"] < 0.5
    assert set(d["probabilities"]) == {"tight", "slight", "moderate", "severe"}


def test_features_are_the_ones_diagnose_reads(loose):
    f = rotordx.features(loose["y_m"], z=loose["z_m"], fs_hz=loose["fs_hz"], rpm=RPM)
    assert list(f) == rotordx.FEATURE_NAMES
    d = rotordx.diagnose(loose["y_m"], z=loose["z_m"], fs_hz=loose["fs_hz"], rpm=RPM, spin="y-to-z")
    for name, v in f.items():
        w = d["features"][name]
        if w is None:
            assert math.isnan(v), name
        else:
            assert v == w, name
    # y only: the orbit features are absent
    fy = rotordx.features(loose["y_m"], fs_hz=loose["fs_hz"], rpm=RPM)
    absent = {k for k, v in fy.items() if math.isnan(v)}
    assert absent and not any(math.isnan(f[k]) for k in absent), absent


def _cli_json(rotordx_bin, tmp_path, y, z, fs, *args):
    path = tmp_path / "rec.csv"
    with open(path, "w") as fh:
        fh.write("y_m,z_m\n")
        for a, b in zip(y, z):
            fh.write(f"{float(a)!r},{float(b)!r}\n")
    out = subprocess.run(
        [rotordx_bin, "diagnose", str(path), "--fs", repr(fs), "--json", *args],
        check=True, capture_output=True, text=True,
    )
    return json.loads(out.stdout)


def test_the_dict_is_what_diagnose_json_prints(loose, rotordx_bin, tmp_path):
    y, z, fs = loose["y_m"], loose["z_m"], loose["fs_hz"]
    for py_kw, cli in ((dict(rpm=RPM), ["--rpm", "4000"]), ({}, []), (dict(rpm=RPM, last_revs=30), ["--rpm", "4000", "--last-revs", "30"])):
        got = rotordx.diagnose(y, z=z, fs_hz=fs, **py_kw)
        want = _cli_json(rotordx_bin, tmp_path, y, z, fs, *cli)
        assert got == want, py_kw


def test_baseline_is_the_cli_baseline(loose, tight, rotordx_bin, tmp_path):
    got = rotordx.diagnose(loose["y_m"], z=loose["z_m"], fs_hz=loose["fs_hz"], rpm=RPM,
                           baseline=(tight["y_m"], tight["z_m"], tight["fs_hz"]))
    assert got["baseline"] is not None
    base = tmp_path / "base.csv"
    with open(base, "w") as fh:
        fh.write("y_m,z_m\n")
        for a, b in zip(tight["y_m"], tight["z_m"]):
            fh.write(f"{float(a)!r},{float(b)!r}\n")
    want = _cli_json(rotordx_bin, tmp_path, loose["y_m"], loose["z_m"], loose["fs_hz"], "--rpm", "4000", "--baseline", str(base))
    assert got == want


def test_model_may_be_a_calibrated_twin_read_against_its_stored_record(loose, tight, repo, rotordx_bin, tmp_path):
    # the twin is calibrated on the tight record and keeps it; the loose record is read
    # against it, as `diagnose --model twin.rdxm` does (channels matched by role: the
    # twin's record has n6y/n6z columns, the arrays are y and z)
    base = tmp_path / "tight.csv"
    subprocess.run([rotordx_bin, "simulate", "--rpm", "4000", "--kb1-ratio", "1", "--settle", "1",
                    "--probes", "n6y,n6z", "--out", str(base)], check=True, capture_output=True)
    twin = tmp_path / "twin.rdxm"
    built = rotordx.twin(repo / "models/rotors/ma2011.toml", twin, baseline=base, rpm=4000.0,
                         signals=60, seed=5)
    assert built["path"] == str(twin) and twin.is_file()
    assert built["calibration"]["rpm"] == 4000.0
    assert [t[0] for t in built["identify"]["targets"]] == ["kb1_ratio", "delta1_m", "cbl_ns_m"]
    assert "grouped hold-out" in built["report"]
    got = rotordx.diagnose(loose["y_m"], z=loose["z_m"], fs_hz=loose["fs_hz"], rpm=RPM, model=str(twin))
    assert "tight.csv" in got["baseline_model"]["stored"]
    assert got["baseline_model"]["pooled_with_model"] is True
    assert got["severity"] != "tight"
    want = _cli_json(rotordx_bin, tmp_path, loose["y_m"], loose["z_m"], loose["fs_hz"], "--rpm", "4000", "--model", str(twin))
    assert got == want
    healthy = rotordx.diagnose(tight["y_m"], z=tight["z_m"], fs_hz=tight["fs_hz"], rpm=RPM, model=str(twin))
    assert healthy["severity"] == "tight"
    # identify with the twin's own identification model, as `identify --identify-model --json`
    est = rotordx.identify(loose["y_m"], z=loose["z_m"], fs_hz=loose["fs_hz"], rpm=RPM, model=twin)
    path = tmp_path / "rec.csv"  # written by _cli_json above
    cli = subprocess.run([rotordx_bin, "identify", str(path), "--fs", repr(loose["fs_hz"]), "--rpm", "4000",
                          "--identify-model", str(twin), "--json"], check=True, capture_output=True, text=True)
    assert est == json.loads(cli.stdout)
    with pytest.raises(ValueError, match="not both"):
        rotordx.twin(repo / "models/rotors/ma2011.toml", tmp_path / "x.rdxm", rpm_range=(3000.0, 5000.0), baseline=base)
    assert not (tmp_path / "x.rdxm").exists()


def test_identify_is_the_cli_identify(loose, rotordx_bin, tmp_path):
    got = rotordx.identify(loose["y_m"], z=loose["z_m"], fs_hz=loose["fs_hz"], rpm=RPM)
    _cli_json(rotordx_bin, tmp_path, loose["y_m"], loose["z_m"], loose["fs_hz"])  # writes rec.csv
    cli = subprocess.run([rotordx_bin, "identify", str(tmp_path / "rec.csv"), "--fs", repr(loose["fs_hz"]),
                          "--rpm", "4000", "--json"], check=True, capture_output=True, text=True)
    assert got == json.loads(cli.stdout)
    # the paper's loose case: k_b1/k_b = 0.0055 is loose, its estimate well below 1
    k = next(e for e in got["stage1"] if e["name"] == "kb1_ratio")
    assert k["value"] < 0.5 and k["interval90"][0] <= k["value"] <= k["interval90"][1]


def test_identify_refine_is_the_cli_refine(loose, tight, rotordx_bin, tmp_path):
    # stage 2 against the machine's tight record, in Python and as `identify --refine --baseline`
    fs = loose["fs_hz"]
    got = rotordx.identify(loose["y_m"], z=loose["z_m"], fs_hz=fs, rpm=RPM, refine=True,
                           baseline=(tight["y_m"], tight["z_m"], fs), budget_s=4.0)
    _cli_json(rotordx_bin, tmp_path, tight["y_m"], tight["z_m"], fs)
    (tmp_path / "rec.csv").rename(tmp_path / "tight.csv")
    _cli_json(rotordx_bin, tmp_path, loose["y_m"], loose["z_m"], fs)
    cli = json.loads(subprocess.run(
        [rotordx_bin, "identify", str(tmp_path / "rec.csv"), "--fs", repr(fs), "--rpm", "4000", "--refine",
         "--budget", "4", "--baseline", str(tmp_path / "tight.csv"), "--json"],
        check=True, capture_output=True, text=True).stdout)
    assert got["stage1"] == cli["stage1"]
    # a time budget can stop the two runs at different evaluations; where both ran to the
    # end the fits are the same (the same simulations from the same start)
    for run in (got["stage2"], cli["stage2"]):
        assert 0.0 < run["kb1_ratio"] <= 1.0 and run["residual"] <= run["residual_start"]
    if got["stage2"]["evaluations"] == cli["stage2"]["evaluations"]:
        assert got["stage2"]["kb1_ratio"] == cli["stage2"]["kb1_ratio"]
    # the paper's loose case (k_b1/k_b = 0.0055) is fitted loose
    assert got["stage2"]["kb1_ratio"] < 0.05
    with pytest.raises(ValueError, match="refine=True"):
        rotordx.identify(loose["y_m"], fs_hz=fs, baseline=(tight["y_m"], None, fs))


def test_probe_angles_are_the_cli_probe_angles(loose, rotordx_bin, tmp_path):
    # the probes at +45 and -45 degrees: the record they would see
    c, s = np.cos(np.pi / 4), np.sin(np.pi / 4)
    y, z = loose["y_m"], loose["z_m"]
    u1, u2 = c * y + s * z, c * y - s * z
    # the CLI takes the two angles as two values (`45,-45` is refused: reported)
    got = rotordx.diagnose(u1, z=u2, fs_hz=loose["fs_hz"], rpm=RPM, probe_angles=(45.0, -45.0))
    want = _cli_json(rotordx_bin, tmp_path, u1, u2, loose["fs_hz"], "--rpm", "4000", "--probe-angles", "45,-45")
    assert got == want
    assert got["severity"] != "tight"
    with pytest.raises(ValueError, match="20"):
        rotordx.diagnose(u1, z=u2, fs_hz=loose["fs_hz"], probe_angles=(10.0, 15.0))
    # identify takes the same frame by the same path: its dict is the CLI's on the same file
    est = rotordx.identify(u1, z=u2, fs_hz=loose["fs_hz"], rpm=RPM, probe_angles=(45.0, -45.0))
    cli = subprocess.run([rotordx_bin, "identify", str(tmp_path / "rec.csv"), "--fs", repr(loose["fs_hz"]),
                          "--rpm", "4000", "--probe-angles", "45,-45", "--json"],
                         check=True, capture_output=True, text=True)
    assert est == json.loads(cli.stdout)


def test_a_strided_array_is_read_as_its_copy(loose):
    y = np.repeat(loose["y_m"], 2)  # every sample twice; [::2] is a strided view of y_m
    strided = y[::2]
    assert not strided.flags["C_CONTIGUOUS"]
    a = rotordx.features(strided, fs_hz=loose["fs_hz"], rpm=RPM)
    b = rotordx.features(np.ascontiguousarray(strided), fs_hz=loose["fs_hz"], rpm=RPM)
    assert json.dumps(a) == json.dumps(b)


def test_bad_input_raises_value_error_with_the_library_message(loose):
    y, fs = loose["y_m"], loose["fs_hz"]
    with pytest.raises(ValueError, match="rpm must be in 100–30000 rev/min, got 50"):
        rotordx.diagnose(y, fs_hz=fs, rpm=50.0)
    with pytest.raises(ValueError, match="at least 2 samples"):
        rotordx.diagnose(np.array([], dtype=np.float64), fs_hz=fs)
    with pytest.raises(ValueError, match="float64 array, got a 1-D array of dtype int64"):
        rotordx.features(np.arange(1000), fs_hz=fs)
    with pytest.raises(ValueError, match="float64"):
        rotordx.diagnose(y.astype(np.float32), fs_hz=fs)
    with pytest.raises(ValueError, match="float64"):
        rotordx.diagnose(list(y), fs_hz=fs)
    with pytest.raises(ValueError, match="float64 array, got a 2-D"):
        rotordx.diagnose(np.stack([y, y]), fs_hz=fs)
    with pytest.raises(ValueError, match="not finite"):
        rotordx.diagnose(np.full(4096, np.nan), fs_hz=fs)
    with pytest.raises(ValueError, match="sampling rate"):
        rotordx.features(y, fs_hz=-1.0)
    with pytest.raises(ValueError, match="spin must be one of auto, y-to-z, z-to-y"):
        rotordx.diagnose(y, fs_hz=fs, spin="clockwise")
    with pytest.raises(ValueError, match="kb1-ratio must be in"):
        rotordx.simulate(kb1_ratio=2.0, duration_s=0.1)
    with pytest.raises(ValueError, match="rpm must be in"):
        rotordx.simulate(rpm=-5.0)
    with pytest.raises(ValueError, match="cannot read"):
        rotordx.diagnose(y, fs_hz=fs, model="/nonexistent/model.rdxm")
    with pytest.raises(ValueError, match="cannot read the spec"):
        rotordx.generate("/nonexistent/spec.toml", "/tmp/never")


def test_help_reads_well():
    import inspect

    assert str(inspect.signature(rotordx.diagnose)).startswith("(y, *, fs_hz, z=None, rpm=None")
    assert str(inspect.signature(rotordx.generate)).startswith("(spec, out, threads=None, *")
    doc = rotordx.diagnose.__doc__
    assert "rotordx diagnose --json" in doc and "ValueError" in doc


def test_the_gil_is_released_while_diagnose_computes():
    """A Python thread keeps running while another thread is inside `diagnose`.

    A ticker thread stamps the clock every 0.5 ms while the main thread makes ten calls.
    Were the GIL held through a call, the ticker could run only between calls and its
    median gap would be about one call's duration; with the GIL released it ticks
    throughout. This needs one spare moment of CPU for the ticker, not a free core, so a
    busy CI machine does not fail it; the scaling over two threads is measured in
    python/README.md (examples/python/timing.py)."""
    rng = np.random.default_rng(1)
    fs = 10240.0
    t = np.arange(1 << 17) / fs
    y = 1e-5 * np.sin(2 * np.pi * RPM / 60 * t) + 1e-7 * rng.standard_normal(t.size)
    z = 1e-5 * np.cos(2 * np.pi * RPM / 60 * t) + 1e-7 * rng.standard_normal(t.size)
    rotordx.diagnose(y, z=z, fs_hz=fs, rpm=RPM)  # warm-up (model load)
    calls = []
    for _ in range(3):
        t0 = time.perf_counter()
        rotordx.diagnose(y, z=z, fs_hz=fs, rpm=RPM)
        calls.append(time.perf_counter() - t0)
    call = sorted(calls)[1]
    stamps, running = [], threading.Event()
    running.set()

    def ticker():
        while running.is_set():
            stamps.append(time.perf_counter())
            time.sleep(0.0005)

    th = threading.Thread(target=ticker)
    th.start()
    try:
        time.sleep(0.01)
        start = time.perf_counter()
        for _ in range(10):
            rotordx.diagnose(y, z=z, fs_hz=fs, rpm=RPM)
        end = time.perf_counter()
    finally:
        running.clear()
        th.join()
    during = [s for s in stamps if start <= s <= end]
    gaps = sorted(b - a for a, b in zip(during, during[1:]))
    assert len(gaps) >= 10, f"the ticker ran {len(during)} times during ten {call * 1e3:.1f} ms calls"
    median = gaps[len(gaps) // 2]
    assert median < call / 3, (
        f"the ticker's median gap {median * 1e3:.2f} ms is near one call's {call * 1e3:.1f} ms: "
        "the GIL is held while diagnose computes"
    )
