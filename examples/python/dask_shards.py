"""Generate one dataset spec as shards on a Dask cluster, then merge them.

The pattern for a Dask (or Ray) cluster: shard i of n holds the signals whose index is
i mod n, each shard is one task (``rotordx.generate(..., shard=(i, n))``), and
``rotordx dataset merge`` combines the shard directories into the dataset a single run
writes, byte for byte. Here the cluster is a ``LocalCluster`` with 2 workers; on a real
cluster pass its scheduler address instead.

    python examples/python/dask_shards.py datasets/specs/tiny.toml --out ds --shards 2
"""

import argparse
import os
import pathlib
import shutil
import subprocess

import rotordx


def generate_shard(spec: str, out: str, shard: int, shards: int, count: int | None) -> str:
    """One task: shard ``shard`` of ``shards`` into ``out`` (one thread: the workers are
    the parallelism)."""
    return rotordx.generate(spec, out, threads=1, shard=(shard, shards), count=count)


def run(spec: str, out: str, shards: int = 2, count: int | None = None,
        rotordx_bin: str = "rotordx", address: str | None = None) -> pathlib.Path:
    """Generate ``spec`` as ``shards`` tasks on a Dask cluster (a 2-worker LocalCluster
    unless ``address`` is given) into ``out/shard-i``, merge them into ``out/merged`` with
    ``rotordx dataset merge``, and return the merged directory."""
    from dask.distributed import Client, LocalCluster

    root = pathlib.Path(out)
    root.mkdir(parents=True, exist_ok=True)
    dirs = [str(root / f"shard-{i}") for i in range(shards)]
    cluster = None if address else LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                                dashboard_address=None)
    try:
        with Client(address or cluster) as client:
            futures = [client.submit(generate_shard, spec, d, i, shards, count, pure=False)
                       for i, d in enumerate(dirs)]
            client.gather(futures)
    finally:
        if cluster is not None:
            cluster.close()
    merged = root / "merged"
    subprocess.run([rotordx_bin, "dataset", "merge", "--out", str(merged), *dirs], check=True)
    return merged


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("spec")
    ap.add_argument("--out", required=True)
    ap.add_argument("--shards", type=int, default=2)
    ap.add_argument("--count", type=int)
    ap.add_argument("--scheduler", help="address of a running Dask scheduler")
    ap.add_argument("--rotordx", default=os.environ.get("ROTORDX_BIN") or shutil.which("rotordx") or "rotordx")
    a = ap.parse_args()
    merged = run(a.spec, a.out, a.shards, a.count, a.rotordx, a.scheduler)
    print(f"{merged}: merged {a.shards} shards")


if __name__ == "__main__":
    main()
