"""Entry points of the `ros2 run` executables: init, spin, clean exit on SIGINT or at the end."""
import gc
import os
import sys

os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
# The arrays are (n, 3) by (3, 3): BLAS threads only spin against the DDS and node threads.
os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')


def freeze_heap() -> None:
    """Take everything alive after start-up out of the cyclic collector's sight.

    A full collection walks every tracked object in the process, the imported libraries included,
    with every thread stopped: 20 ms at 80k objects, and more in a bigger process (a pytest run),
    so the 1 kHz replay thread published whole runs of messages that late. What start-up built
    (modules, the bag's schedule, the joint) lives for the run anyway; frozen, it is never walked.
    """
    gc.collect()
    gc.freeze()


def run_node(node_class, args=None, until_finished: bool = False) -> int:
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    from knee_wear_core.errors import InputError

    from ..allocator import keep_large_blocks
    keep_large_blocks()
    rclpy.init(args=args if args is not None else sys.argv)
    executor = SingleThreadedExecutor()
    node = None
    try:
        node = node_class()
        freeze_heap()
        executor.add_node(node)
        finished = getattr(node, 'finished', None)
        while rclpy.ok() and not (until_finished and finished is not None and finished.is_set()):
            executor.spin_once(timeout_sec=0.1)
        return 0
    except InputError as error:
        print(f'{node_class.__name__}: error: {error}', file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    finally:
        if node is not None:
            getattr(node, 'stop', lambda: None)()
            node.destroy_node()
        executor.shutdown()
        if rclpy.ok():
            rclpy.shutdown()
