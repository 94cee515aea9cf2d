"""Message classes from type names ('sensor_msgs/msg/JointState'), as
rosidl_runtime_py.utilities.get_message does (rosidl_runtime_py is not on PyPI); and a
rosgraph_msgs/Clock of a stamp."""
from __future__ import annotations

import importlib

from biped_core.errors import BagError


def message_class(type_name: str) -> type:
    parts = type_name.split('/')
    if len(parts) != 3 or parts[1] != 'msg' or not all(parts):
        raise BagError(f'bad message type {type_name!r}: expected pkg/msg/Name')
    package, _, name = parts
    try:
        module = importlib.import_module(f'{package}.msg')
    except ImportError:
        raise BagError(f'message package {package!r} of {type_name} is not installed (no '
                       f'Python module {package}.msg)') from None
    try:
        return getattr(module, name)
    except AttributeError:
        raise BagError(f'{package}.msg has no message {name!r} ({type_name})') from None


def clock_message(stamp_ns: int):
    """rosgraph_msgs/Clock at ``stamp_ns``."""
    from rosgraph_msgs.msg import Clock
    message = Clock()
    message.clock.sec, message.clock.nanosec = divmod(stamp_ns, 1_000_000_000)
    return message
