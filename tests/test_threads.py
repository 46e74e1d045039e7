"""A World belongs to no thread: a program that steps it from a worker thread, or whose last
reference goes away on another thread than the one that made it (a garbage collection run
from a progress bar's monitor thread, say), works and loses nothing.

Regression: the World was declared thread-bound, so stepping it from another thread panicked
(a PanicException: "_froth::World is unsendable, but sent to another thread"), and a World
collected on another thread was reported as an unraisable error and leaked (seen once in
tests/test_fuzz_api.py, dropped from tqdm's monitor thread).
"""
import gc
import sys
import threading

from conftest import TINY_RUN
from froth import _froth


def _in_thread(f):
    out, err = [], []

    def run():
        try:
            out.append(f())
        except BaseException as e:  # noqa: BLE001 - reported to the test below
            err.append(e)

    t = threading.Thread(target=run)
    t.start()
    t.join()
    assert not err, err
    return out[0]


def test_a_world_steps_and_is_dropped_on_another_thread(write_scene):
    w = _froth.World(_froth.load_scene(str(write_scene(TINY_RUN))), 1)
    dt = _in_thread(lambda: w.step(1.0))
    assert dt > 0.0 and w.steps == 1
    w.step(1.0)
    assert w.steps == 2
    caught = []
    old = sys.unraisablehook
    sys.unraisablehook = caught.append
    try:
        holder = [w]
        del w
        _in_thread(lambda: holder.pop() and None)
        gc.collect()
    finally:
        sys.unraisablehook = old
    assert not caught, [str(u.exc_value) for u in caught]
