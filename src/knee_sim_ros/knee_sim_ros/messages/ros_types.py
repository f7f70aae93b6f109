"""Message classes from recorded type names ('pkg/msg/Type'), for raw re-publishing."""
import importlib


def message_class(type_name: str):
    """The rclpy message class, or None if that interface package is not installed."""
    parts = type_name.split('/')
    if len(parts) == 2:
        parts = [parts[0], 'msg', parts[1]]
    if len(parts) != 3:
        return None
    package, kind, name = parts
    try:
        return getattr(importlib.import_module(f'{package}.{kind}'), name)
    except (ImportError, AttributeError):
        return None
