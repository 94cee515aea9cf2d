"""Fast decoding of the 1 kHz messages from their CDR bytes (rclpy ``raw=True``).

rclpy builds Python message objects slowly: deserialising one nav_msgs/Odometry costs about
180 us here (its two float64[36] covariances are converted element by element), more than the
whole WBOS tick. The stack's hot-path subscriptions therefore take the serialized bytes and
read only the fields they need with ``struct``. The layout is plain CDR (XCDR1) as written by
rmw_fastrtps: a 4-byte encapsulation header, then fields aligned to their size (8 at most)
relative to the end of that header. ``test/test_cdr.py`` checks every reader against
rclpy.serialization on random messages.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

from biped_core.errors import StateError

_U32 = struct.Struct('<I')
_I32_U32 = struct.Struct('<iI')
_F64X3 = struct.Struct('<3d')
_F64X4 = struct.Struct('<4d')
_F64X6 = struct.Struct('<6d')


class CdrReader:
    """Sequential little-endian CDR reader."""

    __slots__ = ('_buf', '_pos')

    def __init__(self, data: bytes) -> None:
        if len(data) < 4 or data[1] != 1:
            raise StateError('not a little-endian CDR message (encapsulation '
                             f'{bytes(data[:4]).hex() if len(data) >= 4 else "missing"})')
        self._buf = data
        self._pos = 4

    def _align(self, n: int) -> None:
        self._pos += -(self._pos - 4) % n

    def stamp_ns(self) -> int:
        """builtin_interfaces/Time as integer nanoseconds."""
        self._align(4)
        sec, nanosec = _I32_U32.unpack_from(self._buf, self._pos)
        self._pos += 8
        return sec * 1_000_000_000 + nanosec

    def u32(self) -> int:
        self._align(4)
        (value,) = _U32.unpack_from(self._buf, self._pos)
        self._pos += 4
        return value

    def string(self) -> str:
        n = self.u32()
        start = self._pos
        self._pos += n
        return bytes(self._buf[start:start + max(n - 1, 0)]).decode('utf-8')

    def strings(self) -> list[str]:
        return [self.string() for _ in range(self.u32())]

    def float64s(self) -> np.ndarray:
        n = self.u32()
        return self.float64_array(n)

    def float64_array(self, n: int) -> np.ndarray:
        if n:
            self._align(8)
        out = np.frombuffer(self._buf, '<f8', n, self._pos).copy()
        self._pos += 8 * n
        return out

    def vec3(self) -> tuple[float, float, float]:
        self._align(8)
        value = _F64X3.unpack_from(self._buf, self._pos)
        self._pos += 24
        return value

    def vec4(self) -> tuple[float, float, float, float]:
        self._align(8)
        value = _F64X4.unpack_from(self._buf, self._pos)
        self._pos += 32
        return value

    def vec6(self) -> tuple[float, ...]:
        self._align(8)
        value = _F64X6.unpack_from(self._buf, self._pos)
        self._pos += 48
        return value

    def skip_float64(self, n: int) -> None:
        self._align(8)
        self._pos += 8 * n

    def header(self) -> tuple[int, str]:
        """std_msgs/Header: (stamp_ns, frame_id)."""
        return self.stamp_ns(), self.string()


@dataclass(slots=True)
class JointStateData:
    stamp_ns: int
    name: list[str]
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


@dataclass(slots=True)
class OdometryData:
    stamp_ns: int
    frame_id: str
    child_frame_id: str
    position: tuple[float, float, float]
    orientation_xyzw: tuple[float, float, float, float]
    linear: tuple[float, float, float]
    angular: tuple[float, float, float]


@dataclass(slots=True)
class WrenchData:
    stamp_ns: int
    frame_id: str
    force: tuple[float, float, float]
    torque: tuple[float, float, float]


@dataclass(slots=True)
class SwingPointData:
    stamp_ns: int
    joint_names: list[str]
    translations: list[tuple[float, float, float]]
    linear_velocities: list[tuple[float, float, float]]


def read_joint_state(data: bytes) -> JointStateData:
    r = CdrReader(data)
    stamp, _ = r.header()
    return JointStateData(stamp, r.strings(), r.float64s(), r.float64s(), r.float64s())


def read_odometry(data: bytes) -> OdometryData:
    r = CdrReader(data)
    stamp, frame = r.header()
    child = r.string()
    position, orientation = r.vec3(), r.vec4()
    r.skip_float64(36)
    twist = r.vec6()
    return OdometryData(stamp, frame, child, position, orientation, twist[:3], twist[3:])


def read_wrench_stamped(data: bytes) -> WrenchData:
    r = CdrReader(data)
    stamp, frame = r.header()
    wrench = r.vec6()
    return WrenchData(stamp, frame, wrench[:3], wrench[3:])


def read_multi_dof_trajectory(data: bytes) -> SwingPointData:
    """The first point of a trajectory_msgs/MultiDOFJointTrajectory."""
    r = CdrReader(data)
    stamp, _ = r.header()
    names = r.strings()
    translations: list[tuple[float, float, float]] = []
    velocities: list[tuple[float, float, float]] = []
    n_points = r.u32()
    for i in range(n_points):
        transforms = [(r.vec3(), r.vec4())[0] for _ in range(r.u32())]
        twists = [r.vec6()[:3] for _ in range(r.u32())]
        for _ in range(r.u32()):
            r.vec6()
        r.stamp_ns()                                  # time_from_start
        if i == 0:
            translations, velocities = transforms, twists
    return SwingPointData(stamp, names, translations, velocities)
