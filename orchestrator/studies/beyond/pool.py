"""The beyond study's worker pool: its nominal flights in processes of their own."""

from __future__ import annotations

__all__ = ["run_jobs"]


def run_jobs(jobs, workers: int) -> list:
    """The results of ``jobs``, (function, arguments, keywords), in order: in ``workers``
    processes of their own when > 1 (each loads its FMUs itself), else here.

    Every flight is seeded, so where it runs does not change its result.
    """
    if workers <= 1 or len(jobs) <= 1:
        return [function(*arguments, **keywords) for function, arguments, keywords in jobs]
    from concurrent.futures import ProcessPoolExecutor
    from multiprocessing import get_context
    with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
        futures = [pool.submit(function, *arguments, **keywords)
                   for function, arguments, keywords in jobs]
        return [future.result() for future in futures]
