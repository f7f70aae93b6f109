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


def refuse_undeclared(node) -> None:
    """Refuse an override (-p NAME:=VALUE, a params file, parameter_overrides) of a name this node
    never declared: rclpy keeps such overrides and says nothing, so a misspelt name would run the
    default. Call it once every parameter is declared. A name another node of the graph declares
    passes: a parameter file's /** section, shared by the graph's nodes, carries those."""
    from knee_wear_core.errors import refuse_unknown

    from .nodes import NODES
    graph = {name for names in NODES.values() for name in names}
    overrides = [name for name in node._parameter_overrides
                 if not name.startswith('qos_overrides.') and name not in graph]
    refuse_unknown(overrides, node._parameters, node.get_name())
