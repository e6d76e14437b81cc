"""The benchmarks' ``--clock`` option: the wall clock, or this thread's CPU time."""

from __future__ import annotations

import argparse
import time

CLOCKS = {"wall": time.perf_counter, "cpu": time.thread_time}


def add_clock_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--clock",
        choices=tuple(CLOCKS),
        default="wall",
        help="wall: perf_counter; cpu: this thread's CPU time (thread_time), steadier on a "
        "loaded machine since time spent descheduled is not counted",
    )
