"""The tool-mass sweep of python/examples/tool_mass_sweep.py on a local Dask
cluster of two worker processes: 64 tool masses, every task run on the
cluster, the table equal to the same runs made here."""

import importlib.util
from pathlib import Path

import numpy as np
from dask.distributed import Client, LocalCluster, get_task_stream

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "tool_mass_sweep.py"


def load_example():
    spec = importlib.util.spec_from_file_location("tool_mass_sweep", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_two_workers_sweep_64_tool_masses_and_gather_the_error_table():
    sweep = load_example()
    deltas = np.linspace(-10.0, 10.0, 64)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster, Client(cluster) as client:
        with get_task_stream(client) as stream:
            table = sweep.sweep(client, deltas)
    workers = {task["worker"] for task in stream.data}
    assert len(workers) == 2, f"the tasks ran on {workers}"
    assert [row[0] for row in table] == sorted(float(d) for d in deltas)
    rows = {row[0]: row[1:] for row in table}
    # the same runs here, bit for bit
    robot = sweep.flexdae.Robot(sweep.SPEC)
    z = sweep.reference(robot, 0.001)
    torques = robot.ffw(z, 0.001, order=1, guess=sweep.GUESS)["u"][:-1]
    nominal_run = sweep.run_of(0.0, torques, z, 0.001)
    for delta in (deltas[0], deltas[31], deltas[-1]):
        assert sweep.path_error(float(delta), torques, z, nominal_run, 0.001)[1:] == rows[float(delta)]
    # the tool mass's share grows with the tool-mass error, about linearly
    share = np.array([rows[float(d)][1] for d in deltas])
    np.testing.assert_allclose(share, share[-1] * np.abs(deltas) / 10.0, rtol=0.1)
