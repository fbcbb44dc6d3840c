"""One error family for wormcam.

Every message names the parameter, its value, the rule it breaks and the unit,
e.g. ``worm.dedendum_diameter_mm=20.0 mm: must exceed base_diameter_mm=21.1 mm``.
The CLI turns any :class:`WormcamError` into one line on stderr and exit code 2.
"""


class WormcamError(Exception):
    """Base of every error wormcam raises on purpose."""


class ConfigError(WormcamError):
    """A job file is malformed, has an unknown key or a value of the wrong type."""


class DesignError(WormcamError):
    """A design is impossible or unsafe (pointed teeth, interference, ...)."""


class GeometryError(WormcamError):
    """A geometric request is outside the surface (off-flank point, singularity)."""


class MachineLimitError(WormcamError):
    """A setting is outside what the machine can do (feed, travel, head range)."""


class PostprocessError(WormcamError):
    """A program cannot be expressed in the chosen dialect."""


class LinkError(WormcamError):
    """Talking to a controller failed.

    What that means for the controller's active settings is the push's outcome,
    not this class's: "not committed" (old settings verified intact) or
    "unknown" (the commit was sent but not verified: pull to confirm); see
    docs/registers.md.
    """


class LinkTimeout(LinkError):
    """The controller did not answer in time."""


class LinkVerificationError(LinkError):
    """A read-back did not match what was written."""


class LinkProtocolError(LinkError):
    """The controller answered with a protocol error (Modbus exception, SDO abort)."""


def bound_message(name: str, value: float, rule: str, unit: str = "mm") -> str:
    """Format ``name=value unit: rule`` the way every wormcam error does."""
    return f"{name}={value:g} {unit}: {rule}" if unit else f"{name}={value!r}: {rule}"
