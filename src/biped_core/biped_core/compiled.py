"""The WBOS tick compiled (biped_native, C++ against Pinocchio): the same algorithm as
WbosController's numpy path, in one call (docs/compiled.md).

Inputs and outputs are those of :meth:`WbosController.compute`; the numpy path stays the
reference, and tests hold the two to 1e-9 on the golden bag's states. The extension is
built by ``make setup``; asking for it when it is not built is an error, never a silent
fallback to numpy.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from .config import ControllerConfig
from .dynamics import BodyKinematics
from .errors import ConfigError, ControlError
from .side import Side

try:
    from biped_native import _wbos
except ImportError as exc:               # not built: reported when it is asked for
    _wbos, _IMPORT_ERROR = None, exc
else:
    _IMPORT_ERROR = None


class Layout:
    """An output buffer of biped_native by name: a field of several values is a slice, of
    one an index. Read from the module (layout.hpp: each offset is written once, in C++)."""

    def __init__(self, fields: dict[str, tuple[int, int]]) -> None:
        self.names = tuple(fields)
        for name, (offset, size) in fields.items():
            setattr(self, name, slice(offset, offset + size) if size > 1 else offset)


def available() -> bool:
    return _wbos is not None


def native(what: str, instead: str = 'backend: numpy'):
    """The biped_native module for ``what`` (a backend named in an error), or ConfigError
    when it is not built or was built against another Pinocchio; ``instead``: the setting
    that does without it."""
    if _wbos is None:
        raise ConfigError(f'{what} \'compiled\' needs biped_native, which is not installed '
                          f'({_IMPORT_ERROR}); run `make setup`, or set {instead}')
    if _wbos.PINOCCHIO_VERSION != pin.__version__:
        raise ConfigError(f'biped_native was built against Pinocchio {_wbos.PINOCCHIO_VERSION} '
                          f'but Python uses {pin.__version__}; rebuild it (`make setup`)')
    return _wbos


def gains(config: ControllerConfig):
    """The kernel's gains, references and guard limits of ``config`` (biped_native)."""
    out = native('controller backend').Gains()
    out.kp = np.array(config.gains.kp)
    out.kd = np.array(config.gains.kd)
    out.com_height_m = config.task.com_height_m
    out.pitch_rad = config.task.pitch_rad
    out.roll_rad = config.task.roll_rad
    out.min_normal_force_n = config.safety.min_normal_force_n
    out.max_friction_ratio = config.safety.max_friction_ratio
    out.max_condition_number = config.safety.max_condition_number
    return out


class CompiledWbos:
    """The compiled kernel for one RobotModel (same model: serialized from Pinocchio)."""

    def __init__(self, model, config: ControllerConfig) -> None:
        native('controller backend')
        self._kernel = _wbos.WbosKernel(model.model.saveToString(),
                                        model.contact_frame_id[Side.LEFT],
                                        model.contact_frame_id[Side.RIGHT],
                                        model.limits.effort_nm)
        self._size = _wbos.OUT_SIZE
        self.layout = Layout(_wbos.WBOS_OUT)
        self.configure(config)

    def configure(self, config: ControllerConfig) -> None:
        self._kernel.configure(gains(config))

    def compute(self, q: np.ndarray, v: np.ndarray, stance: Side,
                swing_position_world: np.ndarray, swing_velocity_world: np.ndarray
                ) -> tuple[np.ndarray, BodyKinematics]:
        """The output array (biped_native's layout, fresh per call) and the body kinematics
        (views into it). Raises ControlError when the kernel cannot act."""
        out = np.empty(self._size)
        reason = self._kernel.compute(q, v, stance is Side.LEFT, swing_position_world,
                                      swing_velocity_world, out)
        if reason:
            raise ControlError(reason)
        o = self.layout
        return out, BodyKinematics(out[o.com], out[o.com_vel],
                                   {Side.LEFT: out[o.foot_left], Side.RIGHT: out[o.foot_right]})
