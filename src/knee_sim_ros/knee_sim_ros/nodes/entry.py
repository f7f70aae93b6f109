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


def spin_once_unless_shut_down(executor, timeout_sec: float = 0.1) -> bool:
    """One turn of the executor; False once the context is shut down, which ends the node.

    SIGINT shuts the context down from rclpy's signal handler, at any moment: between the loop's
    `rclpy.ok()` and the executor's making its wait timer too, where rcl refuses with an RCLError.
    The KeyboardInterrupt raised after it can land in a finaliser, which Python ignores, so that
    error may be all the loop ever sees of the signal. It is the end asked for, not a fault.
    """
    import rclpy
    from rclpy._rclpy_pybind11 import RCLError
    if not rclpy.ok(context=executor.context):
        return False
    try:
        executor.spin_once(timeout_sec=timeout_sec)
    except RCLError:
        if rclpy.ok(context=executor.context):
            raise
        return False
    return True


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
        while not (until_finished and finished is not None and finished.is_set()):
            if not spin_once_unless_shut_down(executor):
                break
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
