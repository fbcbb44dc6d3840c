"""LinuxCNC in the loop: the programs run on LinuxCNC's own motion controller, and the part is cut from what it did.

The expectations come from the program's words and the geometry (the lead is
the K word, C/B = -hand z1/z2 by ISO 841 fact 5), never from the cutting code
under test; the trajectory is read here with plain fits.  Short jobs keep the
runs short (LinuxCNC runs in real time): the paper worm with deep passes and a
60 mm thread, and the paper wheel with a fast hob, a coarse infeed and 1.5
table revolutions at full depth.
"""

from __future__ import annotations

import dataclasses
import math
import re
import subprocess
import sys

import numpy as np
import pytest

from conftest import REQUIRE_CHECKERS, design_from

LATHE_JOB = {"lathe.first_depth_mm": 6.0, "lathe.max_depth_mm": 9.0, "lathe.min_depth_mm": 6.0,
             "lathe.spring_passes": 1, "worm.thread_length_mm": 60.0}
HOB_JOB = {"hobbing.cutting_speed_m_per_min": 1000.0, "hobbing.radial_feed_mm_per_table_rev": 8.0,
           "hobbing.generation_table_revs": 1.5}
TOL_UM = 1.0


def require_linuxcnc():
    from sim.linuxcnc.runner import available

    why = available()
    if why:
        if REQUIRE_CHECKERS:
            pytest.fail(f"LinuxCNC is required (WORMCAM_REQUIRE_CHECKERS=1) but cannot run: {why}")
        pytest.skip(f"LinuxCNC cannot run here: {why}")


def _run(design, machine, text=None, **kw):
    from wormcam.linuxcnc_run import linuxcnc_run

    require_linuxcnc()
    return linuxcnc_run(design, machine, text, timeout_s=150, **kw)


@pytest.fixture(scope="module")
def lathe():
    from wormcam.linuxcnc_run import default_program

    d = design_from(LATHE_JOB)
    text = default_program(d, "lathe")
    report, traj = _run(d, "lathe", text)
    return d, text, report, traj


@pytest.fixture(scope="module")
def hobber():
    d = design_from(HOB_JOB)
    report, traj = _run(d, "hobber")
    return d, report, traj


def _g33_lines(text):
    """(line number, K) of every G33 block, read from the text."""
    return [(n, float(re.search(r"K([-\d.]+)", ln).group(1))) for n, ln in enumerate(text.splitlines(), 1)
            if ln.startswith("G33")]


# ---------------------------------------------------------------- the lathe

def test_g33_locks_to_the_lead_and_starts_on_the_index(lathe):
    d, text, report, traj = lathe
    revs, z, line, ie = traj["spindle_revs"], traj["z"], traj["line"], traj["index_enable"]
    lo, hi = -d.thread_length / 2, d.thread_length / 2
    passes = _g33_lines(text)
    assert len(passes) == 6
    for n, k in passes:
        rows = np.nonzero(line == n)[0]
        inside = rows[(z[rows] > lo) & (z[rows] < hi)]
        slope, icpt = np.polyfit(revs[inside], z[inside], 1)
        # Z per spindle revolution over the threaded length = the K word (fed towards -Z)
        assert slope == pytest.approx(-k, abs=1e-5)
        resid = z[inside] - (icpt + slope * revs[inside])
        # LinuxCNC's position lock dithers by less than a quarter micrometre about the screw
        assert np.max(np.abs(resid)) < 2.5e-4
        # the spindle turns less than one revolution during the pass's index wait... and none after it
        assert np.all(np.diff(revs[rows]) > 0)
    # the first pass: index-enable set during the wait, dropped with the reset of the spindle position, and Z
    # starts within two servo periods of it
    n0 = passes[0][0]
    first = np.nonzero(line == n0)[0][0]
    wrap = np.nonzero(np.diff(revs[:first + 1]) < 0)[0][-1] + 1
    assert ie[wrap - 1] == 1 and ie[wrap] == 0
    z_move = np.nonzero(np.abs(np.diff(z[wrap:])) > 0)[0][0]
    assert z_move <= 2
    assert revs[wrap] < traj.period_s * 99.0 / 60.0 + 1e-9          # 99 rpm: the reset lands within a period


