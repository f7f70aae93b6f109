"""A cycle's frames given out in order as its segments come back (run.streamed.FramesOut)."""
import numpy as np

from knee_wear_core.joint.model import segments
from knee_wear_core.run.streamed import FramesOut


def views(frames: int, elements: int = 5) -> dict:
    pressure = np.arange(frames * elements, dtype=float).reshape(frames, elements)
    return {('tibia', 'pressure_mpa'): pressure, ('tibia', 'sliding_velocity_mm_s'): np.stack([pressure] * 3, axis=2),
            ('tibia', 'interpenetration_mm'): pressure}


def test_the_frames_go_out_in_order_as_soon_as_every_frame_before_them_is_back_but_the_cycle_s_last():
    parts = segments(26, 4)
    given = []
    out = FramesOut.of(lambda frames, arrays: given.append((frames, arrays)), parts, views(26), ['tibia'])
    found = {}
    for k in (1, 0, 3, 2):   # back out of order
        found[parts[k]] = 'results'
        out.solved(found)
    assert [frames for frames, _ in given] == [range(parts[0].start, parts[1].stop)]   # 0 and 1; 2 and 3 are the caller's
    pressure, velocity = given[0][1]['tibia']
    assert np.array_equal(pressure, views(26)[('tibia', 'pressure_mpa')][:parts[1].stop])
    assert velocity.shape == (parts[1].stop, 5, 3)


def test_each_segment_back_in_order_goes_out_on_its_own_and_an_error_waits_for_the_caller():
    parts = segments(26, 4)
    calls = []

    def fails(frames, arrays):
        calls.append(frames)
        raise RuntimeError('the context went down')
    out = FramesOut.of(fails, parts, views(26), ['tibia'])
    found = {}
    for part in parts:
        found[part] = 'results'
        out.solved(found)   # never raises: the workers are still collected
    assert calls == [parts[0]] and isinstance(out.error, RuntimeError)


def test_nothing_goes_out_early_without_the_velocities_in_the_file_or_without_a_file():
    parts = segments(26, 4)
    no_velocity = {k: v for k, v in views(26).items() if k[1] != 'sliding_velocity_mm_s'}
    assert FramesOut.of(print, parts, no_velocity, ['tibia']) is None
    assert FramesOut.of(print, parts, None, ['tibia']) is None
    assert FramesOut.of(None, parts, views(26), ['tibia']) is None
