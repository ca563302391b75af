"""Runs a list of scenarios in parallel worker processes, with a progress bar."""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Callable, List, Sequence

from tqdm import tqdm

from rmfc.scenario import Scenario
from rmfc.simulate import RunResult, simulate


def paper_grid(base: Scenario) -> List[Scenario]:
    """The paper's grid: loads {none, 1, 3, 8 kg} x N {1, 2} on ``base``."""
    return [
        base.with_(**{"payload.mass": load, "controller.N": N, "name": f"{base.name}_{load:g}kg_N{N}"})
        for load in (0.0, 1.0, 3.0, 8.0)
        for N in (1, 2)
    ]


def run_all(
    scenarios: Sequence[Scenario], workers: int = 0,
    fn: Callable[[Scenario], RunResult] = simulate,
) -> List[RunResult]:
    """Simulates every scenario; ``workers`` processes (0: one per core, at most 8).

    ``fn`` runs one scenario (default ``simulate``; a picklable callable for workers).
    Each worker builds its own diagram (spawned processes share nothing). Results come
    back in the order of ``scenarios``.
    """
    workers = workers or min(len(scenarios), os.cpu_count() or 1, 8)
    bar = tqdm(total=len(scenarios), unit="run", desc="rmfc", dynamic_ncols=True, disable=None)
    results: List[RunResult] = [None] * len(scenarios)
    if workers == 1:
        for i, s in enumerate(scenarios):
            results[i] = fn(s)
            bar.update()
    else:
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(workers, mp_context=context) as pool:
            futures = {pool.submit(fn, s): i for i, s in enumerate(scenarios)}
            for future in as_completed(futures):
                results[futures[future]] = future.result()
                bar.set_postfix_str(scenarios[futures[future]].name)
                bar.update()
    bar.close()
    return results