def test_each_pass_lands_where_the_servo_period_that_saw_the_index_was(lathe):
    """The phase model: the locked screw's Z at the index = start Z + (a constant lag) + lead x f,
    f = the spindle's turn past the index in the period that saw it.  The lag is the acceleration's."""
    d, text, report, traj = lathe
    revs, z, line = traj["spindle_revs"], traj["z"], traj["line"]
    residual = []
    for n, k in _g33_lines(text):
        rows = np.nonzero(line == n)[0]
        inside = rows[np.abs(z[rows]) < d.thread_length / 2]
        slope, icpt = np.polyfit(revs[inside], z[inside], 1)
        wrap = np.nonzero(np.diff(revs[:rows[0] + 1]) < 0)[0][-1] + 1
        f = revs[wrap]
        start = z[rows[0] - 1]
        residual.append(icpt - start - k * f)
    assert np.ptp(residual) < 5e-4                                  # constant within 0.5 um
    # the acceleration's lag: between v^2/(2a) and v^2/a of the job's Z acceleration
    v = 25.132741 * 99.0 / 60.0
    assert v**2 / (2 * 500.0) < np.mean(residual) < v**2 / 500.0


def test_the_worm_cut_from_linuxcncs_trajectory(lathe):
    """Tolerance 1 um, as for every dry run, once LinuxCNC's index quantization is taken out; as executed the
    passes scatter by lead x (their index fractions' spread), and the cut is off by no more than that."""
    d, text, report, traj = lathe
    assert report["program_read_back"]["max_deviation_um"] < TOL_UM
    assert report["index_phased"]["max_deviation_um"] < TOL_UM
    quantum = d.worm.lead * 99.0 / 60.0 * 1e-3 * 1e3                 # lead x rev per servo period, um
    assert report["index_quantum_um"] == pytest.approx(quantum)
    assert report["index_spread_um"] <= quantum + 1e-6
    assert report["as_executed"]["max_deviation_um"] <= report["index_spread_um"] + TOL_UM
    assert report["lock_inside_thread"] == []
    assert all(p["x_spread_um"] == 0.0 for p in report["passes"])


def _last_passes_started_closer(text: str, dz: float) -> str:
    """``text`` with only the last pass of each cutter, each started ``dz`` mm closer to the thread."""
    out, skip = [], False
    for ln in text.splitlines():
        m = re.search(r"pass (\d+)/(\d+)", ln)
        if m:
            skip = m.group(1) != m.group(2)
        if skip:
            if ln.startswith("G0 X") and out and out[-1] == "#G33":
                skip = False
            out.append("#G33" if ln.startswith("G33") else "#")
            continue
        z = re.fullmatch(r"G0 Z(\S+)", ln)
        out.append(f"G0 Z{float(z.group(1)) - dz:.4f}" if z and float(z.group(1)) > 0 else ln)
    return "\n".join(ln for ln in out if not ln.startswith("#")) + "\n"


def test_a_run_in_shorter_than_the_acceleration_cuts_a_lead_error_at_the_thread_start(lathe):
    """Planted: the full-depth passes started 10 mm closer to the thread, on a machine whose Z accelerates at
    80 mm/s^2 (the job says 500).  The run-in left (3.5 mm and more) still covers the cutter's footprint, so
    wormcam's own reading of the program cuts a right part; but LinuxCNC needs v^2/2a = 10.7 mm to lock
    onto the spindle, and the thread's start is cut at the wrong lead."""
    from wormcam.linuxcnc_run import machine_config

    d, text, good, _ = lathe
    cfg = machine_config(d, "lathe")
    slow = dataclasses.replace(cfg, axes=tuple(dataclasses.replace(a, accel=80.0) if a.letter == "Z" else a
                                               for a in cfg.axes))
    planted = _last_passes_started_closer(text, 10.0)
    assert len(_g33_lines(planted)) == 2
    report, traj = _run(d, "lathe", planted, config=slow)
    assert report["program_read_back"]["max_deviation_um"] < TOL_UM
    assert len(report["lock_inside_thread"]) >= 1
    # the lead error, at the thread's start, far above the index scatter
    assert report["index_phased"]["max_deviation_um"] > 20 * TOL_UM
    worst = max(report["sections"], key=lambda s: math.inf if s["max_deviation_um"] is None else s["max_deviation_um"])
    assert worst["z_centre_mm"] > d.thread_length / 4
    # and the same program on the job's machine is cut right: it is the acceleration
    again, _ = _run(d, "lathe", planted)
    assert again["lock_inside_thread"] == [] and again["index_phased"]["max_deviation_um"] < TOL_UM


