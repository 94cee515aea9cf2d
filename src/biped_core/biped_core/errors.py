"""The project's one exception hierarchy.

Every message says what was wrong and what is allowed, so the user can fix it without reading
the source.
"""


class BipedError(Exception):
    """Base class of every error raised by the biped stack."""


class ConfigError(BipedError):
    """A configuration key or value is invalid (unknown key, wrong type, out of range)."""


class ModelError(BipedError):
    """The robot description is inconsistent (missing joint or frame, bad limits)."""


class StateError(BipedError):
    """A measured state is unusable (non-finite, wrong size, unnormalised quaternion)."""


class ControlError(BipedError):
    """The controller cannot produce a command (e.g. ill-conditioned task space)."""


class BagError(BipedError):
    """A bag cannot be written, read or recovered (missing file, bad metadata, unknown type)."""


class DiskFullError(BagError):
    """The file system under a bag is full (or down to its reserve): what was written is kept,
    nothing more can be (docs/bags.md, Full disk)."""
