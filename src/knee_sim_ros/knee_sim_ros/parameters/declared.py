"""Declared parameters with descriptions and ranges, and a refusal that names the parameter."""
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import ParameterException

from knee_wear_core.errors import InputError


def declare(node, name: str, default, description: str, low=None, high=None, read_only=False):
    """Declare one parameter; numeric ranges are enforced by rclpy itself."""
    descriptor = ParameterDescriptor(description=description, read_only=read_only)
    if low is not None and isinstance(default, float):
        descriptor.floating_point_range = [FloatingPointRange(from_value=float(low), to_value=float(high), step=0.0)]
    elif low is not None and isinstance(default, int) and not isinstance(default, bool):
        descriptor.integer_range = [IntegerRange(from_value=int(low), to_value=int(high), step=1)]
    try:
        return node.declare_parameter(name, default, descriptor).value
    except ParameterException as error:
        raise InputError(f'{node.get_name()}: parameter {name}: {error}') from None


def value(node, name: str):
    return node.get_parameter(name).value
