"""The cluster examples: the Slurm job-array script (its shard arithmetic and merge, run
locally with a fake SLURM_ARRAY_TASK_ID) and the Dask example on a LocalCluster; both must give
the unsharded result bit for bit (a brute-force sweep; see tests/studies_sweep.rs)."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys

import pytest

import gaitlab
from conftest import ROOT, run_cli

SLURM = ROOT / "examples" / "slurm" / "sweep_array.sh"
DASK = ROOT / "examples" / "dask" / "sweep_dask.py"

# Point feet, slopes across the first period doubling (as tests/studies_sweep.rs), kept small.
SWEEP_ARGS = "pw --vary gamma=4deg:5.6deg:11 --method brute --steps 80 --keep 8 --set R=0"


def test_slurm_array_script_merges_to_the_unsharded_run(cli, tmp_path):
    n = 4
    env = {**os.environ, "N": str(n), "OUT": str(tmp_path / "run"), "GAITLAB": str(cli),
           "SWEEP_ARGS": SWEEP_ARGS, "SLURM_CPUS_PER_TASK": "1"}
    for task in range(n):  # what Slurm does for --array=0-(N-1)
        subprocess.run(["bash", str(SLURM), "shard"], env={**env, "SLURM_ARRAY_TASK_ID": str(task)},
                       check=True, capture_output=True, text=True)
        manifest = gaitlab.read_study(tmp_path / "run" / f"shard_{task + 1}").manifest
        assert manifest["shard"] == {"k": task + 1, "n": n}
    covered = [tuple(gaitlab.read_study(tmp_path / "run" / f"shard_{k}").manifest["tasks"])
               for k in range(1, n + 1)]
    assert covered[0][0] == 0 and covered[-1][1] == 11
    assert all(a[1] == b[0] for a, b in zip(covered, covered[1:])), covered
    subprocess.run(["bash", str(SLURM), "merge"], env=env, check=True, capture_output=True)
    run_cli(cli, "sweep", *SWEEP_ARGS.split(), "--no-progress", "--out", str(tmp_path / "whole"))
    merged = tmp_path / "run" / "merged"
    assert (merged / "sweep.csv").read_bytes() == (tmp_path / "whole" / "sweep.csv").read_bytes()
    assert (merged / "sweep.svg").read_bytes() == (tmp_path / "whole" / "sweep.svg").read_bytes()
    # An array index outside 0..N-1 is an error, not a silently empty shard.
    r = subprocess.run(["bash", str(SLURM), "shard"], env={**env, "SLURM_ARRAY_TASK_ID": str(n)},
                       capture_output=True, text=True)
    assert r.returncode != 0 and "outside 0..3" in r.stderr


def _load_dask_example():
    spec = importlib.util.spec_from_file_location("sweep_dask", DASK)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["sweep_dask"] = mod
    spec.loader.exec_module(mod)
    return mod


def test_dask_local_cluster_merges_bit_for_bit(tmp_path):
    distributed = pytest.importorskip("distributed")
    mod = _load_dask_example()
    kw = dict(method="brute", steps=80, keep=8, R=0)
    vary = "gamma=4deg:5.6deg:11"
    whole = gaitlab.sweep("pw", vary, out=tmp_path / "whole", progress=False, **kw)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        # The example is a file, not an installed module: ship it to the workers.
        client.upload_file(str(DASK))
        merged = mod.sharded_sweep(client, "pw", vary, shards=4, out=tmp_path / "dask", **kw)
        pids = {p for p in client.run(os.getpid).values()}
    assert len(pids) == 2 and os.getpid() not in pids, "two worker processes"
    a = (tmp_path / "dask" / "merged" / "sweep.csv").read_bytes()
    assert a == (tmp_path / "whole" / "sweep.csv").read_bytes()
    assert merged.manifest["tasks"] == [0, 11] and merged.manifest["complete"]
    for k in whole.columns:
        assert (whole.columns[k] == merged.columns[k]).all(), k
