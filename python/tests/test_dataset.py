"""generate -> dataset.parquet / signals.arrow read by pandas and pyarrow, and the Dask
shard example (reference: the CSV/NPY layout of the same dataset; a single run's bytes)."""

import importlib.util
import math

import numpy as np
import pandas as pd
import pyarrow as pa
import pytest

import rotordx

COUNT = 8


@pytest.fixture(scope="module")
def tiny(repo, tmp_path_factory):
    out = tmp_path_factory.mktemp("tiny") / "ds"
    path = rotordx.generate(str(repo / "datasets/specs/tiny.toml"), str(out), threads=2, count=COUNT)
    assert path == str(out)
    return out


def test_parquet_has_a_row_per_signal_and_the_csv_values(tiny):
    df = pd.read_parquet(tiny / "dataset.parquet")
    assert len(df) == COUNT and df["id"].tolist() == list(range(COUNT))
    feats = pd.read_csv(tiny / "features.csv")
    labels = pd.read_csv(tiny / "labels.csv")
    assert list(feats.columns[1:]) == rotordx.FEATURE_NAMES
    for col in rotordx.FEATURE_NAMES + ["severity", "kb1_ratio", "rpm", "family"]:
        assert col in df.columns, col
    # joined by id, in shuffled order: the same values (NaN = absent both ways)
    shuffled = feats.sample(frac=1.0, random_state=3)
    m = shuffled.merge(df, on="id", suffixes=("_csv", ""))
    assert len(m) == COUNT
    for name in rotordx.FEATURE_NAMES:
        a, b = m[f"{name}_csv"].to_numpy(), m[name].to_numpy(dtype=float)
        assert np.array_equal(a, b, equal_nan=True), name
    lm = labels.merge(df, on="id", suffixes=("_csv", ""))
    assert (lm["severity_csv"] == lm["severity"]).all()
    assert np.array_equal(lm["kb1_ratio_csv"], lm["kb1_ratio"])
    assert lm["y_only"].dtype == bool and (lm["y_only_csv"] == lm["y_only"]).all()
    meta = pa.parquet.read_schema(tiny / "dataset.parquet").metadata
    assert b"rotordx.features" in meta


def test_signals_file_holds_the_npy_signals(tiny):
    with pa.memory_map(str(tiny / "signals.arrow")) as src:
        table = pa.ipc.open_file(src).read_all()
    assert table.num_rows == COUNT
    assert table.column_names == ["id", "fs_hz", "y_m", "z_m", "keyphasor_v"]
    labels = pd.read_csv(tiny / "labels.csv").set_index("id")
    for row in table.to_pylist():
        npy = np.load(tiny / f"signals/{row['id']:06d}.npy")
        assert np.array_equal(np.asarray(row["y_m"]), npy[:, 0])
        if labels.loc[row["id"], "y_only"]:
            assert row["z_m"] is None
        else:
            assert np.array_equal(np.asarray(row["z_m"]), npy[:, 1])
    df = pd.read_feather(tiny / "signals.arrow")
    assert len(df) == COUNT


def test_polars_reads_both_files_as_pandas_does(tiny):
    pl = pytest.importorskip("polars")  # installed by .ci/run
    df = pl.read_parquet(tiny / "dataset.parquet")
    ref = pd.read_parquet(tiny / "dataset.parquet")
    assert df.height == COUNT and df.columns == list(ref.columns)
    for name in rotordx.FEATURE_NAMES + ["kb1_ratio", "rpm"]:
        a = df[name].cast(pl.Float64).to_numpy()
        assert np.array_equal(a, ref[name].to_numpy(dtype=float), equal_nan=True), name
    assert df["severity"].to_list() == ref["severity"].tolist()
    sig = pl.read_ipc(tiny / "signals.arrow")
    assert sig.columns == ["id", "fs_hz", "y_m", "z_m", "keyphasor_v"]
    first = sig.filter(pl.col("id") == 0)
    npy = np.load(tiny / "signals/000000.npy")
    assert np.array_equal(np.asarray(first["y_m"][0].to_list()), npy[:, 0])


def test_hugging_face_datasets_loads_the_parquet(tiny, tmp_path):
    hf = pytest.importorskip("datasets")  # installed by .ci/run
    ds = hf.load_dataset(
        "parquet",
        data_files=str(tiny / "dataset.parquet"),
        split="train",
        cache_dir=str(tmp_path / "hf"),
    )
    ref = pd.read_parquet(tiny / "dataset.parquet")
    assert ds.num_rows == COUNT and ds.column_names == list(ref.columns)
    assert ds["severity"] == ref["severity"].tolist()
    for name in rotordx.FEATURE_NAMES[:5] + ["kb1_ratio"]:
        got = np.array([np.nan if v is None else v for v in ds[name]], dtype=float)
        assert np.array_equal(got, ref[name].to_numpy(dtype=float), equal_nan=True), name


def test_dask_shards_merge_into_the_single_run(repo, tiny, tmp_path, rotordx_bin):
    spec = importlib.util.spec_from_file_location("dask_shards", repo / "examples/python/dask_shards.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    merged = mod.run(str(repo / "datasets/specs/tiny.toml"), str(tmp_path), shards=2, count=COUNT,
                     rotordx_bin=rotordx_bin)
    for name in ("features.csv", "labels.csv", "params.csv", "dataset.parquet", "signals.arrow", "manifest.json"):
        assert (merged / name).read_bytes() == (tiny / name).read_bytes(), name
    assert len(list((tmp_path / "shard-0" / "records").iterdir())) == COUNT // 2
