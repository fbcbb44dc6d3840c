"""Benchmark of LinuxCNC in the loop: wall seconds per program against its machine time.

LinuxCNC's servo thread runs in real time (1 ms periods of the wall clock), so
a program takes at least its machine time; the rest is start-up, homing and
shut-down.  Prints, for the short lathe and hobbing jobs of the tests, the
machine time (servo periods recorded x period), the wall time of the run and
their ratio (> 1: slower than real time), and the seconds the cut from the
trajectory takes.

Run (as root, with linuxcnc-uspace): ``.venv/bin/python benchmarks/bench_linuxcnc.py``.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))


def main() -> int:
    from conftest import design_from
    from sim.linuxcnc.runner import available
    from test_linuxcnc_loop import HOB_JOB, LATHE_JOB
    from wormcam.linuxcnc_run import linuxcnc_run

    why = available()
    if why:
        print(f"LinuxCNC cannot run here: {why}")
        return 0
    for name, job, machine in (("lathe (6 passes)", LATHE_JOB, "lathe"), ("hobber (4.5 table revs)", HOB_JOB, "hobber")):
        report, _ = linuxcnc_run(design_from(job), machine, timeout_s=300)
        print(f"{name:24s} machine {report['machine_time_s']:6.1f} s  wall {report['wall_s']:6.1f} s  "
              f"wall/machine {report['wall_s'] / report['machine_time_s']:5.2f} (slower than real time by the "
              f"start-up and shut-down)  cut {report['cut_s']:5.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
