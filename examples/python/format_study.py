"""Bytes on disk and pandas read time of a dataset's columnar files against its CSV/NPY
layout, and of the signals as Arrow IPC (what `generate` writes) against a Parquet list
column (written here by pyarrow from the same table, Snappy, as the alternative).

    python examples/python/format_study.py DATASET_DIR
"""

import glob
import os
import sys
import time

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq


def size(paths) -> int:
    return sum(os.path.getsize(p) for p in paths)


def best(f, n=3) -> float:
    ts = []
    for _ in range(n):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return min(ts)


def main() -> None:
    d = sys.argv[1]
    csvs = [f"{d}/{n}.csv" for n in ("labels", "params", "features")]
    npys = sorted(glob.glob(f"{d}/signals/*.npy"))
    table_pq = f"{d}/dataset.parquet"
    arrow = f"{d}/signals.arrow"
    alt = f"{d}/signals.parquet.study"
    with pa.memory_map(arrow) as src:
        pq.write_table(pa.ipc.open_file(src).read_all(), alt, compression="snappy", use_dictionary=False)

    def read_csvs():
        lab, par, fea = (pd.read_csv(p) for p in csvs)
        return lab.merge(par, on="id").merge(fea, on="id")

    def read_npys():
        return [np.load(p) for p in npys]

    def read_arrow():
        with pa.memory_map(arrow) as src:
            return pa.ipc.open_file(src).read_all()

    rows = [
        ("table: 3 CSVs (read_csv + merge on id)", size(csvs), best(read_csvs)),
        ("table: dataset.parquet (read_parquet)", size([table_pq]), best(lambda: pd.read_parquet(table_pq))),
        (f"signals: {len(npys)} .npy files (np.load each)", size(npys), best(read_npys)),
        ("signals: signals.arrow (pyarrow, memory-mapped)", size([arrow]), best(read_arrow)),
        ("signals: signals.arrow (pd.read_feather)", size([arrow]), best(lambda: pd.read_feather(arrow))),
        ("signals: Parquet list column (pyarrow)", size([alt]), best(lambda: pq.read_table(alt))),
        ("signals: Parquet list column (pd.read_parquet)", size([alt]), best(lambda: pd.read_parquet(alt))),
    ]
    os.remove(alt)
    print(f"{'what':<50} {'MB':>9} {'read s':>8}")
    for what, b, t in rows:
        print(f"{what:<50} {b / 1e6:>9.2f} {t:>8.3f}")


if __name__ == "__main__":
    main()
