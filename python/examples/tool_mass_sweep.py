"""Monte Carlo over the tool mass on a Dask cluster: the paper robot's
feedforward, computed once with the nominal model, drives plants whose tool
is off by each of a list of masses; every plant's run is a task, and the
path errors come back as a table: each run's largest path error, and the
part of it the tool mass makes (its largest distance from the nominal
plant's run, which carries the sample hold's own error).

    python python/examples/tool_mass_sweep.py [--workers 2] [--masses 64]

`sweep(client, ...)` is what the test calls on a local cluster.
"""

import argparse
import sys
from pathlib import Path

import numpy as np

import flexdae

SPEC = str(Path(__file__).resolve().parents[2] / "robot-specs" / "planar5dof.yaml")
GUESS = [0.0, 0.3, 0.0]


def reference(robot, h, distance=0.01, seconds=0.2, rest=0.05):
    """A 10 mm move of the tool in x (a C2 smoothstep), then rest: z of each sample."""
    s = np.clip(np.arange(0.0, seconds + rest, h) / seconds, 0.0, 1.0)
    z0 = robot.eval(np.array(GUESS), np.zeros(2), np.zeros(3), np.zeros(2), np.zeros(3))["z"]
    return z0 + np.outer(distance * s**3 * (10 - 15 * s + 6 * s**2), [1.0, 0.0])


def run_of(delta_kg, torques, z, h):
    """The outputs of the plant whose tool is `delta_kg` off, driven by `torques` from rest."""
    nominal = flexdae.Robot(SPEC)
    plant = flexdae.Robot(SPEC, parameters={"rb3.mass": nominal.parameters["rb3.mass"] + delta_kg})
    return plant.simulate(torques, h, z[0], guess=GUESS)["z"]


def path_error(delta_kg, torques, z, nominal_run, h):
    """`(delta_kg, largest path error, largest distance from the nominal run)`, mm.

    Runs on a worker: it builds its own models from the spec."""
    outputs = run_of(delta_kg, torques, z, h)
    return delta_kg, float(np.abs(outputs - z).max() * 1e3), float(np.abs(outputs - nominal_run).max() * 1e3)


def sweep(client, deltas_kg, h=0.001, show_progress=False):
    """The path error of every tool-mass error, computed on the cluster behind
    `client`; `show_progress` draws Dask's progress bar of the runs."""
    robot = flexdae.Robot(SPEC)
    z = reference(robot, h)
    torques = robot.ffw(z, h, order=1, guess=GUESS)["u"][:-1]
    nominal_run = run_of(0.0, torques, z, h)
    # the shared inputs go to the workers once
    shared = [client.scatter(a, broadcast=True) for a in (torques, z, nominal_run)]
    futures = [client.submit(path_error, float(d), *shared, h, pure=False) for d in deltas_kg]
    if show_progress:
        from dask.distributed import progress

        progress(futures)
    return sorted(client.gather(futures))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--masses", type=int, default=64)
    args = parser.parse_args()
    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True) as cluster, Client(cluster) as client:
        table = sweep(client, np.linspace(-10.0, 10.0, args.masses), show_progress=sys.stderr.isatty())
    print("tool mass error [kg]  max path error [mm]  of it the tool mass [mm]")
    for delta, error, share in table:
        print(f"{delta:+20.3f}  {error:19.6f}  {share:24.6f}")


if __name__ == "__main__":
    main()
