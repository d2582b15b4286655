"""A sharded gaitlab sweep on a Dask ``distributed`` cluster.

Each Dask task runs one shard, ``gaitlab.sweep(..., shard=(k, n))``, in a temporary directory
on its worker and sends the shard's files (sweep.csv, manifest.json) back; the client writes
them under ``OUT/shard_k`` and merges them with ``gaitlab.merge`` into ``OUT/merged``: the
outputs of a single run (a brute-force sweep merges bit for bit). No shared file system is
needed; the workers need the ``gaitlab`` package installed.

    python examples/dask/sweep_dask.py --shards 8 --out out/gamma             # a LocalCluster
    python examples/dask/sweep_dask.py --scheduler tcp://head:8786 --shards 64 --out out/gamma
    python examples/dask/sweep_dask.py --vary mu_B=2.5:5:400 --method continuation ...

From Python (a notebook): ``sharded_sweep(client, "pw", "gamma=1deg:8deg:2000", shards=8,
out="out/gamma", method="brute", R=0)`` returns the merged :class:`gaitlab.StudyResult`.
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path
from typing import Any


def run_shard(
    k: int, n: int, spec: str, vary: Any, threads: int | None, kwargs: dict[str, Any]
) -> dict[str, bytes]:
    """Runs shard ``k`` of ``n`` on a worker; returns its output files by name."""
    import gaitlab

    with tempfile.TemporaryDirectory(prefix=f"gaitlab-shard{k}-") as d:
        gaitlab.sweep(
            spec, vary, shard=(k, n), out=d, threads=threads, progress=False, **kwargs
        )
        return {p.name: p.read_bytes() for p in Path(d).iterdir() if p.is_file()}


def sharded_sweep(
    client: Any,
    spec: str,
    vary: Any,
    *,
    shards: int,
    out: str | os.PathLike,
    threads_per_shard: int | None = 1,
    **kwargs: Any,
):
    """Maps the ``shards`` shards of a sweep over the cluster of ``client`` and merges them
    into ``out/merged``. ``kwargs`` are those of :func:`gaitlab.sweep` (method, steps, seed,
    parameters, ...). Returns the merged :class:`gaitlab.StudyResult`."""
    import gaitlab

    out = Path(out)
    futures = client.map(
        run_shard,
        range(1, shards + 1),
        n=shards,
        spec=spec,
        vary=vary,
        threads=threads_per_shard,
        kwargs=kwargs,
        pure=False,
    )
    dirs = []
    for k, files in zip(range(1, shards + 1), client.gather(futures)):
        d = out / f"shard_{k}"
        d.mkdir(parents=True, exist_ok=True)
        for name, data in files.items():
            (d / name).write_bytes(data)
        dirs.append(d)
    return gaitlab.merge(dirs, out / "merged")


def _value(text: str) -> Any:
    try:
        return float(text)
    except ValueError:
        return text


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scheduler", help="address of a running Dask scheduler (default: a LocalCluster)")
    ap.add_argument("--workers", type=int, default=2, help="LocalCluster workers (default 2)")
    ap.add_argument("--spec", default="pw")
    ap.add_argument("--vary", default="gamma=1deg:8deg:200")
    ap.add_argument("--method", default="brute", choices=["brute", "continuation"])
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--keep", type=int, default=32)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--set", action="append", default=["R=0"], metavar="NAME=VALUE")
    ap.add_argument("--shards", type=int, default=8)
    ap.add_argument("--out", default="out/sweep-dask")
    a = ap.parse_args(argv)

    from dask.distributed import Client, LocalCluster

    params = dict(s.split("=", 1) for s in a.set)
    params = {k: _value(v) for k, v in params.items()}
    if a.scheduler:
        client, cluster = Client(a.scheduler), None
    else:
        cluster = LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True)
        client = Client(cluster)
    try:
        r = sharded_sweep(
            client,
            a.spec,
            a.vary,
            shards=a.shards,
            out=a.out,
            method=a.method,
            steps=a.steps,
            keep=a.keep,
            seed=a.seed,
            params=params,
        )
        print(r.summary.strip())
        print(f"{len(r)} rows in {Path(a.out) / 'merged' / 'sweep.csv'}")
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


if __name__ == "__main__":
    main()
