"""python -m bagio import|export ...: the work behind `stereocal import-bag` / `export-bag`.
Exit codes: 0 ok, 1 runtime failure, 2 input error (the message names the file, key or topic)."""
import argparse
import os
import sys

from .errors import BagInputError, BagRuntimeError


def parse(argv):
    p = argparse.ArgumentParser(prog="bagio")
    sub = p.add_subparsers(dest="cmd", required=True)
    i = sub.add_parser("import", help="ROS bag + mapping -> session folder")
    i.add_argument("--bag", required=True)
    i.add_argument("--mapping", required=True)
    i.add_argument("--out", required=True)
    i.add_argument("--start")
    i.add_argument("--end")
    i.add_argument("--max-pair-dt-ms", type=float)
    i.add_argument("--every", type=int, default=1)
    i.add_argument("--threads", type=int, default=min(2, os.cpu_count() or 1))
    i.add_argument("--force", action="store_true")
    i.add_argument("--quiet", action="store_true")
    e = sub.add_parser("export", help="session folder -> ROS bag + mapping file")
    e.add_argument("--session", required=True)
    e.add_argument("--out", required=True)
    e.add_argument("--format", choices=("ros1", "ros2", "mcap"), default="ros1")
    e.add_argument("--compressed", action="store_true")
    e.add_argument("--force", action="store_true")
    e.add_argument("--quiet", action="store_true")
    return p.parse_args(argv)


def main(argv=None):
    args = parse(argv)
    try:
        import rosbags.highlevel  # noqa: F401 (only to say what to run when it is missing)
    except ImportError as e:
        root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        print(f"stereocal: failed: {sys.executable} cannot import rosbags ({e}); run "
              f"`{root}/tools/setup.sh` to install the pinned packages of tools/requirements.txt",
              file=sys.stderr)
        return 1
    try:
        if args.cmd == "import":
            from .importer import run_import
            return run_import(args)
        from .exporter import run_export
        return run_export(args)
    except BagInputError as e:
        print(f"stereocal: error: {e}", file=sys.stderr)
        return 2
    except BagRuntimeError as e:
        print(f"stereocal: failed: {e}", file=sys.stderr)
        return 1
    except OSError as e:
        print(f"stereocal: failed: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