# ---------------------------------------------------------------- the hobbing machine

def test_the_table_follows_the_hob_at_minus_hand_z1_over_z2(hobber):
    d, report, traj = hobber
    b, c = traj["b"], traj["c"]
    moving = np.nonzero((np.diff(b) != 0) & (traj["motion_type"][1:] == 2))[0] + 1
    assert len(moving) > 1000
    want = -1 * 1 / 30                                       # right hand, z1 = 1, z2 = 30 (fact 5)
    slope = np.polyfit(b[moving], c[moving], 1)[0]
    assert slope == pytest.approx(want, rel=1e-9)
    # every servo period: C within the print resolution (5e-7 deg) of the ratio times B
    dev = c[moving] - want * b[moving]
    assert np.max(np.abs(dev - dev[0])) <= 1e-6
    assert b[moving[-1]] - b[moving[0]] > 4 * 360 * 30 * 0.9      # 4.5 table revolutions of cutting
    assert report["coupling"]["max_um_at_pitch"] < 0.01


def test_the_wheel_cut_from_linuxcncs_trajectory(hobber):
    d, report, traj = hobber
    assert report["executed"]["events"] == []
    assert report["program_read_back"]["max_deviation_um"] < TOL_UM
    assert report["as_executed"]["passed"] and report["as_executed"]["max_deviation_um"] < TOL_UM
    # blending: the full depth is reached a little after the programmed point, within the extra half revolution
    assert 1.0 < report["executed"]["dwell_table_revs"] < 1.5
    # full depth: the wheel's and the hob's pitch radii apart (120 + 40 mm), as LinuxCNC ended the infeed
    assert report["executed"]["centre_distance_mm"] == pytest.approx(d.wheel.r_pitch + d.hob.r_pitch, abs=1e-6)


def test_a_reversed_table_run_on_linuxcnc_cuts_no_wheel(hobber):
    """Planted: every C word negated (yesterday's left-handed coupling).  LinuxCNC runs it as written; the
    recording shows C/B = +1/30, and the wheel cut from it has no teeth where the model has them."""
    from wormcam.linuxcnc_run import default_program

    d, good, _ = hobber
    text = re.sub(r"C(-?)(\d)", lambda m: "C" + ("" if m.group(1) else "-") + m.group(2), default_program(d, "hobber"))
    report, traj = _run(d, "hobber", text)
    assert report["coupling"]["fitted_ratio"] == pytest.approx(+1 / 30, rel=1e-9)
    assert not report["as_executed"]["passed"] and not report["program_read_back"]["passed"]
    assert good["as_executed"]["passed"]


# ---------------------------------------------------------------- bad input

def test_a_program_linuxcnc_refuses_reports_its_message_and_line_and_leaves_nothing_running():
    from sim.linuxcnc.runner import LinuxCNCAbort

    d = design_from(LATHE_JOB)
    text = "G18 G7 G21 G90\nG0 X20\nG0 Z900\nM2\n"                 # Z travel is +-300 mm
    with pytest.raises(LinuxCNCAbort) as exc:
        _run(d, "lathe", text)
    assert exc.value.line == 3
    assert "limit" in exc.value.message.lower(), exc.value.message
    left = subprocess.run(["pgrep", "-f", "wormcam-linuxcnc-"], capture_output=True, text=True).stdout
    assert left.strip() == ""


def test_the_command_line(tmp_path):
    require_linuxcnc()
    prog = tmp_path / "p.ngc"
    prog.write_text("G18 G7 G21 G90 G95\nG0 X20\nG0 Z-5000\nM2\n")
    res = subprocess.run([sys.executable, "-m", "wormcam", "linuxcnc", "run", str(prog), "-o", str(tmp_path)],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and res.stdout == ""
    err = res.stderr.strip()
    assert len(err.splitlines()) == 1 and "LinuxCNC" in err and "line 3" in err, err
