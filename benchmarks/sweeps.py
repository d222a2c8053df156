"""The sweep engine's throughput (episodes per second, 2 local workers vs 1) and its per-task overhead
against a bare `concurrent.futures.ProcessPoolExecutor` running the same tasks, side by side in one process.

Throughput: the same hybrid episodes (one cell, `--episodes` evaluation seeds, `--per-task` per task)
through `rivernav.sweeps.engine.run_cells` on a fresh `LocalCluster` of 1 and of 2 workers, in alternating
order over `--rounds` rounds (the machine is shared: the load drifts, so the speed-up is taken per
round, 1 and 2 workers side by side). Every worker is warmed first (imports, compiled loops, the agent,
one episode on another seed), so the figure is the sweep's steady state; the warm-up is printed apart.
Each figure comes with the machine's load average and the cores the workers obtained (their CPU
seconds over the wall seconds): the speed-up cannot exceed the ratio of cores obtained.

Overhead: `--tiny` empty tasks (each returns one row) through run_cells (cache writes included), through
bare `client.submit`, and through a 2-process `ProcessPoolExecutor`, each warmed; then the episode tasks
on the pool and on Dask, to see what the engine adds to real work.

    .venv/bin/python benchmarks/sweeps.py [--episodes 12] [--per-task 2] [--rounds 2] [--tiny 200]
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import statistics
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from functools import partial

from rivernav.study import episode_sweeps
from rivernav.study.episode_sweeps import agent_identity, episode_task
from rivernav.sweeps.engine import Cell, RunOptions, connect, run_cells, run_task

CONDITION = {"navigator": "hybrid", "n_obstacles": 10}
WARM_SEED = 1_999_999_999  # not an evaluation seed: the warm-up never pre-plans a measured episode


def empty_task(condition: dict, seeds: tuple[int, ...]) -> list[dict]:
    return [{"seed": s} for s in seeds]


def fresh_episode_task(condition: dict, seeds: tuple[int, ...], agent: str) -> list[dict]:
    """`episode_task` with this process's plan cache emptied first (every run plans its episodes afresh),
    each row carrying the task's CPU seconds: how much of a core the worker got."""
    episode_sweeps._PLANS.clear()
    t0 = time.process_time()
    rows = episode_task(condition, seeds, agent)
    cpu = (time.process_time() - t0) / len(rows)
    return [{**row, "cpu_s": cpu} for row in rows]


def warm_up() -> float:
    """Imports, compiled loops, the agent and one episode in this process; returns its seconds."""
    t0 = time.perf_counter()
    episode_task(CONDITION, (WARM_SEED,), agent_identity(None)["path"])
    return time.perf_counter() - t0


def episode_cells(episodes: int) -> list[Cell]:
    from rivernav.dqn.evaluation import evaluation_seeds

    return [Cell(CONDITION, tuple(evaluation_seeds(episodes)))]


def time_sweep(client, task, task_id, cells, per_task) -> tuple[float, float]:
    """(wall seconds, worker CPU seconds) of run_cells on `client`, into a fresh folder (nothing cached)."""
    with tempfile.TemporaryDirectory(prefix="rivernav-bench-") as folder:
        t0 = time.perf_counter()
        how = RunOptions(client=client, progress=False)
        results = run_cells(task, task_id, cells, folder, per_task=per_task, how=how)
        wall = time.perf_counter() - t0
    return wall, sum(row.get("cpu_s", 0.0) for rows in results for row in rows)


def throughput(args, task, task_id) -> None:
    cells = episode_cells(args.episodes)
    rate = {1: [], 2: []}
    for round_ in range(args.rounds):
        for n in ((1, 2) if round_ % 2 == 0 else (2, 1)):
            with connect(n_workers=n) as client:
                warm = client.run(warm_up)
                seconds, cpu = time_sweep(client, task, task_id, cells, args.per_task)
            rate[n].append(args.episodes / seconds)
            print(f"round {round_} workers {n}: {args.episodes} episodes in {seconds:.1f} s = "
                  f"{rate[n][-1]:.3f} episodes/s; workers' CPU {cpu:.1f} s = {cpu / seconds:.2f} cores obtained "
                  f"(warm-up {max(warm.values()):.1f} s; load {_load()})", flush=True)
    one, two = statistics.median(rate[1]), statistics.median(rate[2])
    paired = [b / a for a, b in zip(rate[1], rate[2])]  # the two runs of a round are minutes apart: similar load
    print(f"episodes/s, median of {args.rounds}: 1 worker {one:.3f}, 2 workers {two:.3f} ({two / one:.2f}x); "
          f"speed-up per round {', '.join(f'{r:.2f}x' for r in paired)}, median {statistics.median(paired):.2f}x")


def overhead(args, task, task_id) -> None:
    cells = [Cell({"i": i}, (i,)) for i in range(args.tiny)]
    context = multiprocessing.get_context("spawn")  # as the Dask nanny starts its workers
    with connect(n_workers=2) as client, ProcessPoolExecutor(2, mp_context=context, initializer=warm_up) as pool:
        client.run(warm_up)
        list(pool.map(run_task, [empty_task] * 4, [{}] * 4, [(0,)] * 4))  # both pool workers started and warm
        for rep in range(2):
            engine, _ = time_sweep(client, empty_task, {"kind": "empty"}, cells, 1)
            t0 = time.perf_counter()
            client.gather([client.submit(run_task, empty_task, c.condition, c.seeds, pure=False) for c in cells])
            bare = time.perf_counter() - t0
            t0 = time.perf_counter()
            list(pool.map(run_task, [empty_task] * len(cells), [c.condition for c in cells], [c.seeds for c in cells]))
            plain = time.perf_counter() - t0
            n = len(cells)
            print(f"empty tasks x{n} (rep {rep}): run_cells {1e3 * engine / n:.2f} ms/task, client.submit "
                  f"{1e3 * bare / n:.2f} ms/task, ProcessPoolExecutor {1e3 * plain / n:.2f} ms/task (load {_load()})")
        (cell,) = episode_cells(args.episodes)
        chunks = cell.chunks(args.per_task)
        for order in (("pool", "dask"), ("dask", "pool")):
            for which in order:
                t0 = time.perf_counter()
                if which == "pool":
                    list(pool.map(run_task, [task] * len(chunks), [cell.condition] * len(chunks), chunks))
                else:
                    time_sweep(client, task, task_id, [cell], args.per_task)
                print(f"{len(chunks)} episode tasks ({args.episodes} episodes) on {which}: "
                      f"{time.perf_counter() - t0:.1f} s (load {_load()})", flush=True)


def _load() -> str:
    return " ".join(f"{x:.1f}" for x in os.getloadavg())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=12)
    parser.add_argument("--per-task", type=int, default=2)
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--tiny", type=int, default=200, help="empty tasks for the overhead")
    parser.add_argument("--skip-throughput", action="store_true")
    args = parser.parse_args()
    agent = agent_identity(None)
    task, task_id = partial(fresh_episode_task, agent=agent["path"]), {"kind": "navigation", "agent": agent}
    print(f"{os.cpu_count()} cores, load {_load()}", flush=True)
    if not args.skip_throughput:
        throughput(args, task, task_id)
    overhead(args, task, task_id)


if __name__ == "__main__":
    main()
