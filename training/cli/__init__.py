"""The ``image2mesh`` console script (DESIGN section 5).

Sub-commands import what they need when they run, so ``--help`` is instant and the service side
never pulls in the training stack.
"""
from __future__ import annotations

import argparse
import logging
import sys

from service.errors import GraphError, Image2MeshError

log = logging.getLogger("image2mesh")

#: top-level modules of the optional dependencies (pyproject.toml) -> the extra that installs them;
#: the service's commands (serve, reconstruct, push, openapi) need none of them
EXTRAS = {"torch": "train", **{m: "build" for m in (
    "manifold3d", "fast_simplification", "embreex", "rtree", "point_cloud_utils", "sklearn", "networkx",
    "matplotlib", "tqdm", "threadpoolctl", "shapely")}}


def missing_extra(error: ModuleNotFoundError) -> str | None:
    """The extra that installs the module ``error`` misses (None: not one of the extras')."""
    return EXTRAS.get((error.name or "").split(".")[0])


def build_parser() -> argparse.ArgumentParser:
    from service.cli import add_commands as add_service_commands  # serve, reconstruct, push, openapi
    from training.cli import build, learn, prepare
    from training.evaluation.summary import add_command as add_summary

    p = argparse.ArgumentParser(prog="image2mesh", description="Single-image 3D mesh reconstruction (Image2Mesh).")
    p.add_argument("-v", "--verbose", action="store_true", help="log debug messages")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    prepare.add_commands(sub)
    learn.add_commands(sub)
    build.add_commands(sub)
    add_summary(sub)
    add_service_commands(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO,
                        format="%(levelname)s %(name)s: %(message)s")
    try:
        return int(args.func(args))
    except (Image2MeshError, GraphError) as e:
        print(f"image2mesh {args.command}: error: {e}", file=sys.stderr)
        return 2
    except ModuleNotFoundError as e:
        extra = missing_extra(e)
        if extra is None:
            raise
        print(f"image2mesh {args.command}: error: this command needs the '{extra}' extra (module {e.name} is not "
              f"installed): pip install 'image2mesh[{extra}]', or make venv in a checkout", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
