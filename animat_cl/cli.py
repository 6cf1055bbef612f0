"""The ``animat-cl`` command line (evolve, resume, info, replay and plot follow
with the evolution-run issue).

Errors a user can cause (bad config, unknown device) print one line on
stderr and exit with code 2, without a traceback.
"""

from __future__ import annotations

import argparse
import json
import sys

from . import __version__
from .config import Config, field_docs

EXIT_USAGE = 2


def _devices(args) -> int:
    from .evaluator import list_devices

    devices = list_devices()
    if args.json:
        print(json.dumps([label for label, _ in devices]))
    elif not devices:
        print("no OpenCL device found (pip install pocl-binary-distribution gives a CPU device)")
    for label, dev in devices if not args.json else []:
        print(f"{label}  (compute units {dev.max_compute_units}, fp64 {'yes' if dev.double_fp_config else 'no'})")
    return 0


def _config(args) -> int:
    cfg = Config.from_toml(args.file) if args.file else Config()
    if args.docs:
        for key, doc in field_docs().items():
            sec, name = key.split(".")
            print(f"{key} = {getattr(getattr(cfg, sec), name)!r}  # {doc}")
    else:
        sys.stdout.write(cfg.to_toml())
    return 0


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="animat-cl", description="GRN-grown spring-mass swimmers, swum in OpenCL.")
    ap.add_argument("--version", action="version", version=f"animat-cl {__version__}")
    sub = ap.add_subparsers(dest="command", required=True)
    p = sub.add_parser("devices", help="list the OpenCL devices (for --device / PYOPENCL_CTX)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_devices)
    p = sub.add_parser("config", help="print the default (or a file's) configuration as TOML")
    p.add_argument("file", nargs="?", help="a config TOML to check and print in full")
    p.add_argument("--docs", action="store_true", help="one line per field with its description")
    p.set_defaults(func=_config)
    return ap


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except ValueError as e:  # bad config, bad device, bad input: one clear line
        print(f"animat-cl: error: {e}", file=sys.stderr)
        return EXIT_USAGE


if __name__ == "__main__":
    sys.exit(main())
