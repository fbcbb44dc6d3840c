"""``wormcam dryrun``: cut the worm and the wheel virtually and compare them with the model."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from . import add_job_argument, load_design

NAME = "dryrun"
HELP = "dry run: cut the worm, hob thread and wheel virtually from the settings or a program, and measure them"


def add_arguments(parser) -> None:
    add_job_argument(parser)
    parser.add_argument("--program", metavar="FILE", help="a program to cut (as written by wormcam or edited by hand)")
    parser.add_argument("--dialect", metavar="D", help="the program's dialect (see `wormcam dialects`)")
    parser.add_argument("--part", choices=("worm", "hob"), default="worm",
                        help="what a lathe program cuts (default: worm)")
    parser.add_argument("--steps", type=int, metavar="N",
                        help="time steps per table revolution of the wheel simulation "
                             "(default: 32 per tooth; more is finer and slower)")
    parser.add_argument("--sections", type=int, default=3, metavar="K",
                        help="transverse sections of the wheel (default 3: -b/3, mid-plane, +b/3)")
    parser.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    parser.add_argument("-o", "--output", default="out", metavar="DIR",
                        help="output folder; plots and dryrun.json go into DIR/dryrun (default: out)")


def _in_memory_programs(design) -> tuple[dict, dict]:
    """Every dialect's programs for ``design``, rendered and read back, with their texts."""
    from postprocessors import dialect_names, get_dialect

    from ..errors import PostprocessError
    from ..program_outputs import build_programs

    progs, texts = {}, {}
    word_limit = design.job.hobbing.ratio_word_limit
    for key, (prog, _) in build_programs(design).items():
        if prog is None:
            continue
        for name in dialect_names():
            d = get_dialect(name, word_limit=word_limit)
            if prog.kind not in d.kinds:
                continue
            try:
                text = d.render(prog)
            except PostprocessError:
                continue
            progs[(key, name)] = d.read(text)
            texts[(key, name)] = text
    return progs, texts


def run(args) -> int:
    from ..dryrun_outputs import dry_run
    from ..errors import ConfigError
    from sim.dryrun.report import format_text

    from ..budget import check

    design = load_design(args.job, budget=False)
    spt = math.ceil(args.steps / design.wheel.teeth) if args.steps else None
    check(design, spt, args.sections, args.steps)
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    report: dict = {"checks_failed": [], "outputs": [], "_shared": {}}
    if args.program:
        if not args.dialect:
            raise ConfigError("--program needs --dialect (see `wormcam dialects`)")
        from postprocessors import get_dialect

        text = Path(args.program).read_text()
        prog = get_dialect(args.dialect).read(text)
        key = ("lathe-" + args.part) if prog.kind == "lathe" else "hob-" + Path(args.program).stem
        report["_shared"]["programs_read"] = {(key, args.dialect): prog}
        report["_shared"]["program_texts"] = {(key, args.dialect): text}
        sources = ("programs",)
    else:
        progs, texts = _in_memory_programs(design)
        report["_shared"]["programs_read"] = progs
        report["_shared"]["program_texts"] = texts
        sources = ("settings", "programs")
    dry = dry_run(design, out, report, steps_per_tooth=spt, sections=args.sections, plots=not args.no_plots,
                  study=not args.program, sources=sources)
    folder = out / "dryrun"
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "dryrun.json").write_text(json.dumps({"dry_run": dry, "checks_failed": report["checks_failed"],
                                                    "outputs": report["outputs"]}, indent=2) + "\n")
    print(format_text(dry), end="")
    print(f"wrote {folder}/dryrun.json and {len(report['outputs'])} plot(s)")
    for check in report["checks_failed"]:
        print(f"CHECK FAILED: {check}", file=sys.stderr)
    return 1 if report["checks_failed"] else 0
