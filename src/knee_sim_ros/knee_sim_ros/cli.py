"""`knee-sim`: one entry point, one module per subcommand.

Subcommand modules are imported only when their subcommand runs, and each keeps its heavy
imports (rclpy above all) inside its run function, so `knee-sim contact` starts without ROS.
"""
import argparse
import importlib
import os
import sys

# Loopback-only DDS discovery unless the user has chosen otherwise (README: multi-host use).
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
# The arrays are (n, 3) by (3, 3): BLAS threads only spin against the DDS and node threads.
os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')

SUBCOMMANDS = {
    'contact': ('knee_sim_ros.commands.contact', 'static contact solve of two meshes'),
    'bag': ('knee_sim_ros.commands.bag', 'make and inspect MCAP experiment bags'),
    'simulate': ('knee_sim_ros.commands.simulate', 'contact and wear over a bag, engines only (no ROS)'),
    'run': ('knee_sim_ros.commands.run', 'replay a bag through the ROS 2 node graph (main job)'),
    'compare': ('knee_sim_ros.commands.compare', 'score a run\'s contact against a measured bag'),
    'report': ('knee_sim_ros.commands.report', 'one self-contained HTML page of a run, sweep or comparison'),
    'sweep': ('knee_sim_ros.commands.sweep', 'sensitivity study: many simulate runs on dask workers'),
    'live': ('knee_sim_ros.commands.live', 'serve a running graph\'s topics to Foxglove (WebSocket)'),
}


def build_parser(selected: str | None = None) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog='knee-sim', description='Knee contact and wear from replayed experiments.')
    sub = parser.add_subparsers(dest='command', metavar='COMMAND')
    for name, (module, text) in SUBCOMMANDS.items():
        command = sub.add_parser(name, help=text, description=text)
        if name == selected:
            importlib.import_module(module).configure(command)
    return parser


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    selected = next((a for a in argv if not a.startswith('-')), None)
    parser = build_parser(selected if selected in SUBCOMMANDS else None)
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    from .allocator import keep_large_blocks
    keep_large_blocks()  # before the engines allocate; forked workers inherit it
    module = importlib.import_module(SUBCOMMANDS[args.command][0])
    from knee_wear_core.errors import InputError
    try:
        return int(module.run(args) or 0)
    except InputError as error:
        print(f'knee-sim {args.command}: error: {error}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


def console_main() -> None:
    """The `knee-sim` executable: main(), then an immediate exit. By then every file the command
    wrote is closed and its worker processes have ended; tearing down rclpy, DDS and the imported
    libraries would only add a quarter of a second to every run."""
    code = main()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == '__main__':   # python -m knee_sim_ros.cli: as the executable
    console_main()
