"""The main job: every output wormcam can make for one design, into one folder.

Each stage is a function ``stage(design, outdir, report) -> None`` that writes
its files into ``outdir`` and its figures into ``report`` (a dict that becomes
``report.json``); a failed check is appended to ``report["checks_failed"]``.
Stages run in pipeline order; the later ones read what the earlier ones put
into ``report["_shared"]`` (dropped before writing).
"""

from __future__ import annotations

import importlib
import json
from pathlib import Path

from .design import SetDesign

#: pipeline order; "module:function", imported when the job runs
STAGES: tuple[str, ...] = (
    "wormcam.outputs:write_design",
    "wormcam.wheel_outputs:write_wheel",
    "wormcam.program_outputs:write_programs",
    "wormcam.link_outputs:write_link",
    "wormcam.dryrun_outputs:write_dryrun",
    "wormcam.tca_outputs:write_tca_stage",
    "wormcam.html_report:write_html",
)


def _stage(path: str):
    module, func = path.split(":")
    return getattr(importlib.import_module(module), func)


def run_job(design: SetDesign, outdir: str | Path, stages: tuple[str, ...] = STAGES) -> dict:
    """Run every stage on ``design``, write ``report.json`` and return the report."""
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    report: dict = {"job": design.job.name, "checks_failed": [], "outputs": [], "_shared": {}}
    for path in stages:
        _stage(path)(design, out, report)
    report.pop("_shared")
    (out / "report.json").write_text(json.dumps(report, indent=2) + "\n")
    return report
