"""Records the graph's output topics to one MCAP (openable in Foxglove, playable by rosbag2).

Raw subscriptions: the bytes written are the bytes that crossed DDS. log_time is the receive
time, as `ros2 bag record` stores it. It also keeps the last cycle's curves for the plots.
"""
import threading
import time
from collections import deque

import numpy as np
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message

from knee_wear_core.bagio import BagWriter

from ..nodes.contact_node import OUTPUT_QOS
from ..messages.conversions import cloud_fields
from ..messages.fast_cdr import RawCloud
from ..messages.msg_definitions import definition

RECORD_LATCHED = QoSProfile(depth=10, history=HistoryPolicy.KEEP_LAST, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                            reliability=ReliabilityPolicy.RELIABLE)
"""The latched topics as the recorder reads them: as the wear node offers them (LATCHED), with
room for ten, so two steps' geometry published close together are both recorded."""


class OutputRecorder(Node):
    def __init__(self, path, topics: dict, frames_per_cycle: int, sizes: dict, **kwargs):
        """topics: name -> (message class, type name 'pkg/msg/Type', latched); sizes: surface -> elements."""
        super().__init__('output_recorder', **kwargs)
        # no chunk checksums: a natural knee's run records 620 MB, in the process whose executor
        # carries each cycle's damage on, and without them writing takes 0.70-0.84 of the CPU
        # (bench/recorder.py); the file is made again from the bag by running again
        self.writer = BagWriter(path, {'recorded_by': 'knee-sim run'}, crcs=False)
        self._lock = threading.Lock()
        self.counts = {}
        self.last = {}                   # topic -> bytes of the latest message
        self._curves = {}
        self._frames = frames_per_cycle
        self._sizes = sizes
        self.tap = None                  # also given every message: tap(topic, bytes, receive time ns)
        for topic, (cls, type_name, latched) in topics.items():
            self.writer.add_channel(topic, type_name, qos=None, definition=definition(type_name))
            self.counts[topic] = 0
            self.create_subscription(cls, topic, lambda data, t=topic, c=cls: self._keep(t, c, data),
                                     RECORD_LATCHED if latched else OUTPUT_QOS, raw=True)

    def _keep(self, topic: str, cls, data: bytes) -> None:
        now, data = time.time_ns(), bytes(data)
        with self._lock:
            self.writer.write(topic, now, data)
            self.counts[topic] += 1
            self.last[topic] = data
        if self.tap is not None:
            self.tap(topic, data, now)
        if topic.endswith('/elements') or topic.endswith('/summary'):
            kind = 'pressure' if topic.endswith('/elements') else 'summary'
            curves = self._curves.setdefault(topic.split('/')[3], {'pressure': deque(maxlen=self._frames),
                                                                   'summary': deque(maxlen=self._frames)})
            curves[kind].append((cls, data))  # decoded at the end: only the last cycle is plotted

    def _peak_pressure_mpa(self, surface: str, clouds) -> np.ndarray:
        """Each element's highest pressure over the clouds' frames (0 where never loaded), read
        from their bytes as the wear node reads them (RawCloud) and kept sparse: rclpy's
        messages and a dense array a frame took 0.3 s of the run's end on a natural knee."""
        peak = np.zeros(self._sizes[surface])
        for _, data in clouds:
            fields = cloud_fields(RawCloud(data))
            rows = fields['index'].astype(np.int64)   # once each per cloud (contact_node sends them so)
            peak[rows] = np.maximum(peak[rows], fields['pressure'] / 1e6)
        return peak

    @staticmethod
    def _summary(msg) -> tuple:
        total = next(s for s in msg.status if s.name.endswith('/total'))
        values = {kv.key: float(kv.value) for kv in total.values}
        stamp_s = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        return stamp_s, values['total_force_n'], values['contact_area_m2'] * 1e6, values['peak_pressure_pa'] / 1e6

    def last_cycle(self) -> dict:
        """Per surface: force, area, peak pressure over the last cycle received, and the peak map."""
        out = {}
        for surface, curves in self._curves.items():
            if len(curves['summary']) < 2:
                continue
            rows = np.array([self._summary(deserialize_message(data, cls)) for cls, data in curves['summary']])
            out[surface] = {'time_s': (rows[:, 0] - rows[0, 0]).tolist(), 'force_n': rows[:, 1].tolist(),
                            'contact_area_mm2': rows[:, 2].tolist(), 'peak_pressure_mpa': rows[:, 3].tolist(),
                            'peak_pressure_map_mpa': self._peak_pressure_mpa(surface, curves['pressure'])}
        return out

    def close(self) -> None:
        with self._lock:
            self.writer.close()
