"""`knee-sim live [HOST:]PORT`: serve a running graph's topics to Foxglove until stopped (Ctrl-C).

The same node as `ros2 run knee_sim_ros live_bridge --ros-args -p host:=H -p port:=P`.
"""
import argparse


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('address', metavar='[HOST:]PORT', nargs='?', default='127.0.0.1:8765',
                        help='where Foxglove connects: ws://HOST:PORT (default 127.0.0.1:8765)')


def run(args) -> int:
    from ..live.bridge import LiveBridge
    from ..live.server import parse_address
    from ..nodes.entry import run_node
    host, port = parse_address(args.address, 'address')
    return run_node(LiveBridge, ['knee-sim', '--ros-args', '-p', f'host:={host}', '-p', f'port:={port}'])
