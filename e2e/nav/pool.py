"""Process pools for rendering (``e2e.render_dataset``, ``e2e.nav.depth render``): spawned
workers that die with their parent, one llvmpipe raster thread each, and a worker that dies is
an error, not a wait for ever."""

from __future__ import annotations

import contextlib
import os

#: ``--workers 0`` renders with one process per core, at most this many (each holds its scene's
#: mesh: about 1 GB for the small house)
AUTO_WORKERS = 4


def auto_workers() -> int:
    """``--workers 0``: one process per core this process may use, at most ``AUTO_WORKERS``."""
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        cores = os.cpu_count() or 1
    return max(1, min(cores, AUTO_WORKERS))


def iter_jobs(fn, jobs: list, workers: int):
    """``fn(j)`` for each job, yielded as each finishes, over ``workers`` spawned processes
    when more than one (each with one llvmpipe raster thread: with a process per core they
    would otherwise compete, as measured in renderers.benchmark); ``fn`` must be importable
    (module level)."""
    if workers > 1 and len(jobs) > 1:
        yield from pool_map(fn, jobs, workers)
    else:
        yield from map(fn, jobs)


def pool_map(fn, jobs: list, workers: int, work: tuple = (), init=None):
    """``fn(j)`` for each job over ``workers`` spawned processes (``render_worker(init,
    *work)`` starts each), yielded as each finishes. A process that dies (killed for memory, a crash
    in GL) is an error that names it, not a wait for ever."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    with one_raster_thread(), ProcessPoolExecutor(
            workers, mp_context=mp.get_context("spawn"), initializer=render_worker,
            initargs=(init, *work)) as pool:
        try:
            for future in as_completed([pool.submit(fn, j) for j in jobs]):
                yield future.result()
        except BaseException as e:
            pool.shutdown(cancel_futures=True)  # nothing more is started
            if isinstance(e, BrokenProcessPool):
                raise RuntimeError("a rendering process died (killed for lack of memory? "
                                   "fewer --workers need less); a rerun renders what is not "
                                   "finished") from e
            raise


@contextlib.contextmanager
def one_raster_thread():
    """Processes started meanwhile get one llvmpipe raster thread (``LP_NUM_THREADS=1``)
    unless it is set: with a process per core they would otherwise compete, as measured in
    renderers.benchmark; this process keeps its own setting."""
    before = os.environ.get("LP_NUM_THREADS")
    os.environ.setdefault("LP_NUM_THREADS", "1")
    try:
        yield
    finally:
        if before is None:
            os.environ.pop("LP_NUM_THREADS", None)


def render_worker(init=None, *work) -> None:
    """The start of a process of these pools: it dies with its parent, renders only
    (``renderers.offscreen.renders_only``) and, given ``init``, runs ``init(*work)`` (a
    scene's views files: ``e2e.render_dataset._chunk_worker``)."""
    import faulthandler

    from renderers.offscreen import renders_only

    faulthandler.enable()  # a crash in GL says where
    die_with_parent()
    renders_only()
    if init is not None:
        init(*work)


def die_with_parent() -> None:
    """In a worker process: be killed when the process that started it dies (Linux), so a
    killed run leaves no worker finishing a scene with the settings of the run before."""
    import ctypes
    import multiprocessing as mp
    import signal

    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        return  # not Linux: a killed run's workers finish their scene
    parent = mp.parent_process()
    if parent is not None and os.getppid() != parent.pid:  # it died while this one started
        os._exit(1)


def map_jobs(fn, jobs: list, workers: int) -> list:
    """``list(iter_jobs(fn, jobs, workers))``."""
    return list(iter_jobs(fn, jobs, workers))
