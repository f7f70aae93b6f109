"""What writing the run's recording costs, with chunk checksums (as shipped bags are written) and
without (as knee-sim run's recorder writes outputs.mcap). Run:
    .venv/bin/python bench/recorder.py [--messages N] [--repeats R]
The messages are element clouds' bytes at a natural femur's size (206 kB: 4,686 loaded elements
of 44 bytes), written through knee_wear_core.bagio.BagWriter to a temporary directory, as the
recorder writes what crosses DDS; the figure is CPU time, the part the recorder's process pays.
Reading the file back checks it is the same messages either way.
"""
import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import emit  # noqa: E402

from knee_wear_core.bagio import BagWriter, open_bag  # noqa: E402

MESSAGE_BYTES = 206_000
TOPIC, TYPE = '/knee_sim/contact/femur/elements', 'sensor_msgs/msg/PointCloud2'


def write(path: Path, payloads: list, count: int, crcs: bool) -> float:
    """CPU seconds to write count messages (close included)."""
    start = time.process_time()
    with BagWriter(path, {'recorded_by': 'bench/recorder.py'}, crcs=crcs) as bag:
        bag.add_channel(TOPIC, TYPE)
        for i in range(count):
            bag.write(TOPIC, 1_000_000 * (i + 1), payloads[i % len(payloads)])
    return time.process_time() - start


def same_messages(a: Path, b: Path) -> bool:
    x_all, y_all = list(open_bag(a).messages([TOPIC])), list(open_bag(b).messages([TOPIC]))
    return len(x_all) == len(y_all) and all(x.data == y.data and x.log_time_ns == y.log_time_ns
                                            for x, y in zip(x_all, y_all))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--messages', type=int, default=1000, help='messages per file (default 1000, 206 MB)')
    parser.add_argument('--repeats', type=int, default=3)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    payloads = [rng.bytes(MESSAGE_BYTES) for _ in range(50)]
    with_crc, without = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.repeats):   # alternated, so a slow minute falls on both
            with_crc.append(write(Path(tmp) / 'crc', payloads, args.messages, True))
            without.append(write(Path(tmp) / 'plain', payloads, args.messages, False))
        same = same_messages(Path(tmp) / 'crc', Path(tmp) / 'plain')
    a, b = min(with_crc), min(without)
    megabytes = args.messages * MESSAGE_BYTES / 1e6
    print(f'{args.messages} messages ({megabytes:.0f} MB): with checksums {a:.3f} CPU-s, without {b:.3f} CPU-s '
          f'(ratio {b / a:.2f}); the same messages read back: {same}')
    emit({'messages': args.messages, 'megabytes': megabytes, 'with_crcs_cpu_s': a, 'without_crcs_cpu_s': b,
          'without_over_with': b / a, 'same_messages': same, 'repeats': args.repeats})


if __name__ == '__main__':
    main()
